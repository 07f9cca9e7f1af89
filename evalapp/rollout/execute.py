"""A whole rollout: plan, skip what exists, run the rest in worker processes, report progress.

Workers are separate processes (``spawn``: a clean interpreter each, no forked numba/torch thread pools),
each with ``cores // workers`` threads for the renderer and torch. Every process opens its own database
connection and registers the videos it made, one transaction per video, so a run killed at any moment
has registered only whole videos; :func:`~evalapp.rollout.register.clean_stray` tidies the rest at the next
start. Rerunning skips (agent, task, world seed, episode) already present; ``force`` remakes them.
"""
from __future__ import annotations

import os
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Optional, Sequence

from ..store.catalog import task_ids
from ..store.jobs import cancel_requested
from ..store.rollouts import rollout_keys
from .agents import KIND, AgentSpec, sees_reference
from .runner import Cancelled, EpisodeSpec, RolloutError, plan_episodes, run_unit
from ..media.writer import DEFAULT_SIZE
from .register import clean_stray

if TYPE_CHECKING:
    from ..store.db import Database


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


def check_runnable(db: Database, specs: Sequence[AgentSpec], tasks: Sequence[str]) -> None:
    """Refuse early what would fail later: tasks not in the database, a kind that cannot run some of the tasks
    (scripted agents without experts)."""
    known = set(task_ids(db))
    missing = [t for t in tasks if t not in known]
    if missing:
        raise RolloutError(f"tasks {', '.join(missing)} are not in the database; run `evalapp init` first")
    for kind in sorted({s.kind for s in specs}):
        cannot_run = KIND[kind].cannot_run
        msg = cannot_run(tasks) if cannot_run is not None else None
        if msg:
            raise RolloutError(msg)


def units(specs: Sequence[AgentSpec], todo: Sequence[EpisodeSpec]) -> list[tuple[AgentSpec, list[EpisodeSpec]]]:
    """Work units: batches of one agent's episodes (GROOT: up to its batch size, others: one each), the
    largest batches first."""
    by_name = {s.name: s for s in specs}
    out: list[tuple[AgentSpec, list[EpisodeSpec]]] = []
    pending: dict[str, list[EpisodeSpec]] = {}
    for e in todo:
        spec = by_name[e.agent]
        pending.setdefault(e.agent, []).append(e)
        if len(pending[e.agent]) >= spec.batch:
            out.append((spec, pending.pop(e.agent)))
    for name, eps in pending.items():
        out.append((by_name[name], eps))
    # longest first (stable: task-major within a size): a GROOT batch left for the end would run alone while the
    # other workers idle (the demo's three GROOT-kind batches did, after the one-episode units)
    return sorted(out, key=lambda unit: -len(unit[1]))


# ---------------------------------------------------------------------------------------------- child processes

_CHILD: dict = {}


def _init_child(threads: int) -> None:
    os.environ["NUMBA_NUM_THREADS"] = str(threads)
    os.environ["OMP_NUM_THREADS"] = str(threads)
    os.environ["MKL_NUM_THREADS"] = str(threads)
    import torch  # loaded after the variables above, which it reads; the web and CLI import this module torch-free

    torch.set_num_threads(threads)


def _stop_checker(db: Database, job_id: Optional[int]) -> Optional[Callable[[], bool]]:
    if job_id is None:
        return None
    last = [0.0, False]

    def check() -> bool:
        now = time.monotonic()
        if now - last[0] >= 2.0:
            last[0], last[1] = now, cancel_requested(db, job_id)
        return last[1]
    return check


def _child_unit(db_url: str, video_dir: str, refs_dir: str, spec: dict, episodes: list[dict], size: tuple[int, int],
                force: bool,
                job_id: Optional[int]) -> dict:
    from ..store.db import Database
    from .references import References

    if "db" not in _CHILD or _CHILD["db"].url != db_url:
        _CHILD["db"] = Database(db_url)
        _CHILD["refs"] = References(refs_dir)
    db = _CHILD["db"]
    try:
        got = run_unit(AgentSpec(**spec), [EpisodeSpec(**e) for e in episodes], db, video_dir, size=size,
                       force=force, references=_CHILD["refs"], should_stop=_stop_checker(db, job_id))
    except Cancelled:
        return {"cancelled": True, "made": [], "failed": []}
    return {"cancelled": False, "made": got.made, "failed": got.failed}


