"""The job queue under concurrent workers: every queued job is claimed exactly once (SQLite: BEGIN IMMEDIATE;
PostgreSQL: FOR UPDATE SKIP LOCKED), and progress added from several threads is never lost."""
from __future__ import annotations

import threading

from evalapp.store import jobs

WORKERS, JOBS = 4, 40


def test_concurrent_workers_claim_each_job_once(db):
    ids = [jobs.insert_job(db, "rollout", {"n": i}, total=1) for i in range(JOBS)]
    claimed: list[list[int]] = [[] for _ in range(WORKERS)]
    errors = []
    start = threading.Barrier(WORKERS)

    def work(w):
        start.wait()
        try:
            while (job_id := jobs.claim_next(db)) is not None:
                claimed[w].append(job_id)
                jobs.set_job(db, job_id, status="done")
        except Exception as e:  # noqa: BLE001 - reported below, the barrier must not hang
            errors.append(repr(e))

    threads = [threading.Thread(target=work, args=(w,)) for w in range(WORKERS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not errors, errors
    every = [j for c in claimed for j in c]
    assert sorted(every) == ids  # all taken, none twice
    assert {j["status"] for j in jobs.list_jobs(db, limit=JOBS)} == {"done"}


def test_progress_from_several_threads_adds_up(db):
    job_id = jobs.insert_job(db, "rollout", {}, total=10_000)
    assert jobs.claim_next(db) == job_id
    threads = [threading.Thread(target=lambda: [jobs.add_done(db, job_id, 1) for _ in range(50)]) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert jobs.get_job(db, job_id)["done"] == 200
