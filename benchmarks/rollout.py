"""Rollout throughput, end to end (world + agent + H.264 encoding + registration), in frames per second.

    .venv/bin/python benchmarks/rollout.py [--steps 100] [--episodes 4] [--size 640x360] [--workers 1,2]

For ``scripted`` and for ``groot`` (small preset; untrained weights unless --checkpoint is given) with 1 and 2
worker processes, on a fresh instance each time (references are made before the clock starts). Also the
parts on their own: rendering a 640x360 frame, encoding it, one batched GROOT step. Target (issue 5): at
least 40 frames/s per machine for groot small at 640x360.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def untrained_checkpoint(folder: Path) -> Path:
    import torch

    from groot.config import get_preset
    from groot.model import Groot
    from groot.checkpoint import save_checkpoint

    torch.manual_seed(0)
    return save_checkpoint(folder / "groot_small_untrained.pt", Groot(get_preset("small")), include_prior=False)


def run(kind: str, workers: int, args, ckpt: Path, tasks: list[str]) -> tuple[float, int, float]:
    from evalapp.agents.registry import make_spec, save_agent
    from evalapp.rollout.execute import run_rollout
    from evalapp.agents.references import BIAS, References
    from evalapp.store.db import Database
    from evalapp.store.setup import init_db

    d = Path(tempfile.mkdtemp(prefix="bench-rollout-"))
    db = Database(f"sqlite:///{d / 'evalapp.db'}")
    init_db(db)
    n_eps = args.episodes * len(tasks)
    if kind == "groot":
        spec = make_spec("GROOT", "groot", {"checkpoint": str(ckpt), "batch": max(1, -(-n_eps // workers))})
        save_agent(db, spec)
        refs = References(d / "references", size=(128, 72))  # small references: made quickly, before timing
        for key in [*tasks, BIAS]:
            refs.ensure(key)
    else:
        spec = make_spec("scripted", "scripted")
    t0 = time.perf_counter()
    s = run_rollout(db, d / "videos", d / "references", [spec], tasks, args.episodes, args.steps, seed=0,
                    workers=workers, size=args.size)
    dt = time.perf_counter() - t0
    db.dispose()
    return s.frames / dt, s.frames, dt


def parts(args) -> None:
    import av  # noqa: F401
    import numpy as np

    from evalapp.media.writer import VideoWriter
    from evalapp.sim.env import make_env

    env = make_env("collect_wood", seed=1, render_size=args.size)
    env.reset()
    env.render()
    t = time.perf_counter()
    for _ in range(20):
        frame = env.render()
    render = (time.perf_counter() - t) / 20
    w = VideoWriter(Path(tempfile.mkdtemp()) / "x.mp4", args.size)
    t = time.perf_counter()
    for i in range(60):
        w.write(np.roll(frame, i, axis=1))
    w.close()
    enc = (time.perf_counter() - t) / 60
    print(f"parts: render {args.size[0]}x{args.size[1]} {1000 * render:.1f} ms/frame ({1 / render:.0f}/s), "
          f"H.264 encode {1000 * enc:.1f} ms/frame ({1 / enc:.0f}/s)")


def main() -> None:
    from evalapp.media.writer import parse_size

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--episodes", type=int, default=4, help="per task (2 tasks)")
    p.add_argument("--size", type=parse_size, default=(640, 360))
    p.add_argument("--workers", default="1,2")
    p.add_argument("--kinds", default="scripted,groot")
    p.add_argument("--checkpoint", type=Path, default=None)
    args = p.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", str(os.cpu_count() or 1))
    tasks = ["collect_wood", "collect_dirt"]
    ckpt = args.checkpoint or untrained_checkpoint(Path(tempfile.mkdtemp()))
    print(f"machine: {os.cpu_count()} cores; {args.episodes} episodes x {len(tasks)} tasks x {args.steps} steps at "
          f"{args.size[0]}x{args.size[1]}; checkpoint {'untrained small' if args.checkpoint is None else ckpt}")
    parts(args)
    run("scripted", 1, argparse.Namespace(**{**vars(args), "steps": 5, "episodes": 1}), ckpt, tasks[:1])  # warm caches
    results = {}
    for kind in args.kinds.split(","):
        for w in (int(x) for x in args.workers.split(",")):
            fps, frames, dt = run(kind, w, args, ckpt, tasks)
            results[(kind, w)] = fps
            print(f"{kind:<9} workers={w}: {fps:6.1f} frames/s end to end ({frames} frames in {dt:.1f} s)")
    g = max((v for (k, _), v in results.items() if k == "groot"), default=None)
    if g is not None:
        print(f"groot small best: {g:.1f} frames/s (target >= 40 per machine: {'met' if g >= 40 else 'NOT met'})")


if __name__ == "__main__":
    main()