# ---------------------------------------------------------------------------------------------- the rollout

def run_rollout(db: Database, video_dir: str | Path, refs_dir: str | Path, specs: Sequence[AgentSpec],
                tasks: Sequence[str], episodes: int, steps: int, seed: int = 0, workers: int = 1,
                size: tuple[int, int] = DEFAULT_SIZE, force: bool = False,
                progress: Optional[Callable[[int, dict | None], None]] = None,
                should_stop: Optional[Callable[[], bool]] = None, job_id: Optional[int] = None,
                threads: Optional[int] = None, backend: str = "local",
                address: Optional[str] = None) -> RolloutSummary:
    """Make every missing video of ``specs`` x ``tasks`` x ``episodes``. ``progress(n, video)`` is called with
    the number of episodes just finished and the video's dict, or a failed episode's (with ``error``; once at the
    start with 0 and ``{"todo", "skipped", "planned"}``, when the plan is known). An episode its agent failed is
    in ``summary.failed``; the other episodes and agents go on. ``backend``: ``local`` (``workers`` processes
    here) or ``ray`` (one Ray task per unit on the cluster at ``address``, evalapp.rollout.ray_backend)."""
    from .references import BIAS, References

    t0 = time.perf_counter()
    if workers < 1:
        raise RolloutError(f"--workers must be at least 1, got {workers}")
    check_runnable(db, specs, tasks)
    summary = RolloutSummary(cleaned=clean_stray(db, video_dir))
    plan = plan_episodes([s.name for s in specs], tasks, episodes, steps, seed)
    summary.planned = len(plan)
    have = set() if force else rollout_keys(db, [s.name for s in specs], tasks)
    todo = [e for e in plan if e.key() not in have]
    summary.skipped = len(plan) - len(todo)
    refs = References(refs_dir)
    for spec in specs:  # references are made here, once, before any worker needs them (VPT(bc) needs none)
        if sees_reference(spec) and any(e.agent == spec.name for e in todo):
            for t in sorted({e.task for e in todo if e.agent == spec.name}):
                refs.ensure(t)
            if spec.settings.get("cond_scale", 0) > 0:
                refs.ensure(BIAS)
    work = units(specs, todo)
    if progress is not None:
        progress(0, {"todo": len(todo), "skipped": summary.skipped, "planned": summary.planned})

    def account(result: dict) -> None:
        for m in result["made"]:
            summary.made.append(m)
            if progress is not None:
                progress(1, m)
        for f in result.get("failed", ()):
            summary.failed.append(f)
            if progress is not None:
                progress(1, f)
        if result["cancelled"]:
            summary.cancelled = True

    workers = max(1, min(workers, len(work) or 1))
    if backend == "ray":
        from .ray_backend import run_units_on_ray

        stop = should_stop or _stop_checker(db, job_id)
        summary.cancelled = run_units_on_ray(db, video_dir, refs_dir, work, tuple(size), force, account, stop,
                                             address) if work else False
    elif backend != "local":
        raise RolloutError(f"unknown rollout backend {backend!r} (local or ray)")
    elif workers == 1:
        stop = should_stop or _stop_checker(db, job_id)
        for spec, eps in work:
            if stop is not None and stop():
                summary.cancelled = True
                break
            try:
                got = run_unit(spec, eps, db, video_dir, size=size, force=force, references=refs, should_stop=stop)
            except Cancelled:
                summary.cancelled = True
                break
            account({"cancelled": False, "made": got.made, "failed": got.failed})
    else:
        threads = threads or max(1, (os.cpu_count() or 1) // workers)
        db_url = db.url
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"), initializer=_init_child,
                                 initargs=(threads,)) as pool:
            futures = {pool.submit(_child_unit, db_url, str(video_dir), str(refs_dir), asdict(spec),
                                   [asdict(e) for e in eps], tuple(size), force, job_id) for spec, eps in work}
            try:
                while futures:
                    done, futures = wait(futures, timeout=1.0, return_when=FIRST_COMPLETED)
                    for f in done:
                        account(f.result())
                    if summary.cancelled or (should_stop is not None and should_stop()):
                        summary.cancelled = True
                        for f in futures:
                            f.cancel()
                        break
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
    summary.seconds = time.perf_counter() - t0
    return summary
