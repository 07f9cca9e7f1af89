"""An agent that failed an episode: the one way a python or remote agent's trouble reaches the rollout.

A policy raises :class:`AgentFailed` to fail every episode of its unit, or puts one in place of an episode's action to
fail that episode alone; the runner throws that episode's half video away and goes on with the others."""
from __future__ import annotations

from ..errors import InvalidInput


class AgentFailed(InvalidInput):
    """The agent's code raised, answered with something that is not a MineRL action, or could not be reached; the
    message names the agent, the step and what was wrong."""
