"""Rubric levels per task and world-seed range: how often a built-in policy reaches rung 1 and the top rung.

    .venv/bin/python benchmarks/task_levels.py --policy scripted --seeds 0-9,100-109   # experts beyond their test seeds
    .venv/bin/python benchmarks/task_levels.py --policy noop --seeds eval                # rungs nobody should get free

``--seeds`` is a comma-separated list of ranges ``A-B`` (world seeds A..B) and ``eval``: the rollout's evaluation
worlds of each task, ``evalapp.agents.seeds.world_seed(0, task, k)`` for episodes k = 0..9 (base seed 0, the
default of ``evalapp rollout``). An episode runs ``--steps`` steps or stops at the top rung (``play(..., until_top=True)``).
Prints one markdown row per task and seed range: episodes at rung >= 1, at the top rung, and every level.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

EVAL_EPISODES = 10


def seed_list(task: str, spec: str) -> list[int]:
    """World seeds of one range spec (``A-B`` or ``eval``) for ``task``."""
    if spec == "eval":
        from evalapp.agents.seeds import world_seed
        return [world_seed(0, task, k) for k in range(EVAL_EPISODES)]
    lo, _, hi = spec.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def measure(task: str, policy: str, seeds: list[int], steps: int) -> list[int]:
    from evalapp.agents.episodes import play
    return [play(task, policy, seed=s, steps=steps, render_size=(8, 8), until_top=True).level for s in seeds]


def main(argv: list[str] | None = None) -> list[dict]:
    from evalapp.sim.tasks import TASKS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="scripted", choices=("scripted", "random", "noop"))
    ap.add_argument("--seeds", default="0-9,100-109")
    ap.add_argument("--tasks", default="all", help="all, or comma-separated task ids")
    ap.add_argument("--steps", type=int, default=600)
    a = ap.parse_args(argv)
    tasks = sorted(TASKS) if a.tasks == "all" else a.tasks.split(",")
    rows = []
    print(f"policy {a.policy}, {a.steps} steps at most\n")
    print("| task | seeds | rung >= 1 | top rung | levels | s |")
    print("|---|---|---|---|---|---|")
    for task in tasks:
        top = TASKS[task].max_level
        for spec in a.seeds.split(","):
            seeds = seed_list(task, spec)
            t0 = time.perf_counter()
            lv = measure(task, a.policy, seeds, a.steps)
            row = {"task": task, "seeds": spec, "n": len(lv), "rung1": sum(v >= 1 for v in lv),
                   "top": sum(v >= top for v in lv), "max_level": top, "levels": lv}
            rows.append(row)
            print(f"| {task} | {spec} | {row['rung1']}/{row['n']} | {row['top']}/{row['n']} (of {top}) | "
                  f"{' '.join(map(str, lv))} | {time.perf_counter() - t0:.0f} |", flush=True)
    return rows


if __name__ == "__main__":
    main()
