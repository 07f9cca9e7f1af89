"""What a padded or trimmed copy costs: the first request for a video served at another length waits for it.

A pair of videos of different lengths is served at one length (evalapp/media/fitted.py): the first request for the
shorter (pad) or longer (trim) video writes a copy with the serving encoder; later requests read the file. This
times that copy for a rollout-like video (the embedded world, 640x360) from its stored length to another.

    .venv/bin/python benchmarks/fitted.py                    # 200 frames padded to 600, and trimmed to 100
    .venv/bin/python benchmarks/fitted.py --frames 120 --to 41,600
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200, help="length of the stored video")
    ap.add_argument("--to", default="600,100", help="lengths to serve it at, comma-separated")
    ap.add_argument("--repeat", type=int, default=3, help="copies timed per length (best is printed)")
    args = ap.parse_args()

    from evalapp.sim.actions import noop
    from evalapp.sim.env import make_env
    from evalapp.media.fitted import fitted_video
    from evalapp.media.video_format import FormatWriter

    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "stored.mp4"
        env = make_env("collect_wood", seed=1, render_size=(640, 360), max_steps=args.frames + 1)
        env.reset()
        w = FormatWriter(src)
        for i in range(args.frames):
            a = noop()
            a["forward"], a["camera"] = int(i % 3 == 0), [0.0, 3.0]
            obs, *_ = env.step(a)
            w.write(obs["pov"])
        w.close()
        print(f"stored video: {args.frames} frames, {src.stat().st_size / 1e6:.2f} MB; load {os.getloadavg()[0]:.1f}")
        for n in (int(x) for x in args.to.split(",")):
            best = float("inf")
            for r in range(args.repeat):
                video_dir = Path(tmp) / f"v{n}-{r}"
                t0 = time.perf_counter()
                out = fitted_video(video_dir, "0" * 64, src, n)
                best = min(best, time.perf_counter() - t0)
            what = "padded" if n > args.frames else "trimmed"
            print(f"{what} to {n} frames: {best:.2f} s (best of {args.repeat}), {out.stat().st_size / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
