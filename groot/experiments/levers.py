"""Measure the levers against posterior collapse on a tiny model and a little data.

For each setting (gate init, KL weight and BC reduction, free bits, KL warm-up) the same tiny model is trained
from the same seed on the same segments, and every ``probe_every`` steps it records, on one fixed probe batch:

  g_bc_enc   ||d BC / d posterior||: the behaviour-cloning gradient that reaches the goal encoder
  g_kl_enc   ||d (w_KL * KL) / d posterior||: the KL gradient there
  kl, bc     the raw KL (nats, summed over dims) and the per-step BC NLL
  gate       mean |tanh(gate)| of the cross-attention layers

and at the end, from one reference per episode (its first frames, idle ones dropped as at inference):

  sep        between-task / within-task spread of the goal embeddings mu (centroid distances over mean distance
             to the own centroid; ~1 or below = no separation)
  nc_acc     leave-one-out nearest-centroid accuracy of the task from the goal (chance = 1 / tasks)
  tv         mean total-variation distance between the button distributions the policy gives on the same
             frames under two different tasks' references (0 = the goal changes nothing)
  sigma_*    GROOT only: quantiles of the posterior's sigma over references and goal dimensions, and sampled_acc,
             the task accuracy of one sample mu + sigma * eps per reference (the goal training feeds the decoder)
  bc_gain    BC NLL with each segment's goal swapped for another segment's, minus with its own (32 segments, mu
             as at inference): > 0 = the decoder uses what the goal carries

``init`` holds the same goal metrics for the untrained model: a random encoder already maps different videos to
different points, so separation only counts as far as it beats ``init``.

    groot levers --data /work/groot-data/shared-128 --steps 300 --json > levers.jsonl
    groot levers --data /work/groot-data/shared-128 --checkpoint run.pt      # a trained model's goal metrics

Episodes are grouped by the ``task`` of their meta.json (evalapp dataset writes it); ones without a task (travel,
random) are trained on but give no reference.
"""
from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable, Iterator, Optional, Sequence, Union

import numpy as np
import torch
from torch.nn import functional as F

from ..config import GrootConfig
from ..data import EpisodeDataset
from ..frames import active_frames, resize_frames
from ..losses import segment_loss
from ..model import Groot
from ..train import TrainArgs, kl_weight_at, loss_terms, lr_at, make_optimizer, partners, segment_tasks

TINY = GrootConfig(image_size=32, backbone="impala", cnn_widths=(16, 32, 32), cnn_stem=4, d_model=64, n_heads=4,
                   mlp_ratio=2, n_pool_layers=1, n_encoder_layers=2, n_slots=1, max_video_len=64,
                   n_decoder_layers=2, memory=64, chunk=64, temperature=1.0, action_embed_dim=16)

# name -> (config changes, TrainArgs changes)
SETTINGS: dict[str, tuple[dict, dict]] = {
    "baseline (gate 0, KL 0.01, mean BC)": ({}, {}),
    "gate_init 1.0": ({"gate_init": 1.0}, {}),
    "BC summed over steps (KL 1/T as strong)": ({}, {"bc_reduction": "sum"}),
    "free bits 2 nats": ({}, {"free_bits": 2.0}),
    "KL warm-up (all steps)": ({}, {"kl_warmup": -1}),
    "gate 1.0 + BC summed": ({"gate_init": 1.0}, {"bc_reduction": "sum"}),
    "gate 1.0 + free bits 2 + warm-up": ({"gate_init": 1.0}, {"free_bits": 2.0, "kl_warmup": -1}),
    # not GROOT's self-imitation: the goal is encoded from a segment of *another episode of the same task* (meta.json's
    # task), so it can only carry what the task's episodes share (travel/random segments keep their own)
    "gate 1.0 + BC summed + goal from another episode of the task": (
        {"gate_init": 1.0}, {"bc_reduction": "sum", "goal_source": "task"}),
}


