"""The rollout's episodes: which to film (:func:`resolve_tasks`, :func:`plan_episodes`: every (agent, task, k), the
same world seed for every agent) and the registering of what a unit filmed (:func:`register_filmed`: each finished
video with its programmatic rubric level and the actions that made it; the filming itself is
:func:`evalapp.agents.filming.film_unit`)."""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

from ..agents.filming import EpisodeSpec, Failed, Filmed
from ..agents.registry import AgentSpec
from ..agents.seeds import world_seed
from ..errors import InvalidInput
from ..suggest import did_you_mean
from .register import register_video

if TYPE_CHECKING:
    from ..store.db import Database


class RolloutError(InvalidInput):
    """A rollout that cannot start (bad tasks, agents, sizes); the message says what to fix."""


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


@dataclass
class UnitOutcome:
    """What one unit gave: the registered videos' dicts and the failed episodes' (``Failed.row``)."""

    made: list[dict]
    failed: list[dict]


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
