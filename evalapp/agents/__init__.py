"""Agents, and the one place an agent meets the embedded world.

``registry`` (the one table of agent kinds, the built-in agents, specs and settings files), ``policies`` (the code
of each kind, with the one random policy), ``episodes`` (``run_episodes``: every episode loop outside the world),
``references`` (the reference videos GROOT is conditioned on), ``seeds`` (every world seed). Agents that are not
ours: a researcher's Python agent (``python_agent``, the contract in ``protocol``) and an agent served over
HTTP/JSON (``remote``, the client; ``serve``, the server ``evalapp agent-serve`` runs; ``wire``, what goes over the
wire); ``failures``, the one way their trouble fails an episode."""