def _grad_norm(loss: torch.Tensor, params: Sequence[torch.Tensor]) -> float:
    if not loss.requires_grad:
        return 0.0
    grads = torch.autograd.grad(loss, params, retain_graph=True, allow_unused=True)
    return float(sum(float((g.float() ** 2).sum()) for g in grads if g is not None) ** 0.5)


def references(root: Path, size: int, n: int) -> tuple[list[str], list[np.ndarray], list[np.ndarray]]:
    """(task labels, reference clips (n active frames at size), the raw frames of each episode) per episode."""
    labels, refs, raw = [], [], []
    for ep in sorted(p for p in Path(root).iterdir() if p.is_dir()):
        meta = json.loads((ep / "meta.json").read_text()) if (ep / "meta.json").is_file() else {}
        if not meta.get("task"):
            continue
        frames = np.load(ep / "frames.npy", mmap_mode="r")
        actions = [json.loads(line) for line in open(ep / "actions.jsonl")]
        clip = active_frames(np.asarray(frames), actions)[:n]
        labels.append(meta["task"])
        refs.append(resize_frames(clip, size))
        raw.append(resize_frames(np.asarray(frames[:n]), size))
    return labels, refs, raw


@torch.no_grad()
def goal_metrics(model: Groot, labels: list[str], refs: list[np.ndarray], raw: list[np.ndarray]) -> dict:
    if not labels:
        return {"sep": float("nan"), "nc_acc": float("nan"), "tv": float("nan"), "mu_norm": float("nan"),
                "n_refs": 0, "n_tasks": 0}
    model.eval()
    dists = [model.goal_distribution(torch.from_numpy(r)[None]) for r in refs]
    mus = torch.cat([mu[:, 0] for mu, _ in dists])  # (E, d)
    tasks = sorted(set(labels))
    y = np.array([tasks.index(t) for t in labels])
    cent = torch.stack([mus[y == k].mean(0) for k in range(len(tasks))])
    within = float(torch.stack([(mus[i] - cent[y[i]]).norm() for i in range(len(mus))]).mean())
    per_task = {t: {"centroid_norm": float(cent[k].norm()),
                    "within": float((mus[y == k] - cent[k]).norm(dim=1).mean())} for k, t in enumerate(tasks)}
    between = float(torch.pdist(cent).mean()) if len(tasks) > 1 else 0.0
    correct = 0
    for i in range(len(mus)):  # leave-one-out nearest centroid
        c = cent.clone()
        m = (y == y[i])
        m[i] = False
        if m.sum() == 0:
            continue
        c[y[i]] = mus[torch.from_numpy(m)].mean(0)
        correct += int(int((c - mus[i]).norm(dim=1).argmin()) == y[i])
    # TV between the policy's button distributions under two tasks' goals, on the frames of one episode
    first_of = {t: labels.index(t) for t in tasks}
    frames = torch.from_numpy(raw[first_of[tasks[0]]])[None]
    T = frames.shape[1]
    x = model.embed_frames(frames)
    pb = torch.zeros(1, T, dtype=torch.long)
    pc = torch.full((1, T), 60, dtype=torch.long)
    first = torch.zeros(1, T, dtype=torch.bool)
    first[:, 0] = True
    probs = []
    for t in tasks:
        g = mus[first_of[t]][None, None]
        (lb, _), _ = model.policy(x, pb, pc, first, g, model.initial_state(1))
        probs.append(F.softmax(lb[0].float(), -1))
    tvs = [0.5 * float((probs[a] - probs[b]).abs().sum(-1).mean()) for a in range(len(tasks))
           for b in range(a + 1, len(tasks))]
    out = {"sep": between / within if within > 0 else float("nan"), "nc_acc": correct / len(mus),
           "tv": float(np.mean(tvs)) if tvs else 0.0, "per_task": per_task,
           "mu_norm": float(mus.norm(dim=1).mean()), "n_refs": len(mus), "n_tasks": len(tasks)}
    if model.config.conditioning == "video":
        out.update(posterior_noise(mus, torch.cat([ls[:, 0] for _, ls in dists]).exp(), y, cent))
    model.train()
    return out


