"""Where a rollout's units are filmed: here, one after the other (:class:`Inline`); in worker processes here
(:class:`ProcessPool`); or as Ray tasks on a cluster (:class:`Ray`). One interface, :meth:`Backend.run`: film
every unit of one agent's episodes (:func:`~evalapp.agents.filming.film_unit`), register its videos
(:meth:`Filming.register`, one transaction per video) and hand each unit's outcome to ``account`` as it arrives.

Process pool: workers are separate processes (``spawn``: a clean interpreter each, no forked numba/torch thread
pools), each with ``cores // workers`` threads for the renderer and torch; every process opens its own database
connection and registers the videos it made, so a run killed at any moment has registered only whole videos
(:func:`~evalapp.rollout.register.clean_stray` tidies the rest at the next start).

Ray: each unit is a Ray task. It films its episodes on whatever node Ray gives it, into a temporary folder there,
and returns the finished videos' bytes with what their rows need; the driver (the ``evalapp rollout`` or
``evalapp worker`` process) writes them into the instance's video store and registers them. So nodes need no shared
filesystem and no database access, and a video is registered only when its task's one result arrives: a worker that
dies mid-episode leaves nothing behind, Ray reruns its task (``max_retries``), and each video is registered exactly
once. GROOT agents read their checkpoint and reference videos by path on the node: on a multi-host cluster those
paths must exist on every node (a shared mount, or the same copy at the same place; docs/deploy.md).
"""
from __future__ import annotations

import os
import tempfile
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional, Protocol, Sequence

from ..store.jobs import cancel_requested
from ..agents.registry import AgentSpec
from ..agents.filming import Cancelled, EpisodeSpec, Failed, Filmed, film_unit
from .runner import RolloutError, UnitOutcome, register_filmed
from ..media.writer import new_tmp_path

if TYPE_CHECKING:
    from ..store.db import Database
    from ..agents.references import References

Unit = tuple[AgentSpec, list[EpisodeSpec]]  # one agent's episodes, filmed in lockstep
MAX_RETRIES = 3  # reruns of a unit whose worker died (Ray's own retry on worker death)


@dataclass(frozen=True)
class Filming:
    """Where a rollout's videos go and how they are made: the instance's database and video store, its reference
    videos, the render size, whether existing videos are replaced, and the job whose cancel request stops it."""

    db: Database
    video_dir: Path
    references: References
    size: tuple[int, int]
    force: bool = False
    job_id: Optional[int] = None

    def film(self, spec: AgentSpec, episodes: Sequence[EpisodeSpec], should_stop: Optional[Callable[[], bool]]
             ) -> UnitOutcome:
        """Film one unit here and register its videos."""
        return self.register(spec, film_unit(spec, episodes, self.video_dir, self.size, self.references, should_stop))

    def register(self, spec: AgentSpec, filmed: Sequence[Filmed | Failed]) -> UnitOutcome:
        """Store the filmed episodes' videos and rows (one transaction each); failed ones are passed on."""
        return register_filmed(self.db, self.video_dir, spec, filmed, self.size, self.force)

    def stop_checker(self) -> Optional[Callable[[], bool]]:
        """Whether the job's cancel was requested, asked of the database at most every 2 s (None: no job)."""
        if self.job_id is None:
            return None
        db, job_id = self.db, self.job_id
        last = [0.0, False]

        def check() -> bool:
            now = time.monotonic()
            if now - last[0] >= 2.0:
                last[0], last[1] = now, cancel_requested(db, job_id)
            return last[1]
        return check


class Backend(Protocol):
    def run(self, work: Sequence[Unit], filming: Filming, account: Callable[[UnitOutcome], None]) -> bool:
        """Film and register every unit, ``account`` each one's outcome as it arrives; True if a cancel ended the
        run first."""


def backend_for(name: str, workers: int, units: int, address: Optional[str] = None) -> Backend:
    """``local``: ``workers`` processes here (no more than there are units; one: in this process); ``ray``: the
    cluster at ``address``."""
    if name == "ray":
        return Ray(address)
    if name != "local":
        raise RolloutError(f"unknown rollout backend {name!r} (local or ray)")
    workers = max(1, min(workers, units or 1))
    return ProcessPool(workers) if workers > 1 else Inline()


# ---------------------------------------------------------------------------------------------- in this process

class Inline:
    """Every unit here, one after the other; a cancel is seen between units and every 20 steps of an episode."""

    def run(self, work: Sequence[Unit], filming: Filming, account: Callable[[UnitOutcome], None]) -> bool:
        stop = filming.stop_checker()
        for spec, eps in work:
            if stop is not None and stop():
                return True
            try:
                got = filming.film(spec, eps, stop)
            except Cancelled:
                return True
            account(got)
        return False


# ---------------------------------------------------------------------------------------------- worker processes

_CHILD: dict = {}


def _init_child(threads: int) -> None:
    os.environ["NUMBA_NUM_THREADS"] = str(threads)
    os.environ["OMP_NUM_THREADS"] = str(threads)
    os.environ["MKL_NUM_THREADS"] = str(threads)
    import torch  # loaded after the variables above, which it reads; the web and CLI import this module torch-free

    torch.set_num_threads(threads)


