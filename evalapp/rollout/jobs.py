"""Rollout jobs: persisted in the ``job`` table, run by ``evalapp worker``, resumable, cancellable.

Life of a job: ``queued`` (created by the admin page or :func:`create_job`) -> ``running`` (claimed by a
worker, which heartbeats every few seconds) -> ``done`` | ``failed`` (with the error) | ``cancelled``. A job
some of whose episodes its agents failed is ``done`` with those episodes named in its error.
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
from pathlib import Path
from typing import Any, Callable, Optional

from ..store import jobs as job_table
from ..clock import utcnow
from ..names import whole_number
from ..store.db import Database
from ..store.jobs import STALE_S, JobError, cancel_requested, claim_next, get_job, list_jobs, request_cancel
from ..store.rollouts import video_lengths
from ..media.video_format import SERVING
from ..agents.registry import AgentError, resolve_agents
from .execute import RolloutPlan, make_references, plan_rollout, run_plan
from .runner import RolloutError, resolve_tasks
from ..media.writer import parse_size
from .register import clean_stray

__all__ = ["JobError", "validate_params", "create_job", "list_jobs", "get_job", "request_cancel", "cancel_requested",
           "claim_next", "run_job", "run_worker", "STALE_S"]

HEARTBEAT_S = 5.0
MAX_EPISODES = 100
MAX_STEPS = 6000


def validate_params(db: Database, params: dict[str, Any]) -> dict[str, Any]:
    """Normalised job parameters, or JobError saying what is wrong."""
    p = dict(params)
    agents = p.get("agents")
    if isinstance(agents, str):
        agents = [a.strip() for a in agents.split(",") if a.strip()]
    if not agents:
        raise JobError("choose at least one agent")
    tasks = p.get("tasks") or "all"
    try:
        specs = resolve_agents(db, list(agents), register=False)  # a form refused for its numbers stores nothing
        task_ids = resolve_tasks(tasks)
    except (AgentError, RolloutError) as e:
        raise JobError(str(e)) from None
    out = {"agents": [s.name for s in specs], "tasks": task_ids}
    for key, default, lo, hi in (("episodes", 2, 1, MAX_EPISODES), ("steps", 600, 1, MAX_STEPS),
                                 ("seed", 0, 0, 2**31 - 1), ("workers", 1, 1, 64)):
        out[key] = whole_number(p.get(key, default), key, lo, hi, error=JobError)
    size = p.get("size") or f"{SERVING.width}x{SERVING.height}"
    try:
        w, h = parse_size(size if isinstance(size, str) else f"{size[0]}x{size[1]}")
    except (ValueError, TypeError, IndexError) as e:
        raise JobError(str(e)) from None
    if (w, h) != SERVING.size:  # scaled into the format, its pictures would be sharper or blurrier than the rest
        raise JobError(f"size {w}x{h}: videos are served as {SERVING.describe()} (the one serving format), so a job "
                       f"renders at {SERVING.width}x{SERVING.height}; leave the size out")
    out["size"] = f"{w}x{h}"
    out["force"] = bool(p.get("force", False))
    return out


def judged_lengths(db: Database, tasks: list[str], agents: Optional[list[str]] = None) -> dict[str, int]:
    """task -> the length (frames) its videos by agents other than ``agents`` are judged at, for the tasks that
    have such videos (the rule of :func:`evalapp.arena.candidates.judged_length`)."""
    return _judged(video_lengths(db, tasks, SERVING.key), agents)


def _judged(lengths: dict[str, dict[int, dict[str, int]]], agents: Optional[list[str]]) -> dict[str, int]:
    """:func:`judged_lengths` of :func:`~evalapp.store.rollouts.video_lengths`' rows."""
    from ..arena.candidates import judged_length

    skip = set(agents or ())
    out = {}
    for task, by_length in lengths.items():
        others = {n: {a: k for a, k in per.items() if a not in skip} for n, per in by_length.items()}
        others = {n: per for n, per in others.items() if per}
        if others:
            out[task] = judged_length(others)
    return out


def length_warning(db: Database, agents: list[str], tasks: list[str], steps: int) -> str:
    """What to know when a job's videos (``steps`` frames each) differ in length from the videos of other agents
    they would be paired with ("" when they match): a study with the length rule ``pad`` (the default) or ``trim``
    serves such pairs at one length; one with ``equal`` never pairs them. The web form and `evalapp rollout` say
    the same sentence."""
    return _warning(judged_lengths(db, tasks, agents), steps)


def plan_length_warning(plan: RolloutPlan) -> str:
    """:func:`length_warning` of a rollout's plan (which read the lengths with the rest)."""
    return _warning(_judged(plan.lengths, [s.name for s in plan.specs]), plan.steps)


