"""Memory held by ended /play episodes: start an episode, let it step a moment, discard it; ``--cycles`` times, in
one process, through the app's own registry (``evalapp.play.registry.PlayRegistry``) on a fresh instance. Prints the
process's resident memory (VmRSS) before, every quarter and after, and how many ended episodes are still held.
Target (issue 35): bounded, whatever the number of cycles.

    .venv/bin/python benchmarks/play_memory.py                     # 100 cycles at 640x360
    .venv/bin/python benchmarks/play_memory.py --cycles 25 --steps 20
"""
from __future__ import annotations

import argparse
import gc
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def rss_mib() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=100)
    ap.add_argument("--steps", type=int, default=10, help="world steps each episode plays before its discard")
    ap.add_argument("--size", default="640x360")
    args = ap.parse_args()

    from evalapp import create_app
    from evalapp.play.registry import PlayRegistry
    from evalapp.play.session import PlaySettings
    from evalapp.agents.references import References
    from evalapp.media.writer import parse_size
    from evalapp.store.annotators import create_annotator
    from evalapp.store.setup import init_db

    with tempfile.TemporaryDirectory() as tmp:
        app = create_app({"INSTANCE": tmp})
        db = app.extensions["evalapp.db"]
        init_db(db)
        a, _ = create_annotator(db, "player", is_admin=True)
        settings = PlaySettings(size=parse_size(args.size), steps=1_000_000, pause_s=30.0)
        reg = PlayRegistry(db, Path(tmp) / "videos", References(Path(tmp) / "references"), settings)
        print(f"{args.cycles} start/discard cycles of collect_wood at {args.size}, {args.steps} steps each")
        before = rss_mib()
        print(f"  RSS before: {before:.1f} MiB")
        t0 = time.monotonic()
        for i in range(1, args.cycles + 1):
            s = reg.start(a.id, a.name, "collect_wood", i % 10, 0)
            while s.step < args.steps:
                time.sleep(0.01)
            s.discard()
            if i % max(1, args.cycles // 4) == 0 or i == args.cycles:
                gc.collect()
                held = sum(x.state != "running" for x in reg._sessions.values())
                print(f"  after {i:4d} cycles: RSS {rss_mib():7.1f} MiB (+{rss_mib() - before:6.1f}), "
                      f"ended episodes held {held}, {time.monotonic() - t0:.0f} s")
        reg.close()


if __name__ == "__main__":
    main()
