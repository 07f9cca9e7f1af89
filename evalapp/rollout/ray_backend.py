"""Rollouts on a Ray cluster: each work unit (one agent's batch of episodes) is a Ray task.

A task films its episodes on whatever node Ray gives it, into a temporary folder there, and returns the finished
videos' bytes with what their rows need; the driver (the ``evalapp rollout`` or ``evalapp worker`` process) writes
them into the instance's video store and registers them, one transaction per video. So nodes need no shared
filesystem and no database access, and a video is registered only when its task's one result arrives: a worker that
dies mid-episode leaves nothing behind, Ray reruns its task (``max_retries``), and each video is registered exactly
once. GROOT agents read their checkpoint and reference videos by path on the node: on a multi-host cluster those
paths must exist on every node (a shared mount, or the same copy at the same place; docs/deploy.md).
"""
from __future__ import annotations

import tempfile
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional, Sequence

from .agents import AgentSpec
from .runner import EpisodeSpec, Failed, Filmed, RolloutError, UnitOutcome, film_unit, register_filmed
from ..media.writer import new_tmp_path

if TYPE_CHECKING:
    from ..store.db import Database

MAX_RETRIES = 3  # reruns of a unit whose worker died (Ray's own retry on worker death)


def _film_task(spec: dict, episodes: list[dict], size: tuple[int, int], refs_dir: str) -> list[dict]:
    """On a Ray worker: film the unit in a temporary folder and return each video's bytes and row values."""
    from .references import References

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


def run_units_on_ray(db: Database, video_dir: str | Path, refs_dir: str | Path,
                     work: Sequence[tuple[AgentSpec, list[EpisodeSpec]]], size: tuple[int, int], force: bool,
                     account: Callable[[dict], None], should_stop: Optional[Callable[[], bool]] = None,
                     address: Optional[str] = None) -> bool:
    """Run every unit as a Ray task and register the videos as results arrive; ``account`` gets each unit's
    ``{"cancelled", "made"}``. Returns True if ``should_stop`` ended the run first (unfinished tasks cancelled)."""
    ray = connect(address)
    task = ray.remote(max_retries=MAX_RETRIES, retry_exceptions=False)(_film_task)
    pending = {task.remote(asdict(spec), [asdict(e) for e in eps], tuple(size), str(refs_dir)): spec
               for spec, eps in work}
    try:
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
            for ref in done:
                spec = pending.pop(ref)
                got = _register(db, video_dir, spec, ray.get(ref), size, force)
                account({"cancelled": False, "made": got.made, "failed": got.failed})
            if should_stop is not None and should_stop():
                return True
        return False
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)


def _register(db: Database, video_dir: str | Path, spec: AgentSpec, results: list[dict], size: tuple[int, int],
              force: bool) -> UnitOutcome:
    filmed: list[Filmed | Failed] = []
    for r in results:
        if "error" in r:
            filmed.append(Failed(EpisodeSpec(**r["episode"]), r["error"]))
            continue
        tmp = new_tmp_path(video_dir)
        tmp.write_bytes(r["data"])
        filmed.append(Filmed(EpisodeSpec(**r["episode"]), tmp, r["frames"], r["level"], r["success"],
                             r["trajectory"], r["seconds"]))
    return register_filmed(db, video_dir, spec, filmed, size, force)


__all__ = ["run_units_on_ray", "connect", "MAX_RETRIES"]
