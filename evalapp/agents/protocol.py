"""What a researcher's agent is: the one contract a ``python`` agent (and any agent ``evalapp agent-serve`` serves)
fulfils.

Register it with ``evalapp agents add NAME --kind python --entry package.module:factory [--option k=v ...]``; the
rollout calls ``factory(**options)`` once per worker process and reuses the object for every episode that process
runs (so a model is loaded once), calling ``reset`` at the start of each episode::

    class MyAgent:
        def reset(self, task: str, reference: np.ndarray | None) -> None:
            ...  # task: a SkillForge task id ("collect_wood"); reference: (T, H, W, 3) uint8 RGB frames
        def act(self, observation: dict) -> dict:
            return {"forward": 1, "camera": [0.0, 3.0]}

    def make(hidden: int = 32) -> MyAgent:  # the factory: --option hidden=64
        return MyAgent(hidden)

``observation`` is the embedded world's MineRL dict: ``pov`` (H, W, 3) uint8 RGB at the render size (640x360 by
default), ``inventory``, ``equipped_items``, ``life_stats``, ``location_stats`` (docs/sim.md). The action is a
MineRL action dict: buttons ``ESC attack back drop forward hotbar.1..9 inventory jump left pickItem right sneak
sprint swapHands use`` as 0/1, ``camera`` = [pitch, yaw] in degrees within [-180, 180]; keys left out are 0. An
unknown key, a button other than 0/1 or a bad camera fails that episode with a message naming the agent, the step
(0 = the first action) and the key; an exception raised by ``reset`` or ``act`` fails the episode too. Other episodes
and agents go on; nothing of a failed episode is kept.

An agent that steps several episodes at once as one batch defines :class:`BatchAgent`'s two methods as well and
is added with ``--batch B``: the rollout then calls ``reset_batch`` with B tasks and references and
``act_batch`` with B observations, in the same order, and expects B actions back. After one of the B episodes
fails, its last observation keeps coming (so the batch keeps its shape) and its actions are ignored.
"""
from __future__ import annotations

from typing import Any, Optional, Protocol, Sequence, runtime_checkable

import numpy as np

Action = dict[str, Any]  # MineRL keys -> 0/1 buttons, camera [pitch, yaw]


@runtime_checkable
class Agent(Protocol):
    """A researcher's agent, one episode at a time."""

    def reset(self, task: str, reference: Optional[np.ndarray]) -> None:
        """Start an episode of ``task`` (a SkillForge task id). ``reference``: the task's reference video as
        (T, H, W, 3) uint8 RGB frames (what GROOT is conditioned on), or None when the agent's ``reference``
        setting is false."""

    def act(self, observation: dict[str, Any]) -> Action:
        """The action for this step's observation (a MineRL observation dict)."""


@runtime_checkable
class BatchAgent(Agent, Protocol):
    """An agent that also steps B episodes together (``batch`` setting > 1)."""

    def reset_batch(self, tasks: Sequence[str], references: Sequence[Optional[np.ndarray]]) -> None:
        """Start B episodes at once: ``tasks[i]`` with ``references[i]``."""

    def act_batch(self, observations: Sequence[dict[str, Any]]) -> Sequence[Action]:
        """B actions for the B episodes' observations, in the same order."""


__all__ = ["Action", "Agent", "BatchAgent"]
