"""The episode runner: films one agent's episodes in the embedded world (:func:`evalapp.agents.episodes.run_episodes`).

An :class:`EpisodeSpec` is one video to make: agent, task, episode index k, world seed and length.
Episode k of a task uses the same world seed for every agent (:func:`evalapp.agents.seeds.world_seed`), so two videos of a
judged pair can show the same world. :func:`film_unit` steps a batch of episodes of one agent in
lockstep (GROOT then makes one batched forward per step), renders each frame once at the render size and
encodes it (scaled into the serving format when the sizes differ) while the episode runs;
:func:`register_filmed` registers each finished video with its programmatic rubric level and the actions that
made it. An agent that fails an episode
(:class:`~evalapp.agents.failures.AgentFailed`: a python agent's bad action, a remote agent that stopped answering)
fails that episode alone: its half video is thrown away, the unit's other episodes go on, and the failure is
returned beside the videos.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Optional, Sequence

from ..agents.failures import AgentFailed
from ..errors import InvalidInput
from ..formats.trajectory import Trajectory, compact_action, sparse_rewards
from ..suggest import did_you_mean
from ..agents.registry import AgentSpec
from ..agents.episodes import Step, run_episodes
from ..agents.registry import make_policy
from ..agents.seeds import world_seed
from ..media.writer import DEFAULT_SIZE, VideoWriter, new_tmp_path
from .register import register_video

if TYPE_CHECKING:
    from ..store.db import Database
    from ..agents.references import References


class RolloutError(InvalidInput):
    """A rollout that cannot start (bad tasks, agents, sizes); the message says what to fix."""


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


def resolve_tasks(text: str | Sequence[str]) -> list[str]:
    """``all`` | ``group:G`` | ``id,id,...`` -> task ids the embedded world implements (sorted as given)."""
    from ..sim.tasks import SPECS, TASKS

    items = [t.strip() for t in (text.split(",") if isinstance(text, str) else text) if t.strip()]
    if not items:
        raise RolloutError("no tasks given: use all, group:G or a comma-separated list of task ids")
    out: list[str] = []
    for item in items:
        if item == "all":
            out += sorted(TASKS)
        elif item.startswith("group:"):
            g = item.split(":", 1)[1]
            groups = sorted({s.group for s in SPECS.values()})
            if g not in groups:
                raise RolloutError(f"unknown task group {g!r} (groups: {', '.join(groups)}){did_you_mean(g, groups)}")
            ids = sorted(t for t in TASKS if SPECS[t].group == g)
            if not ids:
                raise RolloutError(f"the embedded world implements no task of group {g!r} yet "
                                   f"(implemented: {', '.join(sorted(TASKS))})")
            out += ids
        elif item in TASKS:
            out.append(item)
        elif item in SPECS:
            raise RolloutError(f"task {item!r} is a SkillForge task the embedded world does not implement yet "
                               f"(implemented: {', '.join(sorted(TASKS))})")
        else:
            raise RolloutError(f"unknown task {item!r}{did_you_mean(item, list(TASKS) + list(SPECS))}"
                               f" (implemented: {', '.join(sorted(TASKS))})")
    seen, unique = set(), []
    for t in out:
        if t not in seen:
            seen.add(t)
            unique.append(t)
    return unique


def plan_episodes(agents: Sequence[str], tasks: Sequence[str], episodes: int, steps: int, base_seed: int
                  ) -> list[EpisodeSpec]:
    """Every (agent, task, k) to make, task-major so that the first videos already form judgeable pairs."""
    if episodes < 1:
        raise RolloutError(f"--episodes must be at least 1, got {episodes}")
    if steps < 1:
        raise RolloutError(f"--steps must be at least 1, got {steps}")
    return [EpisodeSpec(a, t, k, world_seed(base_seed, t, k), steps)
            for t in tasks for k in range(episodes) for a in agents]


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


@dataclass
class UnitOutcome:
    """What one unit gave: the registered videos' dicts and the failed episodes' (``Failed.row``)."""

    made: list[dict]
    failed: list[dict]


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


def register_filmed(db: Database, video_dir: str | Path, spec: AgentSpec, filmed: Sequence[Filmed | Failed],
                    size: tuple[int, int], force: bool = False) -> UnitOutcome:
    """Register filmed episodes (one transaction each); failed ones are passed on. Temp files never stay."""
    out = UnitOutcome([], [f.row() for f in filmed if isinstance(f, Failed)])
    videos = [f for f in filmed if isinstance(f, Filmed)]
    try:
        for f in videos:
            e = f.episode
            reg = register_video(db, video_dir, f.path, e.agent, spec.kind, e.task, e.seed, e.episode, f.level,
                                 f.success, f.frames, tuple(size), force=force, trajectory=f.trajectory)
            out.made.append({**asdict(e), "video_id": reg.video_id, "path": reg.path, "action": reg.action,
                             "level": f.level, "success": f.success, "frames": f.frames, "seconds": f.seconds})
    finally:
        for f in videos:
            f.path.unlink(missing_ok=True)  # only left if registering failed half way
    return out
