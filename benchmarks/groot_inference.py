"""GROOT inference speed: per preset params, ms/step at batch 1 and 8, step-600 / step-10 ratio.

Run: .venv/bin/python benchmarks/groot_inference.py [--threads N] [--preset small] [--json]
Targets (issue 4): ratio_600_10 <= 1.2 for every preset; the small preset >= 100 env steps/s at batch 8
(8 * 1000 / step_ms_b8); the paper preset runs and its latency is printed. Each step is a full
GrootAgent.act with the condition scale on (two branches). Exit status 1 when a target is missed.
The machine's load average is printed too: other processes on a 2-core box slow every wall-clock figure, so
the CPU time per step is printed as well (with --threads 1 it is the wall time on an idle core).
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from groot.bench import bench_preset


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--preset", action="append", choices=["small", "paper"])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    ok = True
    for name in args.preset or ["small", "paper"]:
        load_before = os.getloadavg()[0]
        r = bench_preset(name, threads=args.threads, reps=30 if name == "small" else 6,
                         ratio_batch=8 if name == "small" else 1)
        r["loadavg_1min"] = round(max(load_before, os.getloadavg()[0]), 2)
        if args.json:
            print(json.dumps(r))
        else:
            print(f"{name:>6}: params {r['params'] / 1e6:.2f}M (inference {r['params_inference'] / 1e6:.2f}M), "
                  f"step {r['step_ms_b1']:.1f} ms at batch 1, {r['step_ms_b8']:.1f} ms at batch 8 = "
                  f"{r['env_steps_per_s_b8']:.0f} env steps/s (CPU time {r['cpu_ms_b1']:.1f} / {r['cpu_ms_b8']:.1f} ms"
                  f" = {r['env_steps_per_s_b8_cpu']:.0f} env steps/s per core), "
                  f"step 600 / step 10 = {r['ratio_600_10']:.3f} (CPU {r['ratio_600_10_cpu']:.3f}) "
                  f"({r['step_ms_at_600']:.1f} / {r['step_ms_at_10']:.1f} ms at batch {r['ratio_batch']}), "
                  f"threads {r['threads']}, load {r['loadavg_1min']}")
        if r["ratio_600_10"] > 1.2:
            print(f"  MISSED: {name} ratio_600_10 {r['ratio_600_10']} > 1.2")
            ok = False
        if name == "small" and r["env_steps_per_s_b8"] < 100:
            print(f"  MISSED: small preset {r['env_steps_per_s_b8']} env steps/s at batch 8 < 100 (wall clock;"
                  f" {r['env_steps_per_s_b8_cpu']} from CPU time, i.e. with a core to itself)")
            ok = False
        sys.stdout.flush()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
