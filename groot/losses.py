"""The training losses (paper eq. 3) and their options: behaviour cloning on the expert's actions and, for GROOT, the
KL of the goal posterior to its prior. The model computes outputs (``Groot.forward``); what is scored, and how, is
training's.

    terms = segment_loss(model, batch, generator, bc_reduction="mean", free_bits=0.0, goal_noise=1.0)
    loss = terms.total(bc_weight=1.0, kl_weight=0.01)

``batch``: the keys of ``groot.data.EpisodeDataset.batch`` as tensors -- frames (B, T, H, W, 3) uint8 (or x (B, T, d),
a frozen backbone's cached embeddings: groot/features.py); prev_button,
prev_camera, button, camera (B, T) joint indices; first, mask (B, T) bool -- and, for STEVE-1(visual), goal_frames
(B, K, H, W, 3) and goal_mask (B, K) from ``EpisodeDataset.goal_batch``.

The goal training feeds the decoder, by the model's conditioning:
  video ........ GROOT's self-imitation: g ~ q(g | s_0:T) of the segment itself (of ``goal_from``, a segment of
                 another episode, if given), and KL(q || p(g | s_0:tau)) with the prior on a prefix of it
  none ......... VPT(bc): no goal, plain BC
  last_frames .. STEVE-1(visual): g = the goal encoder's mean on the hindsight-relabelled goal frames, no KL
"""
from __future__ import annotations

from typing import NamedTuple, Optional

import torch
from torch.nn import functional as F

from .model import Groot

BC_REDUCTIONS = ("mean", "sum", "segment")


def gaussian_kl(mu_q: torch.Tensor, log_sigma_q: torch.Tensor, mu_p: torch.Tensor,
                log_sigma_p: torch.Tensor) -> torch.Tensor:
    """KL(N(mu_q, sigma_q) || N(mu_p, sigma_p)) summed over the last dim. (..., d) -> (...)."""
    var_q, var_p = torch.exp(2 * log_sigma_q), torch.exp(2 * log_sigma_p)
    kl = log_sigma_p - log_sigma_q + (var_q + (mu_q - mu_p) ** 2) / (2 * var_p) - 0.5
    return kl.sum(-1)


def sample_goal(mu: torch.Tensor, log_sigma: torch.Tensor, noise: float = 1.0,
                generator: Optional[torch.Generator] = None) -> torch.Tensor:
    """The reparameterised training goal mu + noise * sigma * eps (noise 1: the paper's sample; 0: the posterior
    mean, the goal inference uses). (..., d) -> (..., d)."""
    eps = torch.randn(mu.shape, generator=generator, device=mu.device, dtype=mu.dtype)
    return mu + noise * torch.exp(log_sigma) * eps


def bc_term(nll_steps: torch.Tensor, mask: torch.Tensor, reduction: str) -> torch.Tensor:
    """The BC term from per-step NLL (B, T) (0 where ``mask`` is False). "mean": over all valid steps (the paper's
    per-step NLL); "sum": summed over each segment's steps, averaged over segments (MineStudio's; a long episode
    then counts more than a short one); "segment": each segment's mean times T, so every segment counts the same
    (the shared start's short tool episodes as much as a long walk) with the KL as weak relative to BC as "sum"
    gives a full segment."""
    m = mask.float()
    if reduction == "mean":
        return nll_steps.sum() / m.sum().clamp(min=1)
    if reduction == "sum":
        return nll_steps.sum() / nll_steps.shape[0]
    return (nll_steps.sum(1) / m.sum(1).clamp(min=1)).mean() * nll_steps.shape[1]


def step_nll(button_logits: torch.Tensor, camera_logits: torch.Tensor, button: torch.Tensor, camera: torch.Tensor,
             mask: torch.Tensor, camera_on: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-step NLL of the expert's button and camera, (B, T) each, 0 where ``mask`` is False. The camera counts
    only where the target button has camera-meta on (``camera_on`` (8641,) bool, VPT's hierarchy: otherwise the
    environment ignores the camera)."""
    lp_b = F.log_softmax(button_logits.float(), -1).gather(-1, button[..., None])[..., 0]  # (B, T)
    lp_c = F.log_softmax(camera_logits.float(), -1).gather(-1, camera[..., None])[..., 0]  # (B, T)
    cam_on = camera_on[button] & mask
    return -lp_b * mask.float(), -lp_c * cam_on.float()


def embedded(model: Groot, batch: dict, prefix: str = "") -> torch.Tensor:
    """The state embeddings (B, T, d) of a batch's frames: ``x`` when it carries a frozen backbone's cached ones
    (groot/features.py), else ``model.embed_frames`` of ``frames`` (``prefix`` "goal_": of the goal frames)."""
    if f"{prefix}x" in batch:
        return batch[f"{prefix}x"].float()
    return model.embed_frames(batch[f"{prefix}frames"])


def video_goal(model: Groot, x: torch.Tensor, mask: torch.Tensor, generator: Optional[torch.Generator],
               noise: float, sample: bool) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """GROOT's training goal from frame embeddings x (B, T, d): -> (goal (B, N, d), mu of q (B, N, d), KL per slot
    (N,), the batch mean). ``sample``: the reparameterised sample (``sample_goal``), else mu. The prior sees a prefix
    s_0:tau, tau ~ U{1..length} per sequence: an unbiased estimate of the paper's mean over tau."""
    B, T = mask.shape
    mu_q, log_sigma_q = model.encode(x, mask)
    goal = sample_goal(mu_q, log_sigma_q, noise, generator) if sample else mu_q
    length = mask.sum(1)  # (B,)
    u = torch.rand(B, generator=generator, device=x.device)
    tau = 1 + (u * length).long().clamp(max=T - 1)  # (B,) in [1, length]
    prefix = mask & (torch.arange(T, device=x.device)[None, :] < tau[:, None])
    mu_p, log_sigma_p = model.encode(x, prefix, prior=True)
    kl_slots = gaussian_kl(mu_q.float(), log_sigma_q.float(), mu_p.float(), log_sigma_p.float()).mean(0)  # (N,)
    return goal, mu_q, kl_slots


