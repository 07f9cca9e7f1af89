"""Rollout jobs: persisted in the ``job`` table, run by ``evalapp worker``, resumable, cancellable.

Life of a job: ``queued`` (created by the admin page or :func:`create_job`) -> ``running`` (claimed by a
worker, which heartbeats every few seconds) -> ``done`` | ``failed`` (with the error) | ``cancelled``.
A job left ``running`` whose heartbeat is older than ``STALE_S`` belonged to a worker that died: the next
worker claims it again and, since a rollout skips what already exists, it picks up where it stopped.
Claiming runs in one ``BEGIN IMMEDIATE`` transaction, so two workers never take the same job.
"""
from __future__ import annotations

import os
import socket
import threading
import time
import traceback
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any, Callable, Optional

from .agents import AgentError, resolve_agents
from .runner import RolloutError, resolve_tasks
from .video import DEFAULT_SIZE, parse_size

STALE_S = 30.0
HEARTBEAT_S = 5.0
MAX_EPISODES = 100
MAX_STEPS = 6000


class JobError(ValueError):
    """Bad job parameters or an unknown job; the message is meant for the admin."""


def _now() -> datetime:
    return datetime.now(timezone.utc)


def _aware(t: Optional[datetime]) -> Optional[datetime]:
    if t is None:
        return None
    return t if t.tzinfo is not None else t.replace(tzinfo=timezone.utc)


def validate_params(db, params: dict[str, Any]) -> dict[str, Any]:
    """Normalised job parameters, or JobError saying what is wrong."""
    p = dict(params)
    agents = p.get("agents")
    if isinstance(agents, str):
        agents = [a.strip() for a in agents.split(",") if a.strip()]
    if not agents:
        raise JobError("choose at least one agent")
    tasks = p.get("tasks") or "all"
    try:
        specs = resolve_agents(db, list(agents))
        task_ids = resolve_tasks(tasks)
    except (AgentError, RolloutError) as e:
        raise JobError(str(e)) from None
    out = {"agents": [s.name for s in specs], "tasks": task_ids}
    for key, default, lo, hi in (("episodes", 2, 1, MAX_EPISODES), ("steps", 600, 1, MAX_STEPS),
                                 ("seed", 0, 0, 2**31 - 1), ("workers", 1, 1, 64)):
        v = p.get(key, default)
        try:
            v = int(v)
        except (TypeError, ValueError):
            raise JobError(f"{key} must be a whole number, got {v!r}") from None
        if not lo <= v <= hi:
            raise JobError(f"{key} must be between {lo} and {hi}, got {v}")
        out[key] = v
    size = p.get("size") or f"{DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}"
    try:
        w, h = parse_size(size if isinstance(size, str) else f"{size[0]}x{size[1]}")
    except (ValueError, TypeError, IndexError) as e:
        raise JobError(str(e)) from None
    out["size"] = f"{w}x{h}"
    out["force"] = bool(p.get("force", False))
    return out


def create_job(db, params: dict[str, Any]) -> int:
    """Queue a rollout job (validated now, so a bad form is answered at once). Returns its id."""
    from ..store.models import Job

    p = validate_params(db, params)
    total = len(p["agents"]) * len(p["tasks"]) * p["episodes"]
    with db.write() as s:
        job = Job(kind="rollout", params=p, status="queued", total=total, done=0)
        s.add(job)
        s.flush()
        return job.id


def job_dict(j) -> dict[str, Any]:
    return {"id": j.id, "kind": j.kind, "status": j.status, "done": j.done, "total": j.total,
            "progress": (j.done / j.total) if j.total else 0.0, "error": j.error or "",
            "cancel_requested": bool(j.cancel_requested), "params": j.params,
            "created_at": _iso(j.created_at), "started_at": _iso(j.started_at),
            "finished_at": _iso(j.finished_at), "heartbeat_at": _iso(j.heartbeat_at)}


def _iso(t: Optional[datetime]) -> Optional[str]:
    t = _aware(t)
    return t.isoformat(timespec="seconds") if t else None


def list_jobs(db, limit: int = 50) -> list[dict[str, Any]]:
    from sqlalchemy import select

    from ..store.models import Job

    with db.session() as s:
        return [job_dict(j) for j in s.scalars(select(Job).order_by(Job.id.desc()).limit(limit))]


def get_job(db, job_id: int) -> dict[str, Any]:
    from ..store.models import Job

    with db.session() as s:
        j = s.get(Job, job_id)
        if j is None:
            raise JobError(f"no job {job_id}")
        return job_dict(j)


def request_cancel(db, job_id: int) -> dict[str, Any]:
    """Cancel: a queued job at once; a running one at the worker's next check (within seconds)."""
    from ..store.models import Job

    with db.write() as s:
        j = s.get(Job, job_id)
        if j is None:
            raise JobError(f"no job {job_id}")
        if j.status == "queued":
            j.status, j.finished_at = "cancelled", _now()
        elif j.status == "running":
            j.cancel_requested = True
        else:
            raise JobError(f"job {job_id} is already {j.status}")
        s.flush()
        return job_dict(j)


