"""What putting a video into the serving format costs: seconds and bytes per imported source, and a rollout's file.

    .venv/bin/python benchmarks/normalise.py [--seconds 30]

Sources are the embedded world filmed at 640x360 (turning and walking, as a recording would show), encoded as
recording tools do: x264 at 20 fps (MineStudio-like, 640x360: re-encoded only), x264 at 30 fps 1280x720, and
MPEG-4 part 2 (OpenCV ``mp4v``-like) at 25 fps 320x240. Each is stored with ``store_video`` (header check, probe by
decoding every frame, re-encode, re-probe, content-addressed store); the time is the whole call.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def world_frames(n: int, size: tuple[int, int]) -> list:
    import numpy as np

    from evalapp.sim.actions import noop
    from evalapp.sim.env import make_env

    env = make_env("collect_wood", seed=3, render_size=size, max_steps=n + 1)
    env.reset()
    out = []
    for i in range(n):
        a = noop()
        a["forward"], a["camera"] = int(i % 3 == 0), np.array([0.0, 3.0])
        out.append(env.step(a)[0]["pov"])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0)
    args = ap.parse_args()

    from evalapp.media.video_format import FormatWriter, SERVING
    from evalapp.media.videos import store_video
    from tests.helpers.videos import encode

    d = Path(tempfile.mkdtemp(prefix="bench-normalise-"))
    sources = [("x264 20 fps 640x360", 20, (640, 360), "libx264", {"preset": "medium", "crf": "20"}),
               ("x264 30 fps 1280x720", 30, (1280, 720), "libx264", {"preset": "veryfast", "crf": "20"}),
               ("mpeg4 25 fps 320x240", 25, (320, 240), "mpeg4", {"qscale": "3"})]
    print(f"serving format: {SERVING.describe()} ({SERVING.key}); sources of {args.seconds:g} s of the embedded world")
    for name, fps, size, codec, options in sources:
        src = encode(d / f"{codec}-{fps}.mp4", world_frames(int(fps * args.seconds), size), fps=fps, codec=codec,
                     options=options)
        t = time.perf_counter()
        stored = store_video(src, d / "store")
        dt = time.perf_counter() - t
        print(f"{name:22s} {src.stat().st_size / 1e6:6.2f} MB -> {stored.probe.size_bytes / 1e6:5.2f} MB, "
              f"{stored.probe.frames} frames, {stored.action}, {dt:5.1f} s ({stored.probe.frames / dt:5.0f} frames/s)")
    frames = world_frames(int(SERVING.fps * args.seconds), SERVING.size)
    t = time.perf_counter()
    w = FormatWriter(d / "rollout.mp4")
    for f in frames:
        w.write(f)
    w.close()
    dt = time.perf_counter() - t
    print(f"{'rollout writer':22s} {'':9s}    {(d / 'rollout.mp4').stat().st_size / 1e6:5.2f} MB, {w.frames} frames, "
          f"encoded in {dt:5.1f} s ({w.frames / dt:5.0f} frames/s)")


if __name__ == "__main__":
    main()
