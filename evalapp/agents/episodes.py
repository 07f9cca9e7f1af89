"""The one loop in which an agent acts in the embedded world: every episode outside ``evalapp/sim`` is played here.

:func:`run_episodes` steps B worlds in lockstep: each step it asks ``act`` for one action per world, steps each world
still going (:func:`step_world`, the one ``env.step`` call) and hands each :class:`Step` to ``after``, which records
what its caller keeps (frames, actions, rewards, scores) and says when that episode is over. The rollouts' film_unit,
training data, reference videos, evaluate-agents, weights_eval and ``evalapp sim record`` (:func:`play`) all call
it; human play, which steps one action at a time on its own clock, calls :func:`step_world`.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Optional

import numpy as np

from ..sim.tasks.base import finished
from .policies import PLAYERS

if TYPE_CHECKING:
    from ..sim.env import SimEnv

POLICIES = PLAYERS  # what `evalapp sim record --policy` plays


@dataclass(frozen=True)
class Step:
    """World ``i``'s step ``t`` (0 = the first): the action taken and what the world answered."""

    i: int
    t: int
    action: Any
    obs: dict
    reward: float
    terminated: bool
    truncated: bool
    info: dict


def step_world(env: SimEnv, action: Any, i: int = 0, t: int = 0) -> Step:
    """One step of ``env`` with ``action`` (a bad action raises here, before anything of it is recorded)."""
    obs, reward, terminated, truncated, info = env.step(action)
    return Step(i, t, action, obs, reward, terminated, truncated, info)


def run_episodes(envs: Sequence[SimEnv], act: Callable[[int, list, list], Sequence], steps: int,
                 observations: Sequence[dict], infos: Sequence[dict],
                 after: Optional[Callable[[Step], bool]] = None, before: Optional[Callable[[int], None]] = None,
                 on_step: Optional[Callable[[int], None]] = None, ended: Iterable[int] = ()) -> tuple[list, list]:
    """Step ``envs`` (already reset: their ``observations`` and ``infos``) in lockstep for at most ``steps`` steps.

    Each step ``t``: ``before(t)`` (it may raise to abandon them all), then ``act(t, observations, infos)`` gives one
    action per world (every world's latest observation, so a batch keeps its shape); ``None`` ends that episode
    without stepping it. Each world still going is stepped in order, and ``after(step)`` answering True ends its
    episode. ``on_step(n)`` follows each step with the number of episodes still going. The loop stops early once
    every episode has ended (``ended``: those over before the first step). Returns the last observations and infos.
    """
    observations, infos = list(observations), list(infos)
    done = set(ended)
    for t in range(steps):
        if len(done) == len(envs):
            break
        if before is not None:
            before(t)
        for i, (env, a) in enumerate(zip(envs, act(t, observations, infos))):
            if i in done:
                continue
            if a is None:
                done.add(i)
                continue
            s = step_world(env, a, i, t)
            observations[i], infos[i] = s.obs, s.info
            if after is not None and after(s):
                done.add(i)
        if on_step is not None:
            on_step(len(envs) - len(done))
    return observations, infos


def run_players(envs: Sequence[SimEnv], players: Sequence[Callable], steps: int, observations: Sequence[dict],
                infos: Sequence[dict], after: Optional[Callable[[Step], bool]] = None) -> tuple[list, list]:
    """:func:`run_episodes` with one player per world (``player(obs, env) -> action``: an expert, a baseline)."""
    return run_episodes(envs, lambda t, obs, _infos: [p(o, env) for p, o, env in zip(players, obs, envs)], steps,
                        observations, infos, after)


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
    """One episode of a task with one of the world's own baselines (:data:`POLICIES`: what ``evalapp sim record``
    and the world's tests run): ``steps`` steps (or until truncation, or with ``until_top`` until the task's top rung
    and its success are both reached: :func:`~evalapp.sim.tasks.base.finished`) from the task's own start or
    (``start="group"``) its group's; ``on_frame(pov)`` gets every frame, the first included."""
    from ..sim.env import make_env
    from .policies import make_player

    env = make_env(task_id, seed=seed, render_size=render_size, max_steps=steps, start=start)
    if policy == "scripted" and start == "group":
        from ..sim.experts.shared import make_start_expert
        player = make_start_expert(env.task)
    else:
        player = make_player(policy, task_id, seed)
    obs, info = env.reset()
    player.reset(env)
    if on_frame is not None:
        on_frame(obs["pov"])
    events = []               # one list of event names per step played

    def after(s: Step) -> bool:
        events.append(s.info["events"])
        if on_frame is not None:
            on_frame(s.obs["pov"])
        return s.truncated or (until_top and finished(s.info))

    _, (info,) = run_players([env], [player], steps, [obs], [info], after)
    return Episode(task_id, seed, len(events), int(info["level"]), int(info["max_level"]), bool(info["success"]),
                   events)
