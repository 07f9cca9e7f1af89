"""Play one episode of a task with a built-in policy (scripted expert, random, noop): what
`evalapp sim record` and `evalapp sim sheet` run. Agents live elsewhere (evalapp/rollout, groot)."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..sim.actions import BUTTONS, noop
from ..sim.tasks.base import finished

if TYPE_CHECKING:
    from ..sim.env import SimEnv
    from ..sim.experts import Expert

POLICIES = ("scripted", "random", "noop")


# The two keys that open and close screens, held with a small probability each step. A random action in VPT's or
# MineRL's action space presses them like any other key; without them a random player whose right click opens a
# crafting table stays in that screen to the end of the episode. At p = 0.15 the inventory would toggle every few
# steps; at these a screen opens about once per 100 steps and stays open about 25 (about 20% of the time).
P_SCREEN_KEYS = {"inventory": 0.01, "ESC": 0.03}


class RandomPolicy:
    """Uniform-ish random MineRL actions (each button held with p = 0.15, ``inventory`` and ``ESC`` with
    :data:`P_SCREEN_KEYS`, camera ~ N(0, 5 degrees)), seeded so a recording can be replayed. The baseline every
    expert must beat."""

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng([seed, 99])
        self.screen_rng = np.random.default_rng([seed, 98])   # its own stream: the other draws are unchanged

    def reset(self, env: SimEnv) -> None:
        pass

    def __call__(self, obs: dict[str, Any], env: SimEnv) -> dict:
        a = {k: int(self.rng.random() < 0.15) for k in BUTTONS if k not in ("ESC", "inventory")}
        a["camera"] = np.clip(self.rng.normal(0, 5, 2), -20, 20)
        for k, p in P_SCREEN_KEYS.items():
            a[k] = int(self.screen_rng.random() < p)
        return a


class NoopPolicy:
    def reset(self, env: SimEnv) -> None:
        pass

    def __call__(self, obs: dict[str, Any], env: SimEnv) -> dict:
        return noop()


def make_policy(name: str, task_id: str, seed: int = 0) -> Expert | RandomPolicy | NoopPolicy:
    if name == "scripted":
        from ..sim.experts import make_expert
        return make_expert(task_id)
    if name == "random":
        return RandomPolicy(seed)
    if name == "noop":
        return NoopPolicy()
    raise ValueError(f"unknown policy {name!r}; choose one of {', '.join(POLICIES)}")


@dataclass
class Episode:
    task: str
    seed: int
    steps: int
    level: int
    max_level: int
    success: bool
    events: list = field(default_factory=list)

    def summary(self) -> dict:
        return {"task": self.task, "seed": self.seed, "steps": self.steps, "level": self.level,
                "max_level": self.max_level, "success": self.success}


def play(task_id: str, policy: str = "scripted", seed: int = 0, steps: int = 600,
         render_size: tuple[int, int] = (640, 360), on_frame: Callable[[np.ndarray], object] | None = None,
         until_top: bool = False, start: str = "task") -> Episode:
    """Run ``steps`` steps (or until truncation, or with ``until_top`` until the task's top rung and its success are
    both reached: :func:`~.tasks.base.finished`) from the task's own start or (``start="group"``) its group's;
    ``on_frame(pov)`` gets every frame, the first included."""
    from ..sim.env import make_env
    env = make_env(task_id, seed=seed, render_size=render_size, max_steps=steps, start=start)
    if policy == "scripted" and start == "group":
        from ..sim.experts.shared import make_start_expert
        pol = make_start_expert(env.task)
    else:
        pol = make_policy(policy, task_id, seed)
    obs, info = env.reset()
    pol.reset(env)
    if on_frame is not None:
        on_frame(obs["pov"])
    events = []               # one list of event names per step played
    for _ in range(steps):
        obs, _, _, truncated, info = env.step(pol(obs, env))
        events.append(info["events"])
        if on_frame is not None:
            on_frame(obs["pov"])
        if truncated or (until_top and finished(info)):
            break
    return Episode(task_id, seed, len(events), int(info["level"]), int(info["max_level"]), bool(info["success"]),
                   events)
