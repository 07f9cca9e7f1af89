"""Training: behaviour cloning under a KL constraint (paper eq. 3), AdamW with warm-up, gradient accumulation,
bf16 autocast where the device has it, resumable (checkpoints: groot/checkpoint.py).

    from groot.train import TrainArgs, train
    train(TrainArgs(data="DATA", out="ckpt.pt", preset="small", steps=2000))

The twins train on the same data with ``config_overrides={"conditioning": "none"}`` (VPT(bc): plain BC) or
``{"conditioning": "last_frames"}`` (STEVE-1(visual): BC on hindsight-relabelled goals, ``EpisodeDataset.goal_batch``);
``init`` starts a fresh run from another checkpoint's matching tensors (a twin from a GROOT's trunk and heads).
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Optional, Sequence, Union

import numpy as np
import torch

from .checkpoint import CheckpointError, load_checkpoint, read_checkpoint, save_checkpoint
from .config import get_preset
from .features import FROZEN, cache_features, freeze_backbone
from .losses import segment_loss
from .model import Groot

if TYPE_CHECKING:  # for annotations only: train() imports groot.data where it uses it
    from .data import EpisodeDataset

@dataclass
class TrainArgs:
    data: str                      # folder of episodes (groot/data.py)
    out: str                       # checkpoint written here (every save_every steps and at the end)
    preset: str = "small"          # model preset (ignored when resuming: the checkpoint's config wins)
    steps: int = 1000              # optimizer steps
    batch_size: int = 8            # segments per micro-batch
    accumulate: int = 1            # micro-batches per optimizer step (paper: 8)
    lr: float = 3e-4               # peak learning rate (paper: 1.81e-5 at batch 128 for a 300M model)
    weight_decay: float = 0.001    # paper
    warmup: int = 100              # linear warm-up steps (paper: 2000)
    bc_weight: float = 1.0         # paper lambda_BC
    kl_weight: float = 0.01        # paper lambda_KL
    bc_reduction: str = "mean"     # "mean": NLL averaged over steps (paper's weights on a per-step NLL); "sum": summed
                                   # over a segment's steps (MineStudio): the same kl_weight is then T x weaker vs BC;
                                   # "segment": each segment's mean x T, every segment counting the same (bc_term)
    free_bits: float = 0.0         # nats per goal slot the KL may hold unpenalised (free bits; 0 = off): lets the
                                   # posterior keep a little information instead of being pulled onto the prior
    kl_warmup: int = 0             # steps over which the KL weight ramps linearly from 0 to kl_weight (KL annealing;
                                   # 0 = off): the goal can become informative before the KL pulls it back
    goal_noise: float = 1.0        # scale of the reparameterisation noise in the goal the decoder trains on:
                                   # goal = mu + goal_noise * sigma * eps. 1 = the paper's sample; 0 = the posterior
                                   # mean, the goal it gets at inference. The KL term is the same either way. At 1
                                   # the bundled posterior's noise is ~5x its signal per dimension and the decoder
                                   # never learns the shared start's first choice (docs/groot.md "The first choice")
    start_weight: float = 1.0      # how much an episode's first step counts in the BC loss (1 = like every step):
                                   # in the shared start that step is the choice of tool, made once and then visible
                                   # in the hand, so it is the one step where only the goal can say what to do
    goal_source: str = "self"      # "self": the goal is encoded from the segment being imitated (the paper's
                                   # self-imitation; the goal can then carry the segment, not the task: docs/groot.md);
                                   # "task": from a segment of another episode of the same task (meta.json "task";
                                   # episodes without one use their own)
    grad_clip: float = 1.0         # keeps early steps of a from-scratch policy stable
    precision: str = "auto"        # "auto" (bf16 on CUDA with bf16 support, else fp32) | "bf16" | "fp32"
    device: str = "auto"           # "auto" | "cpu" | "cuda"
    seed: int = 0
    drop_null: bool = True         # drop null-action steps, as VPT BC
    save_every: int = 500
    log_every: int = 10
    resume: bool = False           # continue from ``out`` if it exists
    weights_dtype: str = "float32"  # stored weights: "float32" | "bfloat16" | "float16" (smaller files)
    config_overrides: Optional[dict] = None  # GrootConfig fields to change from the preset (tests, experiments;
                                   # {"conditioning": "none" | "last_frames"} trains the VPT(bc) / STEVE-1 twin)
    init: Optional[str] = None     # a fresh run starts from this checkpoint's tensors where name and shape match
                                   # (e.g. a twin from a GROOT's trunk and heads); the rest keep their fresh init
    init_skip: tuple[str, ...] = ()  # ... except tensors whose name contains one of these (e.g. "_gate": the
                                   # cross-attention gates start at the config's gate_init, not at the source's)
    frozen_backbone: Optional[str] = None  # a checkpoint whose backbone and spatial pool are copied in and frozen
                                   # (a trained vision encoder, as the paper's pretrained EfficientNet-B0): each
                                   # frame is embedded once and read back (groot/features.py), so a step skips the
                                   # CNN, two thirds of its time on a CPU. A resumed run keeps its own frozen part


def _names(names: Sequence[str], n: int = 4) -> str:
    """A short summary of parameter names: the distinct first two dotted parts, at most ``n`` of them."""
    heads = sorted({".".join(k.split(".")[:2]) for k in names})
    return (", ".join(heads[:n]) + (f" (+{len(heads) - n} more)" if len(heads) > n else "")) or "none"


def resolve_device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def autocast_dtype(precision: str, device: torch.device) -> Optional[torch.dtype]:
    if precision == "fp32":
        return None
    if precision == "bf16":
        return torch.bfloat16
    if device.type == "cuda" and torch.cuda.is_bf16_supported():
        return torch.bfloat16
    return None


def lr_at(step: int, args: TrainArgs) -> float:
    """Linear warm-up to ``lr``, then cosine decay to lr / 10 at ``steps``."""
    if step < args.warmup:
        return args.lr * (step + 1) / args.warmup
    progress = min(1.0, (step - args.warmup) / max(1, args.steps - args.warmup))
    return args.lr * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * progress)))


def decay_parameter_names(model: torch.nn.Module) -> set[str]:
    """Names of the parameters that get weight decay: the weight matrices of linear and convolution layers. Not
    biases, norms, gates, relative-position biases, or embedding-like tables (positional embeddings, summary
    slots, the [sp] token, the previous-action key table): chosen by the kind of module that owns the parameter,
    not by its name (a name filter such as "pos" would also catch every posterior.* matrix)."""
    names = set()
    for mod_name, m in model.named_modules():
        if isinstance(m, (torch.nn.Linear, torch.nn.Conv1d, torch.nn.Conv2d)) and m.weight.dim() >= 2:
            names.add(f"{mod_name}.weight" if mod_name else "weight")
    return names


def kl_weight_at(step: int, args: TrainArgs) -> float:
    """kl_weight, ramped linearly from 0 over the first ``kl_warmup`` steps (KL annealing)."""
    if args.kl_warmup <= 0:
        return args.kl_weight
    return args.kl_weight * min(1.0, (step + 1) / args.kl_warmup)


def make_optimizer(model: Groot, args: TrainArgs) -> torch.optim.AdamW:
    """AdamW; weight decay on linear/conv weight matrices only (``decay_parameter_names``)."""
    names = decay_parameter_names(model)
    decay, no_decay = [], []
    for name, p in model.named_parameters():
        if p.requires_grad:  # a frozen backbone is not the optimizer's
            (decay if name in names else no_decay).append(p)
    return torch.optim.AdamW([{"params": decay, "weight_decay": args.weight_decay},
                              {"params": no_decay, "weight_decay": 0.0}], lr=args.lr, betas=(0.9, 0.95))


def init_from(model: Groot, path: Union[str, Path], skip: Sequence[str] = (), keep: Sequence[str] = ()) -> dict:
    """Copy into ``model`` every tensor of checkpoint ``path`` whose name and shape match, except names containing a
    ``skip`` substring (and, given ``keep``, only names starting with one of its prefixes). Returns {"copied": n,
    "fresh": [names kept at their init], "dropped": [source names not used]}: a twin made from a GROOT keeps its
    trunk and heads and drops (or re-initialises) the goal pathway."""
    src = read_checkpoint(path)["model"]
    own = model.state_dict()
    copied, fresh = {}, []
    for name, tensor in own.items():
        s = src.get(name)
        wanted = not any(k in name for k in skip) and (not keep or name.startswith(tuple(keep)))
        if s is not None and s.shape == tensor.shape and wanted:
            copied[name] = s.to(tensor.dtype)
        else:
            fresh.append(name)
    model.load_state_dict({**own, **copied})
    return {"copied": len(copied), "fresh": fresh, "dropped": sorted(set(src) - set(copied))}


def segment_tasks(ds: EpisodeDataset) -> list:
    """The meta.json task of each segment's episode (None without one)."""
    tasks = []
    for ep in ds.episodes:
        meta = ep.path / "meta.json"
        tasks.append(json.loads(meta.read_text()).get("task") if meta.is_file() else None)
    return [tasks[e] for e, _ in ds.segments]


