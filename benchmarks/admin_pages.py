"""Every admin page's latency on a large instance (issue 35, item 9): ``--annotators`` annotators (10,000),
``--videos`` videos (100,000) of 3 agents over the 30 tasks, ``--judgments`` judgments (by the first 200
annotators), gold pairs and a crowd study with participants. Rows are written in bulk straight into a fresh SQLite
file (the app's own schema, made by ``init_db``); each page is then requested ``--repeat`` times in process with the
Flask test client (an admin's Bearer token), after a first request (printed: it fills the caches the pages keep
until a judgment, an exclusion, an annotator, a gold pair or a video changes), and its p50 / p95 and size printed.
Target: p95 <= 300 ms for every page.

    .venv/bin/python benchmarks/admin_pages.py
    .venv/bin/python benchmarks/admin_pages.py --annotators 1000 --videos 10000 --repeat 5
"""
from __future__ import annotations

import argparse
import os
import secrets
import sys
import tempfile
import time
from datetime import timedelta
from pathlib import Path

from _stats import pct

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

PAGES = ["/admin", "/admin/annotators", "/admin/annotators?page=40", "/admin/videos", "/admin/videos?page=900",
         "/admin/studies/default", "/admin/studies/crowd", "/admin/jobs", "/leaderboard"]


def populate(db, annotators: int, videos: int, judgments: int) -> str:
    from sqlalchemy import insert, select

    from evalapp.arena.studies import create_study
    from evalapp.clock import utcnow
    from evalapp.store.annotators import create_annotator, hash_token
    from evalapp.store.models import Agent, Annotator, Assignment, GoldPair, Judgment, Participant, Task, Video
    from evalapp.media.video_format import SERVING

    _, token = create_annotator(db, "boss", is_admin=True)
    now = utcnow()
    with db.write() as s:
        tasks = list(s.scalars(select(Task.id).order_by(Task.id)))
        agents = []
        for name in ("GROOT", "STEVE-1", "VPT(bc)"):
            a = Agent(name=name, kind="imported")
            s.add(a)
            s.flush()
            agents.append(a.id)
        s.execute(insert(Annotator), [{"name": f"annotator{i:05d}", "token_hash": hash_token(f"t{i}"),
                                       "is_admin": False} for i in range(annotators)])
        rows = []
        for i in range(videos):
            sha = f"{i:064x}"
            rows.append({"sha256": sha, "source_sha256": sha, "agent_id": agents[i % 3], "task_id": tasks[(i // 3) % 30],
                         "duration_s": 30.0, "frames": 600, "width": 640, "height": 360, "codec": "h264",
                         "size_bytes": 1_000_000, "path": f"{sha[:2]}/{sha}.mp4", "origin": "rollout",
                         "seed": i // 90, "episode": i // 90, "level": i % 4, "success": i % 4 == 3,
                         "format": SERVING.key, "created_at": now})
        s.execute(insert(Video), rows)
    create_study(db, "crowd", public=True, quota=20, min_watch="80%")
    with db.write() as s:
        ann_ids = list(s.scalars(select(Annotator.id).where(Annotator.is_admin.is_(False)).order_by(Annotator.id)))
        s.execute(insert(Participant), [{"study_id": 2, "annotator_id": a, "participant_id": f"P{a}",
                                         "platform_study_id": "S", "session_id": f"s{a}", "created_at": now}
                                        for a in ann_ids[-2000:]])
        assignments, votes = [], []
        for j in range(judgments):
            v = (j * 7) % (videos - 3)
            v -= v % 3
            assignments.append({"id": j + 1, "study_id": 1, "annotator_id": ann_ids[j % 200], "task_id": tasks[(v // 3) % 30],
                                "left_video_id": v + 1, "right_video_id": v + 2, "left_token": secrets.token_hex(8),
                                "right_token": secrets.token_hex(8), "created_at": now - timedelta(seconds=60),
                                "expires_at": now + timedelta(minutes=30)})
            votes.append({"assignment_id": j + 1, "study_id": 1, "annotator_id": ann_ids[j % 200],
                          "outcome": ("left", "right")[(j // 7) % 2], "created_at": now})
        s.execute(insert(Assignment), assignments)
        s.execute(insert(Judgment), votes)
        s.execute(insert(GoldPair), [{"video_a_id": 3 * k + 1, "video_b_id": 3 * k + 2, "expected": "a"}
                                     for k in range(500)])
    return token


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--annotators", type=int, default=10_000)
    ap.add_argument("--videos", type=int, default=100_000)
    ap.add_argument("--judgments", type=int, default=20_000)
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()

    from evalapp import create_app
    from evalapp.store.setup import init_db

    with tempfile.TemporaryDirectory(prefix="evalapp-admin-bench-") as tmp:
        app = create_app({"INSTANCE": tmp})
        db = app.extensions["evalapp.db"]
        init_db(db)
        t0 = time.perf_counter()
        token = populate(db, args.annotators, args.videos, args.judgments)
        print(f"{args.annotators} annotators, {args.videos} videos, {args.judgments} judgments written in "
              f"{time.perf_counter() - t0:.0f} s; {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
        c = app.test_client()
        headers = {"Authorization": f"Bearer {token}"}
        print(f"{'page':<32} {'status':>6} {'KiB':>7} {'first ms':>9} {'p50 ms':>8} {'p95 ms':>8}  target p95 <= 300 ms")
        ok = True
        for page in PAGES:
            t = time.perf_counter()
            r = c.get(page, headers=headers)  # the first: fills the caches (kept until judgments or videos change)
            first = (time.perf_counter() - t) * 1000
            times = []
            for _ in range(args.repeat):
                t = time.perf_counter()
                r = c.get(page, headers=headers)
                times.append((time.perf_counter() - t) * 1000)
            met = r.status_code == 200 and pct(times, 95) <= 300
            ok &= met
            print(f"{page:<32} {r.status_code:>6} {len(r.data) / 1024:7.0f} {first:9.1f} {pct(times, 50):8.1f} "
                  f"{pct(times, 95):8.1f}  {'met' if met else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