def posterior_noise(mus: torch.Tensor, sigmas: torch.Tensor, y: np.ndarray, cent: torch.Tensor,
                    seed: int = 0) -> dict:
    """How noisy the goal is that GROOT's decoder trains on, from the posterior's mu and sigma of every reference
    (E, d): sigma's quantiles over references and goal dimensions, and the nearest-centroid task accuracy of one
    sample g = mu + sigma * eps per reference (``sampled_acc``; centroids of mu, as ``nc_acc`` uses, without
    leaving the reference out)."""
    g = mus + sigmas * torch.randn(mus.shape, generator=torch.Generator().manual_seed(seed))
    hits = int((torch.cdist(g, cent).argmin(1).numpy() == y).sum())
    q = torch.quantile(sigmas.flatten(), torch.tensor([0.1, 0.5, 0.9])).tolist()
    return {"sigma_q10": q[0], "sigma_median": q[1], "sigma_q90": q[2], "sampled_acc": hits / len(mus)}


@torch.no_grad()
def bc_gain(model: Groot, b: dict) -> float:
    """BC NLL (per step) with the goals of the batch rolled by one segment, minus with each segment's own goal."""
    model.eval()
    own = segment_loss(model, b).out
    swapped = segment_loss(model, b, goal=own["goal_mu"].roll(1, 0)).out
    model.train()
    return float(swapped["bc"] - own["bc"])


def run_setting(name: str, data: Path, steps: int, batch: int, probe_every: int, seed: int = 0,
                base: GrootConfig = TINY, log: Optional[Callable[[str], None]] = None,
                dataset: Optional[EpisodeDataset] = None,
                refs: Optional[tuple[list[str], list[np.ndarray], list[np.ndarray]]] = None) -> dict:
    cfg_over, arg_over = SETTINGS[name]
    cfg = base.replace(**cfg_over)
    arg_over = dict(arg_over)
    goal_source = arg_over.pop("goal_source", "self")
    if arg_over.get("kl_warmup") == -1:
        arg_over["kl_warmup"] = steps
    args = TrainArgs(data=str(data), out="-", steps=steps, batch_size=batch, lr=3e-3,
                     warmup=max(1, steps // 10), **arg_over)
    torch.manual_seed(seed)
    model = Groot(cfg).train()
    ds = dataset or EpisodeDataset(data, cfg.image_size, cfg.chunk)
    opt = make_optimizer(model, args)
    rng = np.random.default_rng(seed)
    gen = torch.Generator().manual_seed(seed)
    probe_idx = rng.choice(len(ds), batch, replace=False)
    probe = {k: torch.from_numpy(v) for k, v in ds.batch(probe_idx).items()}
    gain_idx = rng.choice(len(ds), min(32, len(ds)), replace=False)
    gain_batch = {k: torch.from_numpy(v) for k, v in ds.batch(gain_idx).items()}
    labels, clips, raw = refs if refs is not None else references(data, cfg.image_size, cfg.max_video_len)
    init = goal_metrics(model, labels, clips, raw)
    enc = [p for n, p in model.named_parameters() if n.startswith("posterior.")]
    seg_task = segment_tasks(ds) if goal_source == "task" else None
    seg_episode = [e for e, _ in ds.segments]

    def refs_for(idx: Union[Sequence[int], np.ndarray]) -> Optional[dict]:
        return None if seg_task is None else \
            {k: torch.from_numpy(v) for k, v in ds.batch(partners(idx, seg_task, seg_episode, rng)).items()}

    probe_ref = refs_for(probe_idx)

    curve = []
    t0 = time.perf_counter()
    for step in range(steps + 1):
        if step % probe_every == 0 or step == steps:
            out, bc, kl = loss_terms(model, probe, probe_ref, args, torch.Generator().manual_seed(1))
            w = kl_weight_at(step, args)
            row = {"step": step, "g_bc_enc": _grad_norm(bc, enc),
                   "g_kl_enc": _grad_norm(w * kl, enc), "kl": out["kl"].item(),
                   "bc": out["bc"].item(),
                   "gate": float(np.mean([abs(np.tanh(x.attn_gate.item())) for x in model.decoder.xattn]))}
            curve.append(row)
            if log:
                log(f"{name} | " + " ".join(f"{k} {v:.4g}" for k, v in row.items()))
        if step == steps:
            break
        for g in opt.param_groups:
            g["lr"] = lr_at(step, args)
        idx = rng.choice(len(ds), batch)
        b = {k: torch.from_numpy(v) for k, v in ds.batch(idx).items()}
        _, bc, kl = loss_terms(model, b, refs_for(idx), args, gen)
        loss = bc + kl_weight_at(step, args) * kl
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), args.grad_clip)
        opt.step()
    end = goal_metrics(model, labels, clips, raw)
    end["bc_gain"] = bc_gain(model, gain_batch)
    return {"setting": name, "steps": steps, "batch": batch, "seconds": round(time.perf_counter() - t0, 1),
            "curve": curve, **end, "init": init,
            "g_bc_enc_mean": float(np.mean([r["g_bc_enc"] for r in curve[1:]])) if len(curve) > 1 else 0.0,
            "g_kl_enc_mean": float(np.mean([r["g_kl_enc"] for r in curve[1:]])) if len(curve) > 1 else 0.0}


