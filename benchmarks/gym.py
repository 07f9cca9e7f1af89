"""Steps per second through the Gymnasium wrapper (``gymnasium.make("SkillForge/<task>-v0")``, with the wrappers
make adds) against :class:`SimEnv` directly: the same task, world and action script, rounds alternated.

Run:  .venv/bin/python benchmarks/gym.py [--steps 300] [--rounds 5] [--task collect_wood]
Target (issue 34): the wrapper costs at most 10 % of SimEnv's steps/s. Printed per size (640x360, and the 128x128
fast path, where a step is cheapest and the wrapper's share largest): the median over rounds of wall steps/s and
of CPU ms per step, and the overhead of each (CPU time is the steadier figure on a shared machine). Each round runs
both, in turn first, and checks that they ended on the same frame (the same episode was played).
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import gymnasium

import evalapp.sim.gym  # noqa: F401  registers the environments
from evalapp.sim.bench import action_script
from evalapp.sim.env import make_env


def _run(env: object, actions: list[dict]) -> tuple[float, float, object]:
    """(wall s, CPU s, last frame) of stepping ``actions`` once (the reset before is not timed)."""
    env.reset(seed=0)
    step = env.step
    t0, c0 = time.perf_counter(), time.process_time()
    for a in actions:
        obs = step(a)[0]
    return time.perf_counter() - t0, time.process_time() - c0, obs["pov"]


def bench(task: str, size: tuple[int, int], steps: int, rounds: int) -> dict:
    actions = action_script(steps)
    sim = make_env(task, seed=0, render_size=size, max_steps=10**6)
    gym = gymnasium.make(f"SkillForge/{task}-v0", size=size, max_steps=10**6)
    _run(sim, actions[:50])  # warm the JIT and the caches
    _run(gym, actions[:50])
    out: dict[str, list] = {"sim": [], "gym": []}
    for k in range(rounds):
        order = (("sim", sim), ("gym", gym)) if k % 2 == 0 else (("gym", gym), ("sim", sim))
        frames = {}
        for name, env in order:
            wall_s, cpu_s, frames[name] = _run(env, actions)
            out[name].append((wall_s, cpu_s))
        assert (frames["sim"] == frames["gym"]).all(), "the two did not play the same episode"
    wall = {k: statistics.median(steps / w for w, _ in v) for k, v in out.items()}
    cpu = {k: statistics.median(c / steps * 1000 for _, c in v) for k, v in out.items()}
    return {"size": size, "sim_steps_s": wall["sim"], "gym_steps_s": wall["gym"],
            "wall_overhead": 1 - wall["gym"] / wall["sim"], "sim_cpu_ms": cpu["sim"], "gym_cpu_ms": cpu["gym"],
            "cpu_overhead": cpu["gym"] / cpu["sim"] - 1}


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--task", default="collect_wood")
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f}; {args.task}, {args.steps} steps x {args.rounds} rounds each")
    results = []
    for size in ((640, 360), (128, 128)):
        r = bench(args.task, size, args.steps, args.rounds)
        results.append(r)
        print(f"{size[0]}x{size[1]}: SimEnv {r['sim_steps_s']:.1f} steps/s, Gymnasium {r['gym_steps_s']:.1f} steps/s "
              f"(wall overhead {100 * r['wall_overhead']:+.1f} %); CPU {r['sim_cpu_ms']:.2f} -> {r['gym_cpu_ms']:.2f} "
              f"ms/step (overhead {100 * r['cpu_overhead']:+.1f} %; target <= 10 %)")
    return results


if __name__ == "__main__":
    main()
