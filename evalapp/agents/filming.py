"""Filming: one agent's episodes of the embedded world in lockstep, each frame encoded as it is made.

An :class:`EpisodeSpec` is one video to make: agent, task, episode index k, world seed and length. Episode k of a
task uses the same world seed for every agent (:func:`~evalapp.agents.seeds.world_seed`), so two videos of a judged
pair can show the same world; every task starts from its group's start (:data:`ARENA_START`). :func:`film_unit`
steps a batch of episodes of one agent through :func:`~evalapp.agents.episodes.run_episodes` (GROOT then makes one
batched forward per step), renders each frame once at the render size and encodes it into the serving format
(:class:`~evalapp.media.writer.VideoWriter`) while the episode runs. It touches no database: a Ray worker films,
the driver registers (:mod:`evalapp.rollout.runner`). An agent that fails an episode
(:class:`~evalapp.agents.failures.AgentFailed`: a python agent's bad action, a remote agent that stopped answering)
fails that episode alone: its half video is thrown away, the unit's other episodes go on, and the failure is
returned beside the videos.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Optional, Sequence

from ..formats.trajectory import Trajectory, compact_action, sparse_rewards
from ..media.writer import DEFAULT_SIZE, VideoWriter, new_tmp_path
from .episodes import Step, run_episodes
from .failures import AgentFailed
from .registry import AgentSpec, make_policy

if TYPE_CHECKING:
    from .references import References


class Cancelled(Exception):
    """The job was cancelled while an episode ran (its half video was thrown away)."""


@dataclass(frozen=True)
class EpisodeSpec:
    agent: str
    task: str
    episode: int
    seed: int
    steps: int

    def key(self) -> tuple:
        return (self.agent, self.task, self.seed, self.episode)


# where the arena's episodes start: every task of a group from the group's one start (evalapp/sim/tasks/groups.py),
# so the first frames do not tell the task; reference videos come from each task's own start
ARENA_START = "group"


@dataclass
class Filmed:
    """One finished episode's video file (not registered yet) and what its row needs."""

    episode: EpisodeSpec
    path: Path
    frames: int
    level: Optional[int]
    success: Optional[bool]
    trajectory: Trajectory
    seconds: float


@dataclass
class Failed:
    """One episode the agent failed (nothing of it was kept): why, in a sentence naming agent and step."""

    episode: EpisodeSpec
    error: str

    def row(self) -> dict:
        return {**asdict(self.episode), "error": self.error}


def film_unit(spec: AgentSpec, episodes: Sequence[EpisodeSpec], tmp_folder: str | Path,
              size: tuple[int, int] = DEFAULT_SIZE, references: Optional[References] = None,
              should_stop: Optional[Callable[[], bool]] = None,
              on_step: Optional[Callable[[int], None]] = None) -> list[Filmed | Failed]:
    """Run ``episodes`` of one agent in lockstep, each encoded to a temp file under ``tmp_folder``'s store
    temp folder (``new_tmp_path``). Touches no database: a Ray worker films, the driver registers. Returns one
    :class:`Filmed` or :class:`Failed` per episode, in order.

    ``should_stop`` is polled every 20 steps; when it answers True the unfinished videos are thrown away and
    :class:`Cancelled` is raised. Any other error likewise leaves nothing behind.
    """
    from ..sim.env import make_env

    t0 = time.perf_counter()
    envs = [make_env(e.task, seed=e.seed, render_size=tuple(size), max_steps=e.steps, start=ARENA_START)
            for e in episodes]
    started = [env.reset() for env in envs]
    observations, infos = [o for o, _ in started], [i for _, i in started]
    failed: dict[int, str] = {}
    writers: list[VideoWriter] = []
    policy = None
    try:
        policy = make_policy(spec, references)
        policy.reset(envs, episodes)
    except AgentFailed as e:
        failed = {i: str(e) for i in range(len(episodes))}
    taken: list[list[dict]] = [[] for _ in episodes]  # each episode's actions as stored steps, kept with its video
    rewards: list[list[float]] = [[] for _ in episodes]
    steps = episodes[0].steps

    def before(t: int) -> None:
        if should_stop is not None and t % 20 == 0 and should_stop():
            raise Cancelled()

    def act(t: int, observations: list, infos: list) -> list:
        try:
            actions = policy.act(observations, envs, infos)
        except AgentFailed as e:
            actions = [e] * len(episodes)
        for i, a in enumerate(actions):
            if isinstance(a, AgentFailed) and i not in failed:
                failed[i] = str(a)
                writers[i].abort()  # the half video is never kept
        return [None if isinstance(a, AgentFailed) else a for a in actions]

    def after(s: Step) -> bool:  # a bad action failed in the step, before it is stored
        taken[s.i].append(compact_action(s.action))
        rewards[s.i].append(s.reward)
        writers[s.i].write(s.obs["pov"])
        return False

    try:
        writers = [VideoWriter(new_tmp_path(tmp_folder)) for _ in episodes]  # the serving size, whatever the render size
        for i in failed:
            writers[i].abort()
        _, infos = run_episodes(envs, act, steps, observations, infos, after, before, on_step, ended=list(failed))
        frames = [0 if i in failed else w.close() for i, w in enumerate(writers)]
    except BaseException:
        for w in writers:
            w.abort()
        raise
    finally:
        if policy is not None:
            policy.close()
    elapsed = (time.perf_counter() - t0) / len(episodes)
    out: list[Filmed | Failed] = []
    for i, (e, w, n, info, acts, rs) in enumerate(zip(episodes, writers, frames, infos, taken, rewards)):
        if i in failed:
            out.append(Failed(e, f"agent {spec.name!r} on {e.task} episode {e.episode} (world seed {e.seed}): "
                                 f"{failed[i]}"))
            continue
        level, success = info.get("level"), info.get("success")
        trajectory = Trajectory(tuple(acts), "rollout", reset_frame=False, rewards=sparse_rewards(rs),
                                total_reward=float(sum(rs)))
        out.append(Filmed(e, w.path, n, None if level is None else int(level),
                          None if success is None else bool(success), trajectory, elapsed))
    return out