def cancel_requested(db, job_id: int) -> bool:
    from sqlalchemy import select

    from ..store.models import Job

    with db.session() as s:
        return bool(s.scalar(select(Job.cancel_requested).where(Job.id == job_id)))


def claim_next(db, stale_s: float = STALE_S) -> Optional[int]:
    """Take the oldest queued job, or a running one whose worker stopped heartbeating. None if there is none."""
    from sqlalchemy import or_, select

    from ..store.models import Job

    now = _now()
    stale = now - timedelta(seconds=stale_s)
    with db.write() as s:
        candidates = s.scalars(select(Job).where(or_(
            Job.status == "queued",
            (Job.status == "running") & or_(Job.heartbeat_at.is_(None), Job.heartbeat_at < stale))).order_by(Job.id))
        for j in candidates:
            if j.cancel_requested:  # its worker died after the cancel: nothing to resume
                j.status, j.finished_at = "cancelled", now
                continue
            j.status = "running"
            j.started_at = j.started_at or now
            j.heartbeat_at = now
            j.error = ""
            return j.id
    return None


def _set(db, job_id: int, **values) -> None:
    from ..store.models import Job

    with db.write() as s:
        j = s.get(Job, job_id)
        if j is not None:
            for k, v in values.items():
                setattr(j, k, v)


def _add_done(db, job_id: int, n: int) -> None:
    from ..store.models import Job

    with db.write() as s:
        j = s.get(Job, job_id)
        if j is not None:
            j.done = min(j.total, (j.done or 0) + n)
            j.heartbeat_at = _now()


class _Heartbeat(threading.Thread):
    """Keeps the job's heartbeat fresh while a long episode runs."""

    def __init__(self, db, job_id: int):
        super().__init__(daemon=True, name=f"job-{job_id}-heartbeat")
        self.db, self.job_id = db, job_id
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.wait(HEARTBEAT_S):
            try:
                _set(self.db, self.job_id, heartbeat_at=_now())
            except Exception:  # noqa: BLE001 - a busy database must not kill the job
                pass


def run_job(db, video_dir: str | Path, refs_dir: str | Path, job_id: int,
            log: Callable[[str], None] = lambda m: None) -> str:
    """Run a claimed job to its end; returns its final status. Errors end as status "failed" with the message."""
    from .agents import resolve_agents
    from .execute import existing_keys, run_rollout

    job = get_job(db, job_id)
    p = job["params"]
    beat = _Heartbeat(db, job_id)
    beat.start()
    try:
        specs = resolve_agents(db, p["agents"])
        have = existing_keys(db, p["agents"], p["tasks"])
        _set(db, job_id, done=0 if p.get("force") else _count_present(p, have))
        summary = run_rollout(db, video_dir, refs_dir, specs, p["tasks"], p["episodes"], p["steps"], p["seed"],
                              workers=p.get("workers", 1), size=parse_size(p["size"]), force=p.get("force", False),
                              progress=lambda n, v: _add_done(db, job_id, n) if n else None, job_id=job_id)
        status = "cancelled" if summary.cancelled else "done"
        _set(db, job_id, status=status, finished_at=_now(), cancel_requested=False)
        log(f"job {job_id}: {status}: {summary.text()}")
        return status
    except (AgentError, RolloutError, JobError) as e:
        _set(db, job_id, status="failed", error=str(e), finished_at=_now())
        log(f"job {job_id}: failed: {e}")
        return "failed"
    except Exception as e:  # noqa: BLE001 - record it on the job for the admin page, keep the worker alive
        msg = f"{type(e).__name__}: {e}"
        _set(db, job_id, status="failed", error=msg[:2000] + "\n" + traceback.format_exc()[-2000:], finished_at=_now())
        log(f"job {job_id}: failed: {msg}")
        return "failed"
    finally:
        beat.stop.set()


def _count_present(p: dict, have: set) -> int:
    from .runner import plan_episodes

    return sum(1 for e in plan_episodes(p["agents"], p["tasks"], p["episodes"], p["steps"], p["seed"])
               if e.key() in have)


def run_worker(db, video_dir: str | Path, refs_dir: str | Path, poll_s: float = 2.0, once: bool = False,
               stop: Optional[threading.Event] = None, parent_pid: Optional[int] = None,
               log: Callable[[str], None] = lambda m: None) -> int:
    """Poll for jobs and run them one after the other. ``once``: run what is queued now, then return.
    ``parent_pid``: exit when that process is gone (the server that started this worker). Returns jobs run."""
    from .video import clean_stray

    clean_stray(db, video_dir)
    ran = 0
    log(f"worker {socket.gethostname()}:{os.getpid()} polling every {poll_s:g} s")
    while stop is None or not stop.is_set():
        if parent_pid is not None and os.getppid() != parent_pid:
            log("the server that started this worker is gone; stopping")
            break
        job_id = claim_next(db)
        if job_id is None:
            if once:
                break
            if stop is not None:
                stop.wait(poll_s)
            else:
                time.sleep(poll_s)
            continue
        log(f"job {job_id}: running")
        run_job(db, video_dir, refs_dir, job_id, log=log)
        ran += 1
    return ran