def partners(idx: Union[Sequence[int], np.ndarray], seg_task: list, seg_episode: list,
             rng: np.random.Generator) -> list:
    """For each segment index, one from another episode of the same task (itself when there is none)."""
    out = []
    for i in idx:
        t = seg_task[i]
        pool = [j for j in range(len(seg_task))
                if t is not None and seg_task[j] == t and seg_episode[j] != seg_episode[i]]
        out.append(int(rng.choice(pool)) if pool else int(i))
    return out


def step_weights(b: dict, args: TrainArgs) -> Optional[torch.Tensor]:
    """(B, T) weights of the BC loss: ``start_weight`` at an episode's first step, 1 elsewhere (None when all 1)."""
    if args.start_weight == 1.0:
        return None
    return 1.0 + (args.start_weight - 1.0) * b["start"].float()


def loss_terms(model: Groot, b: dict, ref: Optional[dict], args: TrainArgs,
               gen: Optional[torch.Generator]) -> tuple[dict, torch.Tensor, Optional[torch.Tensor]]:
    """-> (outputs, bc_weight x the BC term as the loss counts it, the penalised KL or None for the twins): the loss
    is their sum with the KL weighted by ``kl_weight_at``. ``ref`` (goal_source "task", a segment of another episode
    of the same task per segment): GROOT's goal and KL come from it; otherwise from ``b`` itself (self-imitation).
    STEVE-1(visual)'s hindsight goals are ``b``'s goal_frames and goal_mask."""
    r = segment_loss(model, b, gen, goal_from=ref, bc_reduction=args.bc_reduction, free_bits=args.free_bits,
                     goal_noise=args.goal_noise, step_weight=step_weights(b, args))
    return r.out, args.bc_weight * r.bc, r.kl


