"""Writers in several processes on one SQLite file: how long ``BEGIN IMMEDIATE`` waits for the write lock.

``evalapp serve --processes N`` runs N processes whose write transactions (a new assignment, a judgment) meet
at SQLite's one write lock. Within a process they queue on a Python lock; across processes the loser of a race
waits. This measures that wait with the store's own polling (``evalapp.store.db._begin_immediate``, retried at
most every 2 ms) against SQLite's busy handler (sleeps of 1, 2, 5, 10, 15, 20, 25 ... 100 ms), for the same load:
each of ``--processes`` processes runs ``--per-second`` write transactions a second, at random moments, each
inserting one row and holding the lock ``--hold-ms``. Prints p50/p99/max of the wait per mode.

    .venv/bin/python benchmarks/sqlite_writers.py                       # 4 processes x 40/s, 1 ms each, 10 s
    .venv/bin/python benchmarks/sqlite_writers.py --processes 8 --per-second 20
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import random
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def writer(url: str, poll: bool, per_second: float, hold_s: float, until: float, seed: int, out) -> None:
    from sqlalchemy import text

    from evalapp.store.db import Database

    db = Database(url)
    engine = db.engine.execution_options(sqlite_begin="IMMEDIATE", sqlite_poll=poll)
    rng = random.Random(seed)
    waits = []
    while time.time() < until:
        time.sleep(rng.expovariate(per_second))
        t0 = time.perf_counter()
        with engine.begin() as conn:  # BEGIN IMMEDIATE happens here
            waits.append(time.perf_counter() - t0)
            conn.execute(text("INSERT INTO t (v) VALUES (:v)"), {"v": seed})
            end = time.perf_counter() + hold_s
            while time.perf_counter() < end:  # the transaction's own work, holding the lock
                pass
    db.dispose()
    out.put(waits)


def run(processes: int, per_second: float, hold_s: float, seconds: float, poll: bool) -> list[float]:
    from sqlalchemy import text

    from evalapp.store.db import Database

    folder = tempfile.mkdtemp(prefix="sqlite-writers-")
    url = f"sqlite:///{folder}/w.sqlite"
    db = Database(url)
    with db.engine.begin() as conn:
        conn.execute(text("CREATE TABLE t (id INTEGER PRIMARY KEY, v INTEGER)"))
    db.dispose()
    q = mp.Queue()
    until = time.time() + 1.0 + seconds
    procs = [mp.Process(target=writer, args=(url, poll, per_second, hold_s, until, i, q)) for i in range(processes)]
    for p in procs:
        p.start()
    waits = [w for _ in procs for w in q.get()]
    for p in procs:
        p.join()
    return waits


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--processes", type=int, default=4)
    ap.add_argument("--per-second", type=float, default=40.0, help="write transactions per second per process")
    ap.add_argument("--hold-ms", type=float, default=1.0, help="how long each transaction holds the lock")
    ap.add_argument("--seconds", type=float, default=10.0)
    args = ap.parse_args()
    if args.processes < 2 or args.per_second <= 0 or args.hold_ms < 0 or args.seconds <= 0:
        ap.error("--processes at least 2, --per-second and --seconds above 0, --hold-ms at least 0")
    busy = args.processes * args.per_second * args.hold_ms / 1000
    print(f"{args.processes} processes x {args.per_second:g} writes/s, {args.hold_ms:g} ms each "
          f"(the lock is held {100 * busy:.0f} % of the time), {args.seconds:g} s per mode")
    for poll, name in ((False, "SQLite's busy handler"), (True, "store polling (<= 2 ms)")):
        w = run(args.processes, args.per_second, args.hold_ms / 1000, args.seconds, poll)
        print(f"  {name:24s} {len(w):6d} writes  wait p50 {1000 * pct(w, 0.5):6.2f} ms  "
              f"p99 {1000 * pct(w, 0.99):6.2f} ms  max {1000 * max(w):6.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
