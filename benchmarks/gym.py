"""Steps per second through the Gymnasium wrapper (``gymnasium.make("SkillForge/<task>-v0")``, with the wrappers
make adds) against :class:`SimEnv` directly: the same task, world and action script, rounds alternated.

Run:  .venv/bin/python benchmarks/gym.py [--steps 300] [--rounds 5] [--task collect_wood]
Target (issue 34): the wrapper costs at most 10 % of SimEnv's steps/s. Printed per size (640x360, and the 128x128
fast path, where a step is cheapest and the wrapper's share largest): steps/s and CPU ms per step of each, and the
overhead. The two play the same episode in lockstep (checked frame by frame), every step timed on both in turn,
so a busy neighbour slows both alike; the wrapper's own work per step (the observation turned into the spaces'
types, the info, the end test) is also timed alone, against SimEnv's CPU per step.
"""
from __future__ import annotations

import argparse
import os
import time

import gymnasium

from evalapp.sim.bench import action_script
from evalapp.sim.gym import _info, finished, gym_observation  # importing it registers the environments
from evalapp.sim.env import make_env


def bench(task: str, size: tuple[int, int], steps: int, rounds: int) -> dict:
    """Both envs play the same episode in lockstep, each step timed on each (who goes first alternates), so that
    whatever else the machine does falls on both alike."""
    actions = action_script(steps)
    sim = make_env(task, seed=0, render_size=size, max_steps=10**6)
    gym = gymnasium.make(f"SkillForge/{task}-v0", size=size, max_steps=10**6)
    wall = {"sim": 0.0, "gym": 0.0}
    cpu = {"sim": 0.0, "gym": 0.0}
    for r in range(rounds + 1):  # round 0 warms the JIT and the caches
        sim.reset(seed=0)
        gym.reset(seed=0)
        for k, a in enumerate(actions):
            frames = {}
            for name, env in ((("sim", sim), ("gym", gym)) if k % 2 == 0 else (("gym", gym), ("sim", sim))):
                t0, c0 = time.perf_counter(), time.process_time()  # process: the renderer's threads count too
                frames[name] = env.step(a)[0]["pov"]
                if r:
                    wall[name] += time.perf_counter() - t0
                    cpu[name] += time.process_time() - c0
            assert (frames["sim"] == frames["gym"]).all(), "the two did not play the same episode"
    n = steps * rounds
    return {"size": size, "sim_steps_s": n / wall["sim"], "gym_steps_s": n / wall["gym"],
            "wall_overhead": wall["gym"] / wall["sim"] - 1, "sim_cpu_ms": cpu["sim"] / n * 1000,
            "gym_cpu_ms": cpu["gym"] / n * 1000, "cpu_overhead": cpu["gym"] / cpu["sim"] - 1, "layer_ms": layer_ms(sim)}


def layer_ms(sim: object, calls: int = 3000) -> float:
    """CPU ms per step of what the wrapper adds to a SimEnv step, timed alone on one real observation."""
    obs, _, _, _, info = sim.step({})
    c0 = time.process_time()
    for _ in range(calls):
        gym_observation(obs)
        _info(dict(info))
        finished(info)
    return (time.process_time() - c0) / calls * 1000


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--task", default="collect_wood")
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f}; {args.task}, {args.steps} steps x {args.rounds} rounds, in lockstep")
    results = []
    for size in ((640, 360), (128, 128)):
        r = bench(args.task, size, args.steps, args.rounds)
        results.append(r)
        print(f"{size[0]}x{size[1]}: SimEnv {r['sim_steps_s']:.1f} steps/s, Gymnasium {r['gym_steps_s']:.1f} steps/s "
              f"(wall overhead {100 * r['wall_overhead']:+.1f} %); CPU {r['sim_cpu_ms']:.2f} -> {r['gym_cpu_ms']:.2f} "
              f"ms/step (overhead {100 * r['cpu_overhead']:+.1f} %); the wrapper's own work {1000 * r['layer_ms']:.0f} us "
              f"a step = {100 * r['layer_ms'] / r['sim_cpu_ms']:.1f} % of SimEnv's CPU per step (target <= 10 %)")
    return results


if __name__ == "__main__":
    main()