# ------------------------------------------------------------------------------------------ the loop
def _to_device(batch: dict, device: torch.device) -> dict:
    return {k: torch.from_numpy(np.ascontiguousarray(v)).to(device) for k, v in batch.items()}


def train(args: TrainArgs, log: Callable[[str], None] = print,
          dataset: Optional[EpisodeDataset] = None) -> dict:
    """Train (or resume) and write ``args.out``. Returns a summary: {"step", "loss", "bc", "kl", "history"}."""
    from .data import EpisodeDataset

    device = resolve_device(args.device)
    torch.manual_seed(args.seed)
    out = Path(args.out)
    start_step, optimizer_state = 0, None
    if args.resume and out.is_file():
        model, ckpt = load_checkpoint(out, map_location=device)
        if model.config.conditioning == "video" and not ckpt["has_prior"]:
            raise CheckpointError(f"{out}: an inference checkpoint (no prior encoder) cannot be resumed")
        start_step, optimizer_state = int(ckpt.get("step", 0)), ckpt.get("optimizer")
        if "rng" in ckpt:
            torch.set_rng_state(ckpt["rng"].cpu())
        log(f"resuming {out} at step {start_step}")
    else:
        config = get_preset(args.preset)
        if args.config_overrides:
            config = config.replace(**args.config_overrides)
        model = Groot(config).to(device)
        if args.init:
            r = init_from(model, args.init, args.init_skip)
            log(f"initialised {r['copied']} tensors from {args.init}; fresh: {_names(r['fresh'])}; "
                f"not used: {_names(r['dropped'])}")
        if args.frozen_backbone:
            r = init_from(model, args.frozen_backbone, keep=FROZEN)
            missing = [n for n in r["fresh"] if n.startswith(FROZEN)]
            if missing:
                raise ValueError(f"{args.frozen_backbone}: its backbone does not fit this model's "
                                 f"({_names(missing)} differ in name or shape)")
            log(f"backbone and pool ({r['copied']} tensors) from {args.frozen_backbone}, frozen")
    config = model.config
    key = None
    if args.frozen_backbone:
        freeze_backbone(model)
        if dataset is None:
            dataset = EpisodeDataset(args.data, config.image_size, config.chunk, drop_null=args.drop_null)
        episodes = dataset.episodes
        key = cache_features(model, [ep.path for ep in episodes], lambda i: episodes[i].frames(), log)
        dataset = dataset.with_features(key)
    if dataset is None:
        dataset = EpisodeDataset(args.data, config.image_size, config.chunk, drop_null=args.drop_null)
    log(f"{len(dataset)} segments of {config.chunk} steps from {len(dataset.episodes)} episodes; "
        f"{model.num_params() / 1e6:.2f}M parameters; device {device}")
    if args.goal_source not in ("self", "task"):
        raise ValueError(f"goal_source {args.goal_source!r}: use 'self' or 'task'")
    if args.goal_source == "task" and config.conditioning != "video":
        raise ValueError(f"goal_source 'task' is GROOT's (conditioning 'video'), not {config.conditioning!r}'s")
    seg_task = segment_tasks(dataset) if args.goal_source == "task" else None
    seg_episode = [e for e, _ in dataset.segments]
    optimizer = make_optimizer(model, args)
    if optimizer_state is not None:
        optimizer.load_state_dict(optimizer_state)
    amp = autocast_dtype(args.precision, device)
    rng = np.random.default_rng(args.seed + start_step)
    gen = torch.Generator(device=device).manual_seed(args.seed + start_step)
    model.train()
    if key is not None:
        freeze_backbone(model)  # its BatchNorm keeps the statistics the cached embeddings were made with
    history: list[dict] = []
    t0 = time.perf_counter()
    step = start_step
    for step in range(start_step, args.steps):
        for g in optimizer.param_groups:
            g["lr"] = lr_at(step, args)
        totals = {"loss": 0.0, "bc": 0.0, "kl": 0.0}
        for _ in range(args.accumulate):
            idx = rng.choice(len(dataset), size=args.batch_size, replace=len(dataset) < args.batch_size)
            b = _to_device(dataset.batch(idx), device)
            ref = None if seg_task is None else \
                _to_device(dataset.batch(partners(idx, seg_task, seg_episode, rng)), device)
            # STEVE-1(visual): each segment's goal = frames from later in its own episode (hindsight relabelling)
            goals = _to_device(dataset.goal_batch(idx, rng, config.goal_frames), device) \
                if config.conditioning == "last_frames" else {}
            with torch.autocast(device.type, dtype=amp or torch.float32, enabled=amp is not None):
                outputs, bc, kl = loss_terms(model, {**b, **goals}, ref, args, gen)
                loss = bc if kl is None else bc + kl_weight_at(step, args) * kl
            (loss / args.accumulate).backward()
            totals["loss"] += loss.item() / args.accumulate
            totals["bc"] += outputs["bc"].item() / args.accumulate
            totals["kl"] += (outputs["kl"].item() if "kl" in outputs else 0.0) / args.accumulate  # twins: no KL
        torch.nn.utils.clip_grad_norm_(model.parameters(), args.grad_clip)
        optimizer.step()
        optimizer.zero_grad(set_to_none=True)
        history.append({"step": step + 1, **totals})
        if (step + 1) % args.log_every == 0 or step == start_step:
            rate = (step + 1 - start_step) / (time.perf_counter() - t0)
            log(f"step {step + 1}/{args.steps} loss {totals['loss']:.4f} bc {totals['bc']:.4f} "
                f"kl {totals['kl']:.4f} lr {lr_at(step, args):.2e} ({rate:.2f} steps/s)")
        if (step + 1) % args.save_every == 0 and step + 1 < args.steps:
            save_checkpoint(out, model, "float32", step + 1, optimizer, args)
    final_step = max(step + 1, start_step) if args.steps > start_step else start_step
    save_checkpoint(out, model, args.weights_dtype if args.weights_dtype else "float32", final_step,
                    optimizer if args.weights_dtype == "float32" else None, args)
    log(f"wrote {out} (step {final_step})")
    model.eval()
    last = history[-1] if history else {}
    return {"step": final_step, "loss": last.get("loss"), "bc": last.get("bc"), "kl": last.get("kl"),
            "history": history, "model": model}

