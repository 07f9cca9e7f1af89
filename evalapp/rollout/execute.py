"""A whole rollout, in four steps that each run once, in this order:

1. plan (:func:`plan_rollout`): what to film (agents, episodes, world seeds, lengths, size), from one read of the
   store (the tasks it knows, the videos it has: those are skipped, unless ``force`` remakes them);
2. references (:func:`make_references`): every reference video the plan's agents are conditioned on, made up
   front, before any episode runs;
3. run (:func:`run_plan`): a backend (:mod:`evalapp.rollout.backends`: here, worker processes, or Ray) films the
   plan's units (one agent's batch of episodes each);
4. register: each unit's videos stored as it ends, one transaction per video, so a run killed at any moment has
   registered only whole videos; :func:`~evalapp.rollout.register.clean_stray` tidies the rest when the next run
   starts.

:func:`run_rollout` is the four in one call.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Callable, NamedTuple, Optional, Sequence

from ..store.rollouts import rollout_plan_facts
from ..media.video_format import SERVING
from ..agents.registry import KIND, AgentSpec, sees_reference
from .backends import Filming, Unit, backend_for
from ..agents.filming import EpisodeSpec
from .runner import RolloutError, UnitOutcome, plan_episodes
from ..media.writer import DEFAULT_SIZE
from .register import clean_stray

if TYPE_CHECKING:
    from ..store.db import Database
    from ..agents.references import References

class Progress(NamedTuple):
    """One report of a running rollout: ``n`` episodes just finished and ``info``, the video's dict or a failed
    episode's (with ``error``); the first report, before any episode, is ``n`` 0 with ``{"todo", "skipped",
    "planned"}``. A rollout hands its reports to a sink it is given (``queue.put``, a job's row, a log line)."""

    n: int
    info: Optional[dict]


Sink = Callable[[Progress], object]


@dataclass
class RolloutSummary:
    planned: int = 0
    skipped: int = 0
    made: list = field(default_factory=list)  # one dict per registered video
    failed: list = field(default_factory=list)  # one dict per episode its agent failed (runner.Failed.row)
    cleaned: list = field(default_factory=list)  # stray files removed at start
    cancelled: bool = False
    seconds: float = 0.0

    @property
    def frames(self) -> int:
        return sum(int(m["frames"]) for m in self.made)

    def text(self) -> str:
        fps = self.frames / self.seconds if self.seconds > 0 else 0.0
        head = (f"made {len(self.made)} videos, skipped {self.skipped} already present (of {self.planned} planned)"
                f"; {self.frames} frames in {self.seconds:.1f} s ({fps:.1f} frames/s)")
        if self.cleaned:
            head += f"; removed {len(self.cleaned)} stray files of an interrupted run"
        if self.failed:
            head += f"; {len(self.failed)} episode{'s' if len(self.failed) != 1 else ''} FAILED"
        if self.cancelled:
            head += "; CANCELLED before the end"
        return head

    def failures(self) -> str:
        """One line per failed episode (empty when none failed)."""
        return "\n".join(f["error"] for f in self.failed)


@dataclass(frozen=True)
class RolloutPlan:
    """What a rollout films: the episodes of ``specs`` not present yet (``todo``, task-major), of ``planned`` in
    all, ``steps`` frames each, rendered at ``size``; ``force``: present ones are remade (then ``todo`` is every
    planned episode)."""

    specs: tuple[AgentSpec, ...]
    todo: tuple[EpisodeSpec, ...]
    planned: int
    steps: int
    size: tuple[int, int] = DEFAULT_SIZE
    force: bool = False
    lengths: dict = field(default_factory=dict, compare=False)  # the tasks' videos by length (store.video_lengths)
    started: float = field(default_factory=time.perf_counter, compare=False)  # when planning began

    @property
    def skipped(self) -> int:
        return self.planned - len(self.todo)

    def references(self) -> list[str]:
        """The reference videos the episodes to film are conditioned on (VPT(bc) needs none): each GROOT-kind
        agent's tasks, and the bias video for those with a condition scale."""
        from ..agents.references import BIAS

        keys: list[str] = []
        for spec in self.specs:
            tasks = sorted({e.task for e in self.todo if e.agent == spec.name})
            if sees_reference(spec) and tasks:
                keys += tasks + ([BIAS] if spec.settings.get("cond_scale", 0) > 0 else [])
        return list(dict.fromkeys(keys))

    def units(self) -> list[Unit]:
        """Work units: batches of one agent's episodes (GROOT: up to its batch size, others: one each), the
        largest batches first."""
        by_name = {s.name: s for s in self.specs}
        out: list[Unit] = []
        pending: dict[str, list[EpisodeSpec]] = {}
        for e in self.todo:
            spec = by_name[e.agent]
            pending.setdefault(e.agent, []).append(e)
            if len(pending[e.agent]) >= spec.batch:
                out.append((spec, pending.pop(e.agent)))
        for name, eps in pending.items():
            out.append((by_name[name], eps))
        # longest first (stable: task-major within a size): a GROOT batch left for the end would run alone while
        # the other workers idle (the demo's three GROOT-kind batches did, after the one-episode units)
        return sorted(out, key=lambda unit: -len(unit[1]))


def plan_rollout(db: Database, specs: Sequence[AgentSpec], tasks: Sequence[str], episodes: int, steps: int,
                 seed: int = 0, size: tuple[int, int] = DEFAULT_SIZE, force: bool = False) -> RolloutPlan:
    """Every (agent, task, episode) of ``specs`` x ``tasks`` x ``episodes`` not stored yet. Refuses early what
    would fail later: tasks not in the database, a kind that cannot run some of the tasks (scripted agents
    without experts)."""
    started = time.perf_counter()
    facts = rollout_plan_facts(db, [s.name for s in specs], tasks, SERVING.key)
    missing = [t for t in tasks if t not in facts.tasks]
    if missing:
        raise RolloutError(f"tasks {', '.join(missing)} are not in the database; run `evalapp init` first")
    for kind in sorted({s.kind for s in specs}):
        cannot_run = KIND[kind].cannot_run
        msg = cannot_run(tasks) if cannot_run is not None else None
        if msg:
            raise RolloutError(msg)
    plan = plan_episodes([s.name for s in specs], tasks, episodes, steps, seed)
    have = set() if force else facts.present
    return RolloutPlan(tuple(specs), tuple(e for e in plan if e.key() not in have), len(plan), steps, tuple(size),
                       force, facts.lengths, started)


def make_references(plan: RolloutPlan, refs_dir: str | Path) -> References:
    """The instance's reference videos, with every one the plan needs made now (before any worker needs them)."""
    from ..agents.references import References

    refs = References(refs_dir)
    for key in plan.references():
        refs.ensure(key)
    return refs


def run_plan(plan: RolloutPlan, db: Database, video_dir: str | Path, references: References, workers: int = 1,
             backend: str = "local", address: Optional[str] = None, job_id: Optional[int] = None,
             progress: Optional[Sink] = None) -> RolloutSummary:
    """Film and register the plan's episodes on ``backend`` (:func:`~evalapp.rollout.backends.backend_for`).
    ``progress`` gets a :class:`Progress` once at the start, then one per finished or failed episode. A cancel of
    job ``job_id`` ends the run (``summary.cancelled``)."""
    summary = RolloutSummary(planned=plan.planned, skipped=plan.skipped, cleaned=clean_stray(db, video_dir))
    work = plan.units()
    if progress is not None:
        progress(Progress(0, {"todo": len(plan.todo), "skipped": summary.skipped, "planned": summary.planned}))

    def account(got: UnitOutcome) -> None:
        for m in got.made:
            summary.made.append(m)
            if progress is not None:
                progress(Progress(1, m))
        for f in got.failed:
            summary.failed.append(f)
            if progress is not None:
                progress(Progress(1, f))

    filming = Filming(db, Path(video_dir), references, plan.size, plan.force, job_id)
    runner = backend_for(backend, workers, len(work), address)
    summary.cancelled = runner.run(work, filming, account) if work else False
    summary.seconds = time.perf_counter() - plan.started
    return summary


def run_rollout(db: Database, video_dir: str | Path, refs_dir: str | Path, specs: Sequence[AgentSpec],
                tasks: Sequence[str], episodes: int, steps: int, seed: int = 0, workers: int = 1,
                size: tuple[int, int] = DEFAULT_SIZE, force: bool = False, progress: Optional[Sink] = None,
                job_id: Optional[int] = None, backend: str = "local", address: Optional[str] = None) -> RolloutSummary:
    """Make every missing video of ``specs`` x ``tasks`` x ``episodes``: plan, references, run and register
    (:func:`run_plan` says what ``progress`` hears). An episode its agent failed is in ``summary.failed``; the
    other episodes and agents go on. ``backend``: ``local`` (``workers`` processes here) or ``ray`` (one Ray task
    per unit on the cluster at ``address``)."""
    if workers < 1:
        raise RolloutError(f"--workers must be at least 1, got {workers}")
    plan = plan_rollout(db, specs, tasks, episodes, steps, seed, size, force)
    refs = make_references(plan, refs_dir)
    return run_plan(plan, db, video_dir, refs, workers, backend, address, job_id, progress)
