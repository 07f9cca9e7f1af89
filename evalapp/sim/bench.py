"""Steps-per-second measurement shared by `evalapp sim bench` and benchmarks/sim.py."""
from __future__ import annotations

import os
import time

import numpy as np


def action_script(n: int, seed: int = 0) -> list[dict]:
    """A fixed mix of walking, jumping, turning, attacking and using (replayed identically per size)."""
    rng = np.random.default_rng(seed)
    return [{"forward": int(rng.random() < 0.7), "jump": int(rng.random() < 0.1), "attack": int(rng.random() < 0.3),
             "use": int(rng.random() < 0.05), "left": int(rng.random() < 0.1),
             "camera": [float(rng.normal(0, 2)), float(rng.normal(0, 6))]} for _ in range(n)]


def steps_per_second(task: str, size: tuple[int, int], steps: int, seed: int = 0,
                     window: int = 100, screen: bool = False) -> tuple[float, float, float]:
    """(wall steps/s, CPU ms per step, steps/s of the fastest ``window``-step stretch) after warming the JIT and
    the caches. The fastest stretch is timeit's "min of repeats": what the machine does when nothing else runs,
    while the overall figure includes whatever else the machine did meanwhile. ``screen``: with the inventory
    screen open throughout (the same script then moves the cursor and clicks)."""
    from .env import make_env
    env = make_env(task, seed=seed, render_size=size)
    acts = action_script(steps, seed)
    for _ in range(2):                      # warm up, then start the timed episode afresh
        env.reset()
        if screen:
            env.step({"inventory": 1})
        if _ == 0:
            for a in acts[:30]:
                env.step(a)
    marks = []
    t0, c0 = time.perf_counter(), time.process_time()
    for k, a in enumerate(acts):
        if k % window == 0:
            marks.append(time.perf_counter())
        env.step(a)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    marks.append(t0 + wall)
    full = [(marks[i + 1] - marks[i]) for i in range(len(marks) - 1) if (i + 1) * window <= steps]
    best = window / min(full) if full else steps / wall
    return steps / wall, cpu / steps * 1000, best


def _cpu_times() -> list[int] | None:
    """The machine's CPU counters (/proc/stat's first line: user nice system idle iowait irq softirq steal), or
    None where there is no /proc."""
    try:
        with open("/proc/stat") as f:
            return [int(v) for v in f.readline().split()[1:9]]
    except (OSError, ValueError):
        return None


def _shares(before: list[int] | None, after: list[int] | None) -> dict:
    """Of all CPU time (every core) during the run: the share other processes used and the share the hypervisor
    stole (a virtual machine's neighbours), in percent; both make the wall figures drop."""
    if before is None or after is None:
        return {}
    d = [b - a for a, b in zip(before, after)]
    total = sum(d) or 1
    return {"steal_pct": round(100 * d[7] / total, 1), "idle_pct": round(100 * (d[3] + d[4]) / total, 1)}


def run_bench(task: str = "collect_wood", steps: int = 400) -> dict:
    from numba import get_num_threads, threading_layer
    c0 = _cpu_times()
    full, full_cpu, full_best = steps_per_second(task, (640, 360), steps)
    c1 = _cpu_times()
    fast, fast_cpu, fast_best = steps_per_second(task, (128, 128), steps * 3)
    c2 = _cpu_times()
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = float("nan")
    return {"task": task, "threads": get_num_threads(), "threading_layer": threading_layer(),
            "cpus": os.cpu_count(), "load_avg_1min": round(load, 2),
            "steps_per_s_640x360": round(full, 1), "cpu_ms_per_step_640x360": round(full_cpu, 2),
            "best_100_steps_per_s_640x360": round(full_best, 1),
            "steps_per_s_128x128_fast": round(fast, 1), "cpu_ms_per_step_128x128_fast": round(fast_cpu, 2),
            "best_100_steps_per_s_128x128_fast": round(fast_best, 1),
            "machine_640x360": _shares(c0, c1), "machine_128x128_fast": _shares(c1, c2)}


def run_screen_bench(task: str = "collect_wood", steps: int = 400) -> dict:
    """The same two sizes with and without a screen open, runs alternated so both see the same machine."""
    out = {}
    for size, key, n in (((640, 360), "640x360", steps), ((128, 128), "128x128_fast", steps * 3)):
        for screen in (False, True):
            sps, cpu, best = steps_per_second(task, size, n, screen=screen)
            tag = f"{key}{'_screen' if screen else ''}"
            out[f"steps_per_s_{tag}"], out[f"cpu_ms_per_step_{tag}"] = round(sps, 1), round(cpu, 2)
            out[f"best_100_steps_per_s_{tag}"] = round(best, 1)
    return out


def format_screen_bench(r: dict) -> str:
    lines = ["  with the inventory screen open (alternated with runs without):"]
    for key, label in (("640x360", "640x360 rendering"), ("128x128_fast", "128x128 fast path")):
        a, b = r[f"steps_per_s_{key}"], r[f"steps_per_s_{key}_screen"]
        ca, cb = r[f"cpu_ms_per_step_{key}"], r[f"cpu_ms_per_step_{key}_screen"]
        lines.append(f"  {label:<18}: {a:7.1f} steps/s without, {b:7.1f} with a screen ({100 * (b / a - 1):+.0f}%); "
                     f"CPU ms/step {ca:.2f} -> {cb:.2f}")
    return "\n".join(lines)


def format_bench(r: dict) -> str:
    return "\n".join([
        f"sim bench: task {r['task']}, {r['threads']} numba threads ({r['threading_layer']}), {r['cpus']} CPUs, "
        f"load average {r['load_avg_1min']}",
        f"  640x360 rendering : {r['steps_per_s_640x360']:7.1f} steps/s  ({r['cpu_ms_per_step_640x360']:.2f} CPU ms/step;"
        f" fastest 100 steps {r['best_100_steps_per_s_640x360']:.1f}/s)   target >= 60",
        f"  128x128 fast path : {r['steps_per_s_128x128_fast']:7.1f} steps/s  ({r['cpu_ms_per_step_128x128_fast']:.2f} CPU "
        f"ms/step; fastest 100 steps {r['best_100_steps_per_s_128x128_fast']:.1f}/s)   target >= 500",
        *([f"  CPU stolen by the hypervisor during the runs: {r['machine_640x360']['steal_pct']}% and "
           f"{r['machine_128x128_fast']['steal_pct']}% (idle {r['machine_640x360']['idle_pct']}% and "
           f"{r['machine_128x128_fast']['idle_pct']}%)"] if r.get("machine_128x128_fast") else []),
    ])
