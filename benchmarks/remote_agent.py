"""A remote agent's per-step overhead on loopback: what `--kind remote` adds to each step when the agent itself takes
no time (a no-op agent served by `evalapp agent-serve` in another process), frame sent as PNG and as raw bytes.

Run:  .venv/bin/python benchmarks/remote_agent.py [--steps 300] [--size 640x360]
Prints p50 and p95 of the time one step's ``RemotePolicy.act`` takes (encode the observation, POST /act, the server
decodes it and asks the agent, the answer comes back and is checked), with the frames of a real episode, and the CPU
each step costs the rollout's process and the server's (read from /proc): on a loaded machine the wall figures are
mostly waiting for a core, the CPU figures what the protocol itself costs.
"""
from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import requests

ROOT = Path(__file__).resolve().parents[1]


class NoopAgent:
    def reset(self, task: str, reference: object) -> None:
        pass

    def act(self, observation: dict) -> dict:
        return {}


def make_noop() -> NoopAgent:
    return NoopAgent()


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def measure(url: str, frame: str, size: tuple[int, int], steps: int, server_pid: int) -> tuple[np.ndarray, float,
                                                                                                 float]:
    """(milliseconds per step, rollout CPU ms per step, server CPU ms per step) of a remote no-op agent."""
    from evalapp.agents.registry import make_spec
    from evalapp.agents.filming import EpisodeSpec
    from evalapp.agents.remote import RemotePolicy
    from evalapp.sim.env import make_env

    spec = make_spec("bench", "remote", {"url": url, "frame": frame, "reference": False})
    env = make_env("collect_wood", seed=0, render_size=size, max_steps=10**6)
    obs, info = env.reset()
    policy = RemotePolicy(spec)
    policy.reset([env], [EpisodeSpec("bench", "collect_wood", 0, 0, steps)])
    times, cpu, served = [], 0.0, -_cpu_s(server_pid)
    rng = np.random.default_rng(0)
    for _ in range(steps):
        t0, c0 = time.perf_counter(), time.process_time()
        policy.act([obs], [env], [info])
        times.append((time.perf_counter() - t0) * 1000)
        cpu += time.process_time() - c0
        obs, _, _, _, info = env.step({"forward": 1, "camera": [0.0, float(rng.normal(0, 5))]})
    served += _cpu_s(server_pid)
    policy.close()
    return np.array(times[10:]), cpu / steps * 1000, served / steps * 1000  # the first steps open the connection


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--size", default="640x360")
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.split("x"))
    port = _port()
    exe = str(Path(sys.executable).with_name("evalapp"))
    server = subprocess.Popen([exe, "agent-serve", "benchmarks.remote_agent:make_noop", "--port", str(port)], cwd=ROOT,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    out = {}
    try:
        for _ in range(300):
            try:
                requests.get(url, timeout=1)
                break
            except requests.ConnectionError:
                time.sleep(0.1)
        print(f"load average {os.getloadavg()[0]:.1f}; {args.steps} steps at {size[0]}x{size[1]}, no-op agent on "
              f"loopback")
        for frame in ("png", "raw"):
            ms, cpu, served = measure(url, frame, size, args.steps, server.pid)
            out[frame] = {"p50": float(np.percentile(ms, 50)), "p95": float(np.percentile(ms, 95)), "cpu_ms": cpu,
                          "server_cpu_ms": served}
            print(f"frame {frame}: per-step overhead p50 {out[frame]['p50']:.1f} ms, p95 {out[frame]['p95']:.1f} ms; "
                  f"CPU per step: rollout {cpu:.1f} ms, server {served:.1f} ms")
    finally:
        server.kill()
        server.wait()
    return out


if __name__ == "__main__":
    main()