def _warning(lengths: dict[str, int], steps: int) -> str:
    off = {t: n for t, n in lengths.items() if n != steps}
    if not off:
        return ""
    by_length: dict[int, list[str]] = {}
    for t, n in sorted(off.items()):
        by_length.setdefault(n, []).append(t)
    said = "; ".join(f"{', '.join(ts)}: {n} frames ({n / SERVING.fps:g} s)" for n, ts in sorted(by_length.items()))
    hint = f"steps {next(iter(by_length))} would match" if len(by_length) == 1 else "one job per length would match"
    return (f"steps {steps}: a rollout step is one frame, and the videos these would be paired with are {said}; "
            f"studies with the length rule pad (the default) serve such a pair at the longer length, the shorter "
            f"held on its last frame, trim at the shorter; a study with equal never pairs them ({hint})")


def job_length_warning(db: Database, job_id: int) -> str:
    """:func:`length_warning` for a queued job ("" for no such job, or one that matches)."""
    try:
        p = job_table.get_job(db, job_id)["params"]
    except JobError:
        return ""
    return length_warning(db, p["agents"], p["tasks"], p["steps"])


def create_job(db: Database, params: dict[str, Any]) -> int:
    """Queue a rollout job (validated now, so a bad form is answered at once). Returns its id."""
    p = validate_params(db, params)
    resolve_agents(db, p["agents"])  # valid: the built-ins it names are stored now, as on their first use
    return job_table.insert_job(db, "rollout", p, len(p["agents"]) * len(p["tasks"]) * p["episodes"])


class _Heartbeat(threading.Thread):
    """Keeps the job's heartbeat fresh while a long episode runs."""

    def __init__(self, db: Database, job_id: int):
        super().__init__(daemon=True, name=f"job-{job_id}-heartbeat")
        self.db, self.job_id = db, job_id
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.wait(HEARTBEAT_S):
            try:
                job_table.set_job(self.db, self.job_id, heartbeat_at=utcnow())
            except Exception:  # noqa: BLE001 - a busy database must not kill the job
                pass


def run_job(db: Database, video_dir: str | Path, refs_dir: str | Path, job_id: int,
            log: Callable[[str], None] = lambda m: None, backend: str = "local", address: Optional[str] = None) -> str:
    """Run a claimed job to its end; returns its final status. Errors end as status "failed" with the message."""
    job = get_job(db, job_id)
    p = job["params"]
    beat = _Heartbeat(db, job_id)
    beat.start()
    try:
        specs = resolve_agents(db, p["agents"])
        plan = plan_rollout(db, specs, p["tasks"], p["episodes"], p["steps"], p["seed"], parse_size(p["size"]),
                            p.get("force", False))
        job_table.set_job(db, job_id, done=plan.skipped)  # what a resumed job had made before counts as done
        summary = run_plan(plan, db, video_dir, make_references(plan, refs_dir), p.get("workers", 1), backend,
                           address, job_id, progress=lambda p: job_table.add_done(db, job_id, p.n) if p.n else None)
        status = "cancelled" if summary.cancelled else "done"
        # the other episodes' videos are stored: the job is done, and its error says which episodes are not
        error = (f"{len(summary.failed)} episode{'s' if len(summary.failed) != 1 else ''} failed (rerun the job to "
                 f"retry them): {summary.failures()}" if summary.failed else "")
        job_table.set_job(db, job_id, status=status, finished_at=utcnow(), cancel_requested=False, error=error[:4000])
        log(f"job {job_id}: {status}: {summary.text()}" + (f"\n{summary.failures()}" if summary.failed else ""))
        return status
    except (AgentError, RolloutError, JobError) as e:
        job_table.set_job(db, job_id, status="failed", error=str(e), finished_at=utcnow())
        log(f"job {job_id}: failed: {e}")
        return "failed"
    except Exception as e:  # noqa: BLE001 - record it on the job for the admin page, keep the worker alive
        msg = f"{type(e).__name__}: {e}"
        job_table.set_job(db, job_id, status="failed", error=msg[:2000] + "\n" + traceback.format_exc()[-2000:],
                          finished_at=utcnow())
        log(f"job {job_id}: failed: {msg}")
        return "failed"
    finally:
        beat.stop.set()


def run_worker(db: Database, video_dir: str | Path, refs_dir: str | Path, poll_s: float = 2.0, once: bool = False,
               stop: Optional[threading.Event] = None, parent_pid: Optional[int] = None,
               log: Callable[[str], None] = lambda m: None, backend: str = "local", address: Optional[str] = None) -> int:
    """Poll for jobs and run them one after the other. ``once``: run what is queued now, then return.
    ``parent_pid``: exit when that process is gone (the server that started this worker). ``backend`` /
    ``address``: where the jobs' episodes run (``ray``: tasks on that cluster). Returns jobs run."""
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
        run_job(db, video_dir, refs_dir, job_id, log=log, backend=backend, address=address)
        ran += 1
    return ran
