"""Steps per second of the embedded world: 640x360 rendering and the 128x128 fast path, one process.

Run:  .venv/bin/python benchmarks/sim.py [--steps 400] [--task collect_wood] [--screen]
Targets (issue 3): >= 60 steps/s at 640x360, >= 500 steps/s on the 128x128 fast path (2-core machine); the last
line is how many times faster the fast path is.
The JIT is warmed (and cached on disk) before timing; a fixed action script is replayed for both sizes.
The load average is printed: on a machine shared with other jobs the wall figures drop, CPU ms/step less so;
"fastest 100 steps" is the quickest 100-step stretch of the run (timeit's min-of-repeats), the machine's speed
when nothing else ran. The kernel runs on both cores, so one busy process beside it halves the fast path; the
share of CPU time that other processes left idle and that the hypervisor stole (this is a VM) is printed too.
"""
from __future__ import annotations

import argparse

from evalapp.sim.bench import format_bench, format_screen_bench, run_bench, run_screen_bench


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--task", default="collect_wood")
    ap.add_argument("--screen", action="store_true", help="also time both sizes with a screen open (issue 16)")
    args = ap.parse_args(argv)
    r = run_bench(args.task, args.steps)
    print(format_bench(r))
    # the comparison tests/sim used to assert (a timing assertion flakes on a loaded machine): printed, not checked
    print(f"  fast path / 640x360: {r['steps_per_s_128x128_fast'] / r['steps_per_s_640x360']:.1f}x wall steps/s, "
          f"{r['cpu_ms_per_step_640x360'] / r['cpu_ms_per_step_128x128_fast']:.1f}x CPU ms/step")
    if args.screen:
        s = run_screen_bench(args.task, args.steps)
        print(format_screen_bench(s))
        r["screen"] = s
    return r


if __name__ == "__main__":
    main()
