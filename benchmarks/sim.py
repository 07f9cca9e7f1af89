"""Steps per second of the embedded world: 640x360 rendering and the 128x128 fast path, one process.

Run:  .venv/bin/python benchmarks/sim.py [--steps 300] [--task collect_wood]
Targets (issue 3): >= 60 steps/s at 640x360, >= 500 steps/s on the 128x128 fast path (2-core machine).
The JIT is warmed (and cached on disk) before timing. A fixed scripted mix of moving, turning,
attacking and using is replayed so both sizes do the same work.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np


def action_script(n: int, seed: int = 0) -> list[dict]:
    rng = np.random.default_rng(seed)
    acts = []
    for i in range(n):
        a = {"forward": int(rng.random() < 0.7), "jump": int(rng.random() < 0.1), "attack": int(rng.random() < 0.3),
             "use": int(rng.random() < 0.05), "left": int(rng.random() < 0.1),
             "camera": [float(rng.normal(0, 2)), float(rng.normal(0, 6))]}
        acts.append(a)
    return acts


def steps_per_second(task: str, size, steps: int, seed: int = 0) -> float:
    from evalapp.sim import make_env
    env = make_env(task, seed=seed, render_size=size)
    env.reset()
    acts = action_script(steps, seed)
    for a in acts[:20]:                      # warm the JIT and caches
        env.step(a)
    env.reset()
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)
    return steps / (time.perf_counter() - t0)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--task", default="collect_wood")
    args = ap.parse_args(argv)
    from numba import get_num_threads
    full = steps_per_second(args.task, (640, 360), args.steps)
    fast = steps_per_second(args.task, (128, 128), args.steps * 3)
    out = {"task": args.task, "threads": get_num_threads(), "cpus": os.cpu_count(),
           "steps_per_s_640x360": round(full, 1), "steps_per_s_128x128_fast": round(fast, 1)}
    print(f"sim bench ({args.task}, {out['threads']} numba threads):")
    print(f"  640x360 rendering : {full:7.1f} steps/s   (target >= 60)")
    print(f"  128x128 fast path : {fast:7.1f} steps/s   (target >= 500)")
    return out


if __name__ == "__main__":
    main()
