"""One GROOT training step's time (issue 31: the training recipe's cost is steps x this), for the three bundled
agents' conditionings (GROOT: video, VPT(bc): none, STEVE-1(visual): last_frames), on group-start data.

Run: .venv/bin/python benchmarks/groot_train_step.py [--threads N] [--batch-size 8] [--steps 5] [--data DIR] [--json]
     [--frozen-backbone bundled:vpt-bc]
``--frozen-backbone CKPT`` times each agent twice: training the whole model on the pixels, and with CKPT's backbone
and spatial pool frozen and their embeddings cached (groot/features.py; the cache is made before the timed runs and
its cost printed apart, as a data set's one-off cost).
Without --data it first makes a small group-start data set (``evalapp dataset --regime groups``: one episode of
each of the 30 tasks, 300 steps at 128x128) in a temporary folder. The step time is (time of a run of 1 + N steps
- time of a run of 1 step) / N on the same loaded data set, so loading and model setup are not counted; the CPU
time per step is printed beside the wall time (the machine is shared) with the load average.
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
import time


CONDITIONINGS = {"GROOT": "video", "VPT(bc)": "none", "STEVE-1(visual)": "last_frames"}


def _timed_run(data: object, out: str, steps: int, conditioning: str, batch: int,
               frozen: str | None = None) -> tuple[float, float]:
    from groot.train import TrainArgs, train

    args = TrainArgs(data="-", out=out, preset="small", steps=steps, batch_size=batch, save_every=10**9,
                     log_every=10**9, seed=0, config_overrides={"conditioning": conditioning},
                     bc_reduction="sum", goal_noise=0.0, frozen_backbone=frozen)
    w, c = time.perf_counter(), time.process_time()
    train(args, log=lambda m: None, dataset=data)
    return time.perf_counter() - w, time.process_time() - c


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--batch-size", type=int, default=8)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--data", default=None)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--frozen-backbone", default=None, metavar="CKPT",
                    help="also time training with this checkpoint's backbone frozen and its embeddings cached")
    args = ap.parse_args()
    import torch

    from evalapp.research.dataset import make_dataset
    from groot.config import get_preset
    from groot.data import EpisodeDataset

    torch.set_num_threads(args.threads)
    tmp = tempfile.TemporaryDirectory()
    data_dir = args.data
    made = None
    if data_dir is None:
        data_dir = os.path.join(tmp.name, "data")
        made = make_dataset(data_dir, None, 1, 300, 0, travel=0, random_episodes=0, workers=1, regime="groups")
    cfg = get_preset("small")
    data = EpisodeDataset(data_dir, cfg.image_size, cfg.chunk)
    out = {"threads": args.threads, "batch_size": args.batch_size, "segments": len(data),
           "episodes": len(data.episodes), "made_data_s": None if made is None else made["seconds"], "agents": {}}
    frozen = None
    if args.frozen_backbone:
        from groot.checkpoint import checkpoint_path, load_checkpoint
        from groot.features import cache_features

        frozen = str(checkpoint_path(args.frozen_backbone))
        w, c = time.perf_counter(), time.process_time()
        source, _ = load_checkpoint(frozen)
        cache_features(source, [ep.path for ep in data.episodes], lambda i: data.episodes[i].frames())
        frames = sum(len(ep.buttons) for ep in data.episodes)
        out["cache"] = {"frames": frames, "s": round(time.perf_counter() - w, 2),
                        "cpu_s": round(time.process_time() - c, 2)}
    load = os.getloadavg()[0]
    modes = [("pixels", None)] + ([("frozen", frozen)] if frozen else [])
    for name, cond in CONDITIONINGS.items():
        for mode, source in modes:
            ckpt = os.path.join(tmp.name, f"{cond}.pt")
            one = _timed_run(data, ckpt, 1, cond, args.batch_size, source)
            os.remove(ckpt)
            more = _timed_run(data, ckpt, 1 + args.steps, cond, args.batch_size, source)
            os.remove(ckpt)
            key = name if mode == "pixels" else f"{name} frozen backbone"
            out["agents"][key] = {"conditioning": cond, "step_s": round((more[0] - one[0]) / args.steps, 3),
                                  "cpu_s": round((more[1] - one[1]) / args.steps, 3)}
    out["loadavg_1min"] = round(max(load, os.getloadavg()[0]), 2)
    if args.json:
        print(json.dumps(out))
    else:
        print(f"small preset, batch {args.batch_size} segments of {cfg.chunk} steps, {args.threads} torch thread(s), "
              f"{out['segments']} segments of {out['episodes']} group-start episodes, load {out['loadavg_1min']}:")
        if "cache" in out:
            print(f"  embedding cache of {out['cache']['frames']} frames: {out['cache']['s']:.1f} s "
                  f"(CPU {out['cache']['cpu_s']:.1f} s), once per data set and backbone")
        for name, r in out["agents"].items():
            print(f"  {name:<32} ({r['conditioning']:<11}) {r['step_s']:.2f} s / training step "
                  f"(CPU {r['cpu_s']:.2f} s)")
    tmp.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
