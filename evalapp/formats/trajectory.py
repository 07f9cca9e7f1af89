"""The actions behind one video, in one form whatever they came from (our rollouts, MineStudio v1 or v2).

A step is a MineRL action reduced to what it does: the buttons held (value 1) and ``camera`` [pitch, yaw] in
degrees, e.g. ``{"camera": [0.0, 5.0], "forward": 1}``. Buttons not held are left out, so two spellings of
the same action (``"attack": 0`` or absent, ``[1]`` or ``1``) store the same step and hash to the same
:func:`actions_sha256`. Checking goes through the world's own validator (:func:`evalapp.sim.actions.validate`).

Frames and steps: our rollout videos show the frame after each step (``frames == steps``); MineStudio's
videos open with the reset frame, before any action (``frames == steps + 1``): ``reset_frame`` says which.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from typing import Any, Optional, Sequence

from ..errors import InvalidInput
from ..sim.actions import validate

SOURCES = ("rollout", "play", "minestudio-v1", "minestudio-v2")  # play: a person on /play


class TrajectoryError(InvalidInput):
    """A trajectory file that cannot be read as it claims; the message names the file and the problem."""


def compact_action(action: object) -> dict[str, Any]:
    """A MineRL action dict as a stored step (ValueError naming the key when it is not one)."""
    buttons, pitch, yaw = validate(action)
    step: dict[str, Any] = {"camera": [pitch, yaw]}
    step.update((k, 1) for k, v in sorted(buttons.items()) if v)
    return step


def actions_sha256(actions: Sequence[dict]) -> str:
    """SHA-256 of the steps as canonical JSON (sorted keys, no spaces): equal steps, equal hash."""
    text = json.dumps(list(actions), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class Trajectory:
    """``actions``: one stored step per action; ``rewards``: the steps whose reward was not 0, as [step, reward]
    (None when the source has no rewards); ``total_reward``: their sum as the source gave it."""

    actions: tuple[dict, ...]
    source: str
    reset_frame: bool
    rewards: Optional[tuple[tuple[int, float], ...]] = None
    total_reward: Optional[float] = None

    @property
    def steps(self) -> int:
        return len(self.actions)

    @property
    def sha256(self) -> str:
        return actions_sha256(self.actions)

    def expected_frames(self) -> int:
        return self.steps + (1 if self.reset_frame else 0)

    def frames_problem(self, frames: int, actions_file: str) -> Optional[str]:
        """Why a video of ``frames`` frames does not go with these actions, or None."""
        if frames == self.expected_frames():
            return None
        why = "one per frame after the reset frame" if self.reset_frame else "one per frame"
        return (f"{actions_file}: {self.steps} actions for a video of {frames} frames "
                f"(expected {self.expected_frames()} frames: {why})")

    def reward_list(self) -> Optional[list[list]]:
        return None if self.rewards is None else [[int(t), float(r)] for t, r in self.rewards]


def sparse_rewards(rewards: Sequence[float]) -> tuple[tuple[int, float], ...]:
    """[0, 0, 1.0, 0] -> ((2, 1.0),): rewards of a whole episode are mostly 0."""
    out = []
    for t, r in enumerate(rewards):
        r = float(r)
        if not math.isfinite(r):
            raise ValueError(f"reward of step {t} is not a finite number: {r!r}")
        if r != 0.0:
            out.append((t, r))
    return tuple(out)