class SegmentLoss(NamedTuple):
    """``out``: button_logits, camera_logits; bc (the unweighted per-step mean NLL, comparable across recipes),
    bc_button, bc_camera; nll_steps (B, T) (the per-step NLL the loss reduces, times ``step_weight``), bc_loss (its
    per-step mean); GROOT also kl (the raw KL, nats) and, for a goal of the segment itself, goal_mu (B, N, d).
    ``bc``: the BC term as the loss counts it (``bc_reduction``); ``kl``: the KL the loss counts (free bits
    applied), None without a KL term (the twins, or a goal given)."""

    out: dict
    bc: torch.Tensor
    kl: Optional[torch.Tensor]

    def total(self, bc_weight: float = 1.0, kl_weight: float = 0.01) -> torch.Tensor:
        """bc_weight * BC + kl_weight * KL (the paper's lambda_BC = 1, lambda_KL = 0.01)."""
        loss = bc_weight * self.bc
        return loss if self.kl is None else loss + kl_weight * self.kl


def segment_loss(model: Groot, batch: dict, generator: Optional[torch.Generator] = None, *,
                 goal: Optional[torch.Tensor] = None, goal_from: Optional[dict] = None, bc_reduction: str = "mean",
                 free_bits: float = 0.0, goal_noise: float = 1.0,
                 step_weight: Optional[torch.Tensor] = None) -> SegmentLoss:
    """Self-imitation on a batch of segments (paper eq. 3): the goal by the model's conditioning (module docstring),
    then the NLL of the expert's actions under pi(a_t | s_0:t, a_<t, g).

    goal (B, N, d): use it, no encoder, no KL. goal_from: a batch whose segments GROOT's goals (and KL) come from,
    always sampled. Otherwise GROOT's goal is sampled in train mode and mu in eval mode.
    bc_reduction: ``bc_term``'s "mean" | "sum" | "segment". free_bits: nats per goal slot below which the KL is not
    penalised (Kingma et al. 2016: max(free_bits, batch-mean KL of the slot)). goal_noise: the sample is mu +
    goal_noise * sigma * eps (1: the paper's; 0: the posterior mean, as at inference); the KL does not depend on it.
    step_weight (B, T): how much each step's NLL counts in the loss (None: 1 each).
    """
    if bc_reduction not in BC_REDUCTIONS:
        raise ValueError(f"bc_reduction {bc_reduction!r}: use one of {', '.join(BC_REDUCTIONS)}")
    conditioning = model.config.conditioning
    mask = batch["mask"]
    out: dict = {}
    kl_slots = None
    if goal_from is not None:  # another segment's goal: encoded before this segment's frames, as it always was
        goal, _, kl_slots = video_goal(model, embedded(model, goal_from), goal_from["mask"], generator,
                                       goal_noise, sample=True)
    x = embedded(model, batch)  # (B, T, d)
    if conditioning == "none":
        if goal is not None or "goal_frames" in batch:
            raise ValueError("an unconditioned policy (conditioning 'none') takes no goal")
    elif goal is None and conditioning == "last_frames":
        if "goal_frames" not in batch and "goal_x" not in batch:
            raise ValueError("a 'last_frames' model trains on goal_frames (hindsight-relabelled goals)")
        goal = model.encode(embedded(model, batch, "goal_"), batch.get("goal_mask"))[0]  # the encoder's mean
    elif goal is None:
        goal, out["goal_mu"], kl_slots = video_goal(model, x, mask, generator, goal_noise, sample=model.training)
    B = x.shape[0]
    logits, _ = model.policy(x, batch["prev_button"], batch["prev_camera"], batch["first"], goal,
                             model.initial_state(B, x.device))
    out["button_logits"], out["camera_logits"] = logits
    step_b, step_c = step_nll(*logits, batch["button"], batch["camera"], mask, model.prev_action.camera_on)
    n = mask.float().sum().clamp(min=1)
    nll_b, nll_c = step_b.sum() / n, step_c.sum() / n
    out["bc"] = nll_b + nll_c
    out["bc_button"], out["bc_camera"] = nll_b.detach(), nll_c.detach()
    out["nll_steps"] = step_b + step_c if step_weight is None else (step_b + step_c) * step_weight.float()
    out["bc_loss"] = bc_term(out["nll_steps"], mask, "mean")
    kl = None
    if kl_slots is not None:
        out["kl"] = kl_slots.sum()
        kl = kl_slots.clamp(min=free_bits).sum() if free_bits > 0 else out["kl"]
    return SegmentLoss(out, bc_term(out["nll_steps"], mask, bc_reduction), kl)