def probe_checkpoint(path: Union[str, Path], data: Path, n_segments: int = 32, seed: int = 0) -> dict:
    """The end-of-run goal metrics (sep, nc_acc, tv, bc_gain, per_task) of a saved checkpoint on ``data``."""
    from ..checkpoint import load_checkpoint

    model, ckpt = load_checkpoint(path)
    cfg = model.config
    ds = EpisodeDataset(data, cfg.image_size, cfg.chunk)
    idx = np.random.default_rng(seed).choice(len(ds), min(n_segments, len(ds)), replace=False)
    labels, clips, raw = references(data, cfg.image_size, cfg.max_video_len)
    r = goal_metrics(model, labels, clips, raw)
    r["bc_gain"] = bc_gain(model, {k: torch.from_numpy(v) for k, v in ds.batch(idx).items()})
    r["step"] = int(ckpt.get("step", 0))
    r["gate"] = float(np.mean([abs(np.tanh(x.attn_gate.item())) for x in model.decoder.xattn]))
    return r


def setting_names(spec: str) -> list[str]:
    """"all", or comma-separated indices into ``SETTINGS`` -> the settings' names."""
    return list(SETTINGS) if spec == "all" else [list(SETTINGS)[int(i)] for i in spec.split(",")]


def run_settings(data: Path, names: Sequence[str], steps: int, batch: int, probe_every: int,
                 log: Callable[[str], None]) -> Iterator[dict]:
    """``run_setting`` for each name, on one dataset and one set of references, as each finishes."""
    ds = EpisodeDataset(data, TINY.image_size, TINY.chunk)
    refs = references(data, TINY.image_size, TINY.max_video_len)
    log(f"{len(ds)} segments from {len(ds.episodes)} episodes; {len(refs[0])} references of "
        f"{len(set(refs[0]))} tasks")
    for name in names:
        yield run_setting(name, data, steps, batch, probe_every, log=log, dataset=ds, refs=refs)


def summary(r: dict) -> str:
    """One setting's result in a line."""
    return (f"{r['setting']}: g_bc_enc {r['g_bc_enc_mean']:.3g} g_kl_enc {r['g_kl_enc_mean']:.3g} "
            f"kl {r['curve'][-1]['kl']:.3g} "
            f"bc {r['curve'][-1]['bc']:.3g} sep {r['sep']:.3f} nc_acc {r['nc_acc']:.2f} tv {r['tv']:.4f} "
            f"bc_gain {r['bc_gain']:.4f}")
