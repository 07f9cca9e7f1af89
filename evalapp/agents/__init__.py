"""Agents that are not ours: a researcher's Python agent (``python_agent``, the contract in ``protocol``) and an agent
served over HTTP/JSON (``remote``, the client; ``serve``, the server ``evalapp agent-serve`` runs; ``wire``, what
goes over the wire). The kinds themselves are rows of the one kind table, ``evalapp.agents.registry.KIND``."""