def _child_unit(db_url: str, video_dir: str, refs_dir: str, spec: dict, episodes: list[dict], size: tuple[int, int],
                force: bool, job_id: Optional[int]) -> dict:
    from ..store.db import Database
    from ..agents.references import References

    if "db" not in _CHILD or _CHILD["db"].url != db_url:
        _CHILD["db"] = Database(db_url)
        _CHILD["refs"] = References(refs_dir)
    filming = Filming(_CHILD["db"], Path(video_dir), _CHILD["refs"], size, force, job_id)
    try:
        got = filming.film(AgentSpec(**spec), [EpisodeSpec(**e) for e in episodes], filming.stop_checker())
    except Cancelled:
        return {"cancelled": True, "made": [], "failed": []}
    return {"cancelled": False, "made": got.made, "failed": got.failed}


class ProcessPool:
    """``workers`` spawned processes, each filming and registering the units it is given; each sees a cancel
    itself (every 20 steps), and the first unit that ends cancelled ends the run."""

    def __init__(self, workers: int, threads: Optional[int] = None):
        self.workers = workers
        self.threads = threads or max(1, (os.cpu_count() or 1) // workers)

    def run(self, work: Sequence[Unit], filming: Filming, account: Callable[[UnitOutcome], None]) -> bool:
        with ProcessPoolExecutor(max_workers=self.workers, mp_context=get_context("spawn"), initializer=_init_child,
                                 initargs=(self.threads,)) as pool:
            futures = {pool.submit(_child_unit, filming.db.url, str(filming.video_dir), str(filming.references.folder),
                                   asdict(spec), [asdict(e) for e in eps], tuple(filming.size), filming.force,
                                   filming.job_id) for spec, eps in work}
            cancelled = False
            try:
                while futures:
                    done, futures = wait(futures, timeout=1.0, return_when=FIRST_COMPLETED)
                    for f in done:
                        result = f.result()
                        cancelled = cancelled or result["cancelled"]
                        account(UnitOutcome(result["made"], result["failed"]))
                    if cancelled:
                        for f in futures:
                            f.cancel()
                        break
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
        return cancelled


# ---------------------------------------------------------------------------------------------- a Ray cluster

def _film_task(spec: dict, episodes: list[dict], size: tuple[int, int], refs_dir: str) -> list[dict]:
    """On a Ray worker: film the unit in a temporary folder and return each video's bytes and row values."""
    from ..agents.references import References

    refs = References(refs_dir) if Path(refs_dir).is_dir() else None
    with tempfile.TemporaryDirectory(prefix="evalapp-ray-") as tmp:
        filmed = film_unit(AgentSpec(**spec), [EpisodeSpec(**e) for e in episodes], tmp, size, refs)
        return [{"episode": asdict(f.episode), "error": f.error} if isinstance(f, Failed) else
                {"episode": asdict(f.episode), "data": f.path.read_bytes(), "frames": f.frames, "level": f.level,
                 "success": f.success, "trajectory": f.trajectory, "seconds": f.seconds} for f in filmed]


def connect(address: Optional[str]) -> Any:
    """The ``ray`` module, connected: to ``address`` (``auto``, ``ray://host:10001``, ``host:6379``), or, when
    Ray is already initialised in this process (a test's ``ray.init``), to that; else a local Ray is started."""
    try:
        import ray
    except ImportError:
        raise RolloutError("--backend ray needs the ray package (pip install ray; see pyproject.toml)") from None
    if not ray.is_initialized():
        try:
            ray.init(address=address, logging_level="WARNING", log_to_driver=False)
        except (ConnectionError, ValueError, RuntimeError) as e:
            raise RolloutError(f"cannot connect to Ray at {address or 'a new local cluster'}: {e}") from None
    return ray


class Ray:
    """One Ray task per unit on the cluster at ``address``; the videos are registered here as results arrive,
    and a cancel (seen here, between results) cancels the unfinished tasks."""

    def __init__(self, address: Optional[str] = None):
        self.address = address

    def run(self, work: Sequence[Unit], filming: Filming, account: Callable[[UnitOutcome], None]) -> bool:
        ray = connect(self.address)
        stop = filming.stop_checker()
        task = ray.remote(max_retries=MAX_RETRIES, retry_exceptions=False)(_film_task)
        pending = {task.remote(asdict(spec), [asdict(e) for e in eps], tuple(filming.size),
                               str(filming.references.folder)): spec for spec, eps in work}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
                for ref in done:
                    spec = pending.pop(ref)
                    account(filming.register(spec, _received(filming.video_dir, ray.get(ref))))
                if stop is not None and stop():
                    return True
            return False
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)


def _received(video_dir: Path, results: list[dict]) -> list[Filmed | Failed]:
    """A Ray task's results as filmed episodes, their videos written into the store's temp folder."""
    filmed: list[Filmed | Failed] = []
    for r in results:
        if "error" in r:
            filmed.append(Failed(EpisodeSpec(**r["episode"]), r["error"]))
            continue
        tmp = new_tmp_path(video_dir)
        tmp.write_bytes(r["data"])
        filmed.append(Filmed(EpisodeSpec(**r["episode"]), tmp, r["frames"], r["level"], r["success"],
                             r["trajectory"], r["seconds"]))
    return filmed


__all__ = ["Backend", "Filming", "Unit", "backend_for", "Inline", "ProcessPool", "Ray", "connect", "MAX_RETRIES"]
