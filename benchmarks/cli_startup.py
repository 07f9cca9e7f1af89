"""How fast the command line starts: `evalapp --help` and the help of every command that needs no model or world,
each run in a fresh process (target: 0.5 s each). Prints the median wall and CPU seconds of --repeat runs.

    .venv/bin/python benchmarks/cli_startup.py [--repeat 5]
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

EVALAPP = str(Path(sys.executable).with_name("evalapp"))
COMMANDS = [[], ["ratings"], ["simulate"], ["leaderboard"], ["init"], ["import"], ["agents"], ["videos", "list"],
            ["annotator", "add"], ["study", "list"], ["study", "create"], ["export", "judgments"], ["plot"],
            ["db", "backup"], ["serve"], ["up"], ["play"]]


def run(args: list[str]) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([EVALAPP, *args, "--help"], check=True, stdout=subprocess.DEVNULL, env=os.environ)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    worst = 0.0
    for cmd in COMMANDS:
        runs = [run(cmd) for _ in range(args.repeat)]
        wall = statistics.median(w for w, _ in runs)
        cpu = statistics.median(c for _, c in runs)
        worst = max(worst, wall)
        label = "evalapp " + " ".join(cmd + ["--help"])
        print(f"{label:<40s} wall {wall:6.3f} s  cpu {cpu:6.3f} s  (target <= 0.5 s: {'met' if wall <= 0.5 else 'MISSED'})")
    print(f"slowest median: {worst:.3f} s")


if __name__ == "__main__":
    main()
