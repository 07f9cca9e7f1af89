"""What checking the credential costs on every request: the session-cookie and Bearer-token lookups on a real SQLite file.

Why measured: signed-in requests are no longer answered from a per-process cache of who a cookie or token belongs
to (access that ends, possibly from another process, must end for the next request), so each request runs one of
these prebuilt statements. Prints wall and CPU microseconds per call (best of 3 rounds); CPU is the figure to
compare on a shared machine (/api/next costs about 3.9 ms of CPU per request, docs/web.md).

    .venv/bin/python benchmarks/auth.py [--calls 5000] [--annotators 200]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from evalapp.store.annotators import create_annotator, session_user, token_user
from evalapp.store.db import Database
from evalapp.store.setup import init_db


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=5000)
    ap.add_argument("--annotators", type=int, default=200)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        db = Database(f"sqlite:///{Path(d) / 'bench.db'}")
        init_db(db)
        made = [create_annotator(db, f"bench{i:03d}") for i in range(args.annotators)]
        n = len(made)
        lookups = {"session_user (cookie)": lambda i: session_user(db, made[i % n][0].id, 0),
                   "token_user (Bearer)": lambda i: token_user(db, made[i % n][1])}
        for name, lookup in lookups.items():
            assert all(lookup(i) is not None for i in range(n))
            rounds = []
            for _ in range(3):
                wall, cpu = time.perf_counter(), time.thread_time()
                for i in range(args.calls):
                    lookup(i)
                rounds.append(((time.perf_counter() - wall) / args.calls * 1e6,
                               (time.thread_time() - cpu) / args.calls * 1e6))
            w, c = min(rounds)
            print(f"{name:24s} {w:7.0f} us wall  {c:6.0f} us CPU per call ({args.calls} calls, best of 3)")
        db.dispose()


if __name__ == "__main__":
    main()
