"""The ``job`` table: queued, claimed, heartbeating and finished rollout jobs (what ``evalapp.rollout.jobs`` runs).

Claiming is one write transaction that locks the rows it takes: ``BEGIN IMMEDIATE`` on SQLite; on PostgreSQL
``SELECT ... FOR UPDATE SKIP LOCKED`` (``Database.write(serial=False)``: no global write lock), so two workers
never take the same job and neither waits for the other. Every other change is a short write of a few fields of
one row, locked (``FOR UPDATE``) before it is read. Jobs are returned as plain dicts (``job_dict``).
"""
from __future__ import annotations

from datetime import datetime, timedelta
from typing import Any, Optional

from sqlalchemy import or_, select

from ..clock import as_utc, utcnow
from ..errors import Conflict, InvalidInput, NotFound
from .db import Database
from .models import Job

STALE_S = 30.0  # a running job whose heartbeat is older than this belonged to a worker that died


class JobError(InvalidInput):
    """Bad job parameters or an unknown job; the message is meant for the admin."""


class NoSuchJob(JobError, NotFound):
    status = 404


class JobFinished(JobError, Conflict):
    """The job cannot be cancelled: it has finished already."""

    status = 409


def _iso(t: Optional[datetime]) -> Optional[str]:
    t = as_utc(t)
    return t.isoformat(timespec="seconds") if t else None


def job_dict(j: Job) -> dict[str, Any]:
    return {"id": j.id, "kind": j.kind, "status": j.status, "done": j.done, "total": j.total,
            "progress": (j.done / j.total) if j.total else 0.0, "error": j.error or "",
            "cancel_requested": bool(j.cancel_requested), "params": j.params,
            "created_at": _iso(j.created_at), "started_at": _iso(j.started_at),
            "finished_at": _iso(j.finished_at), "heartbeat_at": _iso(j.heartbeat_at)}


def insert_job(db: Database, kind: str, params: dict[str, Any], total: int) -> int:
    """A new queued job with already validated ``params``; returns its id."""
    with db.write(serial=False) as s:
        job = Job(kind=kind, params=params, status="queued", total=int(total), done=0)
        s.add(job)
        s.flush()
        return job.id


def list_jobs(db: Database, limit: int = 50) -> list[dict[str, Any]]:
    """The newest ``limit`` jobs, newest first."""
    with db.session() as s:
        return [job_dict(j) for j in s.scalars(select(Job).order_by(Job.id.desc()).limit(limit))]


def get_job(db: Database, job_id: int) -> dict[str, Any]:
    with db.session() as s:
        j = s.get(Job, job_id)
        if j is None:
            raise NoSuchJob(f"no job {job_id}")
        return job_dict(j)


def request_cancel(db: Database, job_id: int) -> dict[str, Any]:
    """Cancel: a queued job at once; a running one at the worker's next check (within seconds)."""
    with db.write(serial=False) as s:
        j = s.get(Job, job_id, with_for_update=True)
        if j is None:
            raise NoSuchJob(f"no job {job_id}")
        if j.status == "queued":
            j.status, j.finished_at = "cancelled", utcnow()
        elif j.status == "running":
            j.cancel_requested = True
        else:
            raise JobFinished(f"job {job_id} is already {j.status}")
        s.flush()
        return job_dict(j)


def cancel_requested(db: Database, job_id: int) -> bool:
    with db.session() as s:
        return bool(s.scalar(select(Job.cancel_requested).where(Job.id == job_id)))


def claim_next(db: Database, stale_s: float = STALE_S) -> Optional[int]:
    """Take the oldest queued job, or a running one whose heartbeat is older than ``stale_s`` (its worker died).
    A dead worker's job that was asked to cancel is cancelled instead. None if there is nothing to run."""
    now = utcnow()
    stale = now - timedelta(seconds=stale_s)
    with db.write(serial=False) as s:
        candidates = s.scalars(select(Job).where(or_(
            Job.status == "queued",
            (Job.status == "running") & or_(Job.heartbeat_at.is_(None), Job.heartbeat_at < stale)))
            .order_by(Job.id).with_for_update(skip_locked=True))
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


_SETTABLE = {"status", "done", "error", "finished_at", "heartbeat_at", "cancel_requested"}


def set_job(db: Database, job_id: int, **values: Any) -> None:
    """Update some of a job's fields (status, done, error, finished_at, heartbeat_at, cancel_requested)."""
    bad = set(values) - _SETTABLE
    if bad:
        raise TypeError(f"set_job: not a settable job field: {', '.join(sorted(bad))}")
    with db.write(serial=False) as s:
        j = s.get(Job, job_id, with_for_update=True)
        if j is not None:
            for k, v in values.items():
                setattr(j, k, v)


def add_done(db: Database, job_id: int, n: int) -> None:
    """``n`` more units finished (capped at the total); also a heartbeat."""
    with db.write(serial=False) as s:
        j = s.get(Job, job_id, with_for_update=True)
        if j is not None:
            j.done = min(j.total, (j.done or 0) + n)
            j.heartbeat_at = utcnow()
