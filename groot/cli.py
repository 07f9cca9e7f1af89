"""The ``groot`` command, every subcommand: thin click wrappers over groot.train, groot.checkpoint, groot.bench and
groot.experiments."""
from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional

import click

from .config import PRESETS


@click.group()
def main() -> None:
    """GROOT: train the video-instructed policy on episode folders, export it, benchmark its speed, and run the
    research experiments on it (goal-probe, levers).

    \b
    Examples:
      groot train --data episodes/ --preset small --out groot_small.pt --steps 2000
      groot export groot_small.pt groot_small_bf16.pt
      groot bench --json
      groot goal-probe --data /tmp/probe
      groot levers --data /work/groot-data/shared-128 --steps 300 --json
    """


@main.command()
@click.option("--data", "data", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Folder of episode folders (frames.npy or video.mp4 + actions.jsonl; see docs/groot.md).")
@click.option("--preset", default="small", show_default=True, help=f"Model preset: {', '.join(PRESETS)}.")
@click.option("--out", required=True, type=click.Path(dir_okay=False, path_type=Path), help="Checkpoint to write.")
@click.option("--steps", default=1000, show_default=True, type=click.IntRange(min=1), help="Optimizer steps.")
@click.option("--batch-size", default=8, show_default=True, type=click.IntRange(min=1), help="Segments per micro-batch.")
@click.option("--accumulate", default=1, show_default=True, type=click.IntRange(min=1),
              help="Micro-batches per optimizer step (gradient accumulation).")
@click.option("--lr", default=3e-4, show_default=True, type=click.FloatRange(min=0, min_open=True), help="Peak learning rate.")
@click.option("--warmup", default=100, show_default=True, type=click.IntRange(min=1), help="Linear warm-up steps.")
@click.option("--kl-weight", default=0.01, show_default=True, type=float, help="lambda_KL (paper: 0.01).")
@click.option("--bc-reduction", default="mean", show_default=True, type=click.Choice(["mean", "sum", "segment"]),
              help="BC NLL averaged over steps (mean), summed over a segment's steps (sum, MineStudio's), or each "
                   "segment's mean times its length T (segment: short episodes count as much as long ones).")
@click.option("--free-bits", default=0.0, show_default=True, type=click.FloatRange(min=0),
              help="Nats per goal slot the KL may hold unpenalised (0 = off).")
@click.option("--kl-warmup", default=0, show_default=True, type=click.IntRange(min=0),
              help="Steps over which the KL weight ramps up from 0 (0 = off).")
@click.option("--goal-noise", default=1.0, show_default=True, type=click.FloatRange(min=0),
              help="Scale of the posterior's sampling noise in the goal the decoder trains on (1: the paper's "
                   "sample; 0: the posterior mean, the goal it gets at inference).")
@click.option("--start-weight", default=1.0, show_default=True, type=click.FloatRange(min=0),
              help="How much an episode's first step (the shared start's choice of tool) counts in the BC loss "
                   "(1 = like every other step).")
@click.option("--goal-source", default="self", show_default=True, type=click.Choice(["self", "task"]),
              help="self: encode the goal from the segment imitated (the paper); task: from another episode of the "
                   "same task (meta.json 'task').")
@click.option("--conditioning", default=None, type=click.Choice(["video", "none", "last_frames"]),
              help="What the policy is given: video (GROOT, the default), none (the VPT(bc) twin: plain BC), "
                   "last_frames (the STEVE-1(visual) twin: the last frames, hindsight-relabelled). Ignored on "
                   "--resume (the checkpoint's config wins).")
@click.option("--init", "init", default=None,
              help="Start a fresh run from this checkpoint's tensors where name and shape match (a path, or "
                   "'bundled' for the shipped GROOT): a twin from a GROOT's trunk and heads.")
@click.option("--init-skip", "init_skip", multiple=True,
              help="With --init: leave tensors whose name contains this at their fresh init (repeatable; e.g. "
                   "_gate so the cross-attention gates start at --gate-init).")
@click.option("--frozen-backbone", "frozen_backbone", default=None,
              help="Copy this checkpoint's backbone and spatial pool (a path, or 'bundled', 'bundled:vpt-bc', ...) "
                   "and freeze them: each frame is embedded once, cached beside its episode as x-<key>.npy, and "
                   "read back, so a step skips the CNN (groot/features.py).")
@click.option("--gate-init", default=None, type=float,
              help="Initial pre-tanh value of the cross-attention gates (default: the preset's, 0 = Flamingo's).")
@click.option("--posterior-sigma-init", default=None, type=click.FloatRange(min=0, min_open=True),
              help="GROOT's posterior sigma at initialisation (default 1; the preset's). Ignored on --resume.")
@click.option("--precision", default="auto", show_default=True, type=click.Choice(["auto", "bf16", "fp32"]),
              help="auto = bf16 autocast where the device supports it, else fp32.")
@click.option("--device", default="auto", show_default=True, help="auto, cpu, cuda, cuda:1, ...")
@click.option("--keep-null/--drop-null", default=False, show_default=True,
              help="Keep null-action steps (VPT's BC drops them).")
@click.option("--resume", is_flag=True, help="Continue from --out if it exists (weights, optimizer, step).")
@click.option("--save-every", default=500, show_default=True, type=click.IntRange(min=1))
@click.option("--log-every", default=10, show_default=True, type=click.IntRange(min=1))
@click.option("--seed", default=0, show_default=True, type=int)
@click.option("--threads", default=None, type=click.IntRange(min=1), help="torch CPU threads.")
def train(data: Path, preset: str, out: Path, steps: int, batch_size: int, accumulate: int, lr: float, warmup: int,
          kl_weight: float, bc_reduction: str, free_bits: float, kl_warmup: int, goal_noise: float, start_weight: float,
          goal_source: str, conditioning: Optional[str], init: Optional[str], init_skip: tuple[str, ...],
          frozen_backbone: Optional[str],
          gate_init: Optional[float], posterior_sigma_init: Optional[float], precision: str, device: str,
          keep_null: bool, resume: bool, save_every: int, log_every: int, seed: int, threads: Optional[int]) -> None:
    """Train GROOT (BC + KL) on a folder of episodes and write a self-describing checkpoint.

    \b
    Examples:
      groot train --data episodes/ --preset small --out groot_small.pt --steps 2000 --accumulate 2
      groot train --data episodes/ --out vpt_bc.pt --conditioning none --init bundled --steps 200
    """
    import torch

    from .checkpoint import CheckpointError, checkpoint_path
    from .config import get_preset
    from .data import EpisodeFormatError
    from .train import TrainArgs, train as run_train

    if threads:
        torch.set_num_threads(threads)
    try:
        get_preset(preset)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--preset") from exc
    overrides = {k: v for k, v in (("gate_init", gate_init), ("conditioning", conditioning),
                                   ("posterior_sigma_init", posterior_sigma_init)) if v is not None}
    if init_skip and not init:
        raise click.BadParameter("--init-skip needs --init", param_hint="--init-skip")
    args = TrainArgs(data=str(data), out=str(out), preset=preset, steps=steps, batch_size=batch_size,
                     accumulate=accumulate, lr=lr, warmup=warmup, kl_weight=kl_weight, bc_reduction=bc_reduction,
                     free_bits=free_bits, kl_warmup=kl_warmup, goal_noise=goal_noise, start_weight=start_weight,
                     goal_source=goal_source, init=None if init is None else str(checkpoint_path(init)),
                     init_skip=tuple(init_skip), config_overrides=overrides or None, precision=precision,
                     frozen_backbone=None if frozen_backbone is None else str(checkpoint_path(frozen_backbone)),
                     device=device, drop_null=not keep_null, resume=resume, save_every=save_every,
                     log_every=log_every, seed=seed)
    try:
        summary = run_train(args, log=click.echo)
    except (EpisodeFormatError, CheckpointError) as exc:
        raise click.ClickException(str(exc)) from exc
    except ValueError as exc:  # a setting this model cannot take (e.g. --goal-source task for a twin)
        raise click.ClickException(str(exc)) from exc
    click.echo(json.dumps({"out": str(out), "step": summary["step"], "loss": summary["loss"],
                           "bc": summary["bc"], "kl": summary["kl"]}))


@main.command()
@click.argument("src", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("dst", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--dtype", default="bfloat16", show_default=True, type=click.Choice(["bfloat16", "float16", "float32"]))
@click.option("--with-prior", is_flag=True, help="Keep the prior encoder (only needed to train further).")
def export(src: Path, dst: Path, dtype: str, with_prior: bool) -> None:
    """Write a slim inference checkpoint (no optimizer, weights in DTYPE, no prior encoder).

    \b
    Example:
      groot export groot_small.pt groot/assets/groot_small.pt --dtype bfloat16
    """
    from .checkpoint import CheckpointError, export as run_export

    try:
        path = run_export(src, dst, dtype, include_prior=with_prior)
    except CheckpointError as exc:
        raise click.ClickException(str(exc)) from exc
    click.echo(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")


@main.command("goal-probe")
@click.option("--data", "data", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Held-out episode folders, several per task (named <task>_<number>, as `evalapp dataset` names them).")
@click.option("--checkpoint", "checkpoints", multiple=True, default=("bundled", "bundled:vpt-bc", "bundled:steve1-visual"),
              show_default=True, help="A checkpoint file or bundled name; repeat for several.")
@click.option("--threads", default=2, show_default=True, type=click.IntRange(min=1), help="torch CPU threads.")
def goal_probe_cmd(data: Path, checkpoints: tuple[str, ...], threads: int) -> None:
    """Does the goal carry the task? BC loss by step of the episode with each segment's own goal, another
    episode's of the same task and another task's (groot/experiments/goal_probe.py); one JSON line per checkpoint.

    \b
    Example:
      evalapp dataset --out /tmp/probe --regime shared-start --episodes-per-task 8 --travel 0 --random 0 --seed 7
      groot goal-probe --data /tmp/probe
    """
    import torch

    from .checkpoint import CheckpointError, checkpoint_path, load_checkpoint
    from .data import EpisodeFormatError
    from .experiments.goal_probe import goal_probe

    torch.set_num_threads(threads)
    for name in checkpoints:
        try:
            model, _ = load_checkpoint(checkpoint_path(name))
            result = goal_probe(model, data)
        except (EpisodeFormatError, CheckpointError, FileNotFoundError) as exc:
            raise click.ClickException(f"{name}: {exc}") from exc
        click.echo(json.dumps({"checkpoint": name, "conditioning": model.config.conditioning, **result}))
        sys.stdout.flush()


@main.command()
@click.option("--data", required=True, type=click.Path(path_type=Path),
              help="Episode folders; their meta.json 'task' groups the references (`evalapp dataset` writes it).")
@click.option("--steps", default=300, show_default=True, type=int, help="Training steps per setting.")
@click.option("--batch", default=8, show_default=True, type=int, help="Segments per step.")
@click.option("--probe-every", default=50, show_default=True, type=int, help="Steps between probes.")
@click.option("--settings", default="all", show_default=True, help="Comma-separated indices into SETTINGS, or all.")
@click.option("--threads", default=1, show_default=True, type=int, help="torch CPU threads.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object per setting on stdout.")
@click.option("--checkpoint", default=None, type=click.Path(path_type=Path),
              help="Instead of training: the goal metrics of this checkpoint on --data (one JSON line).")
def levers(data: Path, steps: int, batch: int, probe_every: int, settings: str, threads: int, as_json: bool,
           checkpoint: Optional[Path]) -> None:
    """Measure the levers against posterior collapse on a tiny model and a little data: per setting (gate init, KL
    weight and BC reduction, free bits, KL warm-up, the goal's source) the gradients into the goal encoder, the
    goals' separation by task and the policy's TV under two goals (groot/experiments/levers.py). Progress goes to
    stderr, one result per setting to stdout.

    \b
    Examples:
      groot levers --data /work/groot-data/shared-128 --steps 300 --json > levers.jsonl
      groot levers --data HELDOUT --checkpoint run.pt
    """
    import torch

    from .experiments.levers import probe_checkpoint, run_settings, setting_names, summary

    torch.set_num_threads(threads)
    if checkpoint is not None:
        click.echo(json.dumps(probe_checkpoint(checkpoint, data)))
        return
    for r in run_settings(data, setting_names(settings), steps, batch, probe_every,
                          log=lambda s: click.echo(s, err=True)):
        click.echo(json.dumps(r) if as_json else summary(r))
        sys.stdout.flush()


@main.command()
@click.option("--json", "as_json", is_flag=True, help="One JSON object per preset, one per line.")
@click.option("--preset", "presets", multiple=True, type=click.Choice(list(PRESETS)),
              help="Presets to measure (default: all).")
@click.option("--threads", default=2, show_default=True, type=click.IntRange(min=1), help="torch CPU threads.")
def bench(as_json: bool, presets: tuple[str, ...], threads: int) -> None:
    """Per preset: parameters, ms per agent step at batch 1 and 8, and step-600 / step-10 time ratio.

    \b
    Example:
      groot bench --json --preset small
    """
    from .bench import bench_preset

    for name in presets or tuple(PRESETS):
        r = bench_preset(name, threads=threads, reps=30 if name == "small" else 6,
                         ratio_batch=8 if name == "small" else 1)
        if as_json:
            click.echo(json.dumps(r))
        else:
            click.echo(f"{r['preset']:>6}: {r['params'] / 1e6:.1f}M params, {r['step_ms_b1']:.1f} ms/step at "
                       f"batch 1, {r['step_ms_b8']:.1f} ms/step at batch 8 ({r['env_steps_per_s_b8']:.0f} env "
                       f"steps/s), step 600 / step 10 = {r['ratio_600_10']:.2f}")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
