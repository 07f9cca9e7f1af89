"""The GROOT model (Cai et al., "GROOT: Learning to Follow Instructions by Watching Gameplay Videos"), one file.

Bottom-up:
  Attention, Block ............ pre-LN multi-head attention / minGPT block (optionally non-causal, masked)
  SpatialPool ................. [sp] token + the backbone's h*w cells through a shallow transformer -> one token
  VideoEncoder ................ non-causal transformer over frame tokens + N summary tokens -> (mu, log sigma)
                                (used twice: posterior q(g | s_0:T) and prior p(g | s_0:tau), same architecture)
  GatedCrossAttentionDense .... Flamingo's gated xattn-dense layer, tanh gates initialised at config.gate_init
  TransformerXLBlock .......... VPT-style recurrent block: clipped-causal attention over a memory of past K/V
  PolicyDecoder ............... M x (gated xattn -> Transformer-XL block), VPT recurrent interface
  PrevActionEmbedding, ActionHeads
  Groot ....................... the whole agent: frames -> goal -> action logits, forward returns (output, loss);
                                config.conditioning picks the agent: "video" GROOT, "none" VPT(bc) (no encoder,
                                no cross-attention), "last_frames" STEVE-1(visual) (goal = the last 16 frames)

Paper vs released code (CraftJarvis/GROOT, configs/policy/groot_eff_1x.yaml); docs/groot.md lists every departure:
  * gates: the paper inserts Flamingo *gated* cross-attention dense layers (tanh gates starting at 0); the released
    code has ungated cross-attention. Here: gated, with the gates' initial value a config field (``gate_init``,
    default 0 = the paper; at 0 the BC loss sends no gradient into the goal encoder, see config.py).
  * spatial pooling: the paper's policy "reuses the visual embeddings extracted by the video encoder"
    (x^(0) = x), i.e. pooling is goal-independent and shared; the released code conditions pooling on the goal.
    Here: one goal-independent [sp] pooling shared by the encoders and the policy.
  * prior: the paper's KL is a sum over tau of KL(q(g|s_0:T) || p(g|s_0:tau)); we estimate its mean with one
    tau drawn uniformly per sequence (the released code draws tau in [T/2, T] only, and groot_eff_1x.yaml turns the
    prior off: enable_aux_encoder False).
  * heads: NOT the released ones. Released: relu -> LayerNorm -> Linear (no bias, fan-in init) -> relu (VPT's
    FanInInitReLULayer with layer_norm) -> final LayerNorm -> pi head Linear (std 0.01) / temperature. Here:
    relu -> Linear (bias) -> LayerNorm -> Linear (std 0.01) / temperature: no LayerNorm before the last layer and no
    relu after it (kept so that saved checkpoints stay loadable). The temperature division is the released one.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional, Union

import torch
from torch import nn
from torch.nn import functional as F

from . import actions as A
from .backbone import build_backbone, feature_grid
from .config import GrootConfig


# ============================================================================================ building blocks
class Attention(nn.Module):
    """Multi-head attention; queries from ``x``, keys/values from ``context`` (= x for self-attention)."""

    def __init__(self, d: int, n_heads: int):
        super().__init__()
        self.n_heads = n_heads
        self.q = nn.Linear(d, d)
        self.kv = nn.Linear(d, 2 * d)
        self.proj = nn.Linear(d, d)

    def forward(self, x: torch.Tensor, context: Optional[torch.Tensor] = None,
                attn_mask: Optional[torch.Tensor] = None) -> torch.Tensor:
        # x (B, T, C), context (B, S, C), attn_mask broadcastable to (B, H, T, S): bool (True = attend) or additive
        context = x if context is None else context
        B, T, C = x.shape
        S = context.shape[1]
        H = self.n_heads
        if S == 1 and attn_mask is None:  # one key (N = 1 goal slot): softmax = 1, the output is its value
            v = F.linear(context, self.kv.weight[C:], self.kv.bias[C:])  # (B, 1, C)
            return self.proj(v).expand(B, T, C)
        q = self.q(x).view(B, T, H, C // H).transpose(1, 2)  # (B, H, T, hd)
        k, v = self.kv(context).view(B, S, 2, H, C // H).permute(2, 0, 3, 1, 4)  # 2 x (B, H, S, hd)
        y = F.scaled_dot_product_attention(q, k, v, attn_mask=attn_mask)  # (B, H, T, hd)
        return self.proj(y.transpose(1, 2).reshape(B, T, C))


class MLP(nn.Module):
    def __init__(self, d: int, ratio: int):
        super().__init__()
        self.fc = nn.Linear(d, ratio * d)
        self.proj = nn.Linear(ratio * d, d)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.proj(F.gelu(self.fc(x)))


class Block(nn.Module):
    """minGPT block without the causal mask: x + attn(ln(x)), then x + mlp(ln(x)).

    With ``context`` only the query tokens ``x`` are updated while attending over ``context`` (used by the last
    spatial-pooling layer, whose other outputs nobody reads).
    """

    def __init__(self, d: int, n_heads: int, mlp_ratio: int):
        super().__init__()
        self.ln_1 = nn.LayerNorm(d)
        self.attn = Attention(d, n_heads)
        self.ln_2 = nn.LayerNorm(d)
        self.mlp = MLP(d, mlp_ratio)

    def forward(self, x: torch.Tensor, context: Optional[torch.Tensor] = None,
                attn_mask: Optional[torch.Tensor] = None) -> torch.Tensor:
        h = self.ln_1(x)
        x = x + self.attn(h, None if context is None else self.ln_1(context), attn_mask)
        return x + self.mlp(self.ln_2(x))


# ============================================================================================ video encoder
class SpatialPool(nn.Module):
    """Feature map (N, C_b, h, w) -> (N, d): project cells to d, prepend a learnable [sp] token, run a shallow
    transformer and read the [sp] output (the paper: "to adaptively enhance the important visual information")."""

    def __init__(self, c_in: int, n_cells: int, config: GrootConfig):
        super().__init__()
        d = config.d_model
        self.proj = nn.Linear(c_in, d)  # the released code's 1x1 conv to hidsize
        self.pos = nn.Parameter(torch.zeros(1, n_cells, d))
        self.sp = nn.Parameter(torch.zeros(1, 1, d))
        self.blocks = nn.ModuleList(Block(d, config.n_heads, config.mlp_ratio) for _ in range(config.n_pool_layers))
        self.ln_f = nn.LayerNorm(d)
        nn.init.normal_(self.pos, std=0.02)
        nn.init.normal_(self.sp, std=0.02)

    def forward(self, fmap: torch.Tensor) -> torch.Tensor:  # (N, C_b, h, w)
        cells = self.proj(fmap.flatten(2).transpose(1, 2)) + self.pos  # (N, h*w, d)
        x = torch.cat([self.sp.expand(len(cells), -1, -1), cells], dim=1)  # (N, 1 + h*w, d)
        for block in self.blocks[:-1]:
            x = block(x)
        sp = self.blocks[-1](x[:, :1], context=x)  # (N, 1, d): the last layer only needs [sp]
        return self.ln_f(sp[:, 0])  # (N, d)


class VideoEncoder(nn.Module):
    """Non-causal transformer over [x_1:T, c_1:N] -> Gaussian goal (mu, log sigma), each (B, N, d)."""

    def __init__(self, config: GrootConfig):
        super().__init__()
        d = config.d_model
        self.n_slots = config.n_slots
        self.pos = nn.Parameter(torch.zeros(1, config.max_video_len, d))
        self.slots = nn.Parameter(torch.zeros(1, config.n_slots, d))  # summary tokens c_1:N
        self.blocks = nn.ModuleList(Block(d, config.n_heads, config.mlp_ratio) for _ in range(config.n_encoder_layers))
        self.ln_f = nn.LayerNorm(d)
        self.mu = nn.Linear(d, d)
        self.log_sigma = nn.Linear(d, d)
        nn.init.normal_(self.pos, std=0.02)
        nn.init.normal_(self.slots, std=0.02)

    def forward(self, x: torch.Tensor, mask: Optional[torch.Tensor] = None) -> tuple[torch.Tensor, torch.Tensor]:
        # x (B, T, d) frame embeddings; mask (B, T) bool, True = a real frame (padding / beyond-prefix = False)
        B, T, _ = x.shape
        if T > self.pos.shape[1]:
            raise ValueError(f"video of {T} frames is longer than max_video_len {self.pos.shape[1]}")
        h = torch.cat([x + self.pos[:, :T], self.slots.expand(B, -1, -1)], dim=1)  # (B, T + N, d)
        attn_mask = None
        if mask is not None:
            keys = torch.cat([mask, mask.new_ones(B, self.n_slots)], dim=1)  # (B, T + N)
            attn_mask = keys[:, None, None, :]  # (B, 1, 1, T + N): nobody attends to padding
        for block in self.blocks:
            h = block(h, attn_mask=attn_mask)
        c = self.ln_f(h[:, T:])  # (B, N, d) the summary outputs c_hat
        return self.mu(c), self.log_sigma(c).clamp(-8.0, 4.0)


def gaussian_kl(mu_q: torch.Tensor, log_sigma_q: torch.Tensor, mu_p: torch.Tensor,
                log_sigma_p: torch.Tensor) -> torch.Tensor:
    """KL(N(mu_q, sigma_q) || N(mu_p, sigma_p)) summed over the last dim. (..., d) -> (...)."""
    var_q, var_p = torch.exp(2 * log_sigma_q), torch.exp(2 * log_sigma_p)
    kl = log_sigma_p - log_sigma_q + (var_q + (mu_q - mu_p) ** 2) / (2 * var_p) - 0.5
    return kl.sum(-1)


BC_REDUCTIONS = ("mean", "sum", "segment")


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


def sample_goal(mu: torch.Tensor, log_sigma: torch.Tensor, noise: float = 1.0,
                generator: Optional[torch.Generator] = None) -> torch.Tensor:
    """The reparameterised training goal mu + noise * sigma * eps (noise 1: the paper's sample; 0: the posterior
    mean, the goal inference uses). (..., d) -> (..., d)."""
    eps = torch.randn(mu.shape, generator=generator, device=mu.device, dtype=mu.dtype)
    return mu + noise * torch.exp(log_sigma) * eps


# ============================================================================================ policy decoder
class GatedCrossAttentionDense(nn.Module):
    """Flamingo (Alayrac et al. 2022): x += tanh(a) * xattn(ln(x), goal); x += tanh(b) * ffw(ln(x)). Flamingo starts
    a = b = 0 (the layer is the identity and the policy unconditioned); here a = b = ``gate_init``."""

    def __init__(self, d: int, n_heads: int, mlp_ratio: int, gate_init: float = 0.0):
        super().__init__()
        self.ln_1 = nn.LayerNorm(d)
        self.ln_goal = nn.LayerNorm(d)  # pre-LN on the keys/values too (Flamingo's media tokens leave a LayerNorm)
        self.xattn = Attention(d, n_heads)
        self.ln_2 = nn.LayerNorm(d)
        self.ffw = MLP(d, mlp_ratio)
        self.attn_gate = nn.Parameter(torch.full((), float(gate_init)))
        self.ffw_gate = nn.Parameter(torch.full((), float(gate_init)))

    def forward(self, x: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:  # x (B, T, d), goal (B, N, d) keys/values
        x = x + torch.tanh(self.attn_gate) * self.xattn(self.ln_1(x), self.ln_goal(goal))
        return x + torch.tanh(self.ffw_gate) * self.ffw(self.ln_2(x))


class XLState(NamedTuple):
    """One Transformer-XL layer's memory: keys/values of the last M steps, held in slots [end - M, end) of a
    buffer with spare capacity so that a one-step call appends in place instead of copying the whole memory
    (with a fresh copy every step, copying the cache costs more than attending over it).

    A state may be advanced once: pass the returned state to the next call. To branch, ``clone_state`` it.
    """

    k: torch.Tensor      # (B, H, C, hd) key buffer, C >= M
    v: torch.Tensor      # (B, H, C, hd) value buffer
    valid: torch.Tensor  # (B, C) bool: False for empty slots and for steps of an earlier episode
    end: int             # memory = slots [end - M, end)


def clone_state(state: list[XLState]) -> list[XLState]:
    return [XLState(s.k.clone(), s.v.clone(), s.valid.clone(), s.end) for s in state]


class TransformerXLBlock(nn.Module):
    """VPT's recurrent transformer block: clipped-causal self-attention over [memory, x] with a learned relative
    position bias, then an MLP. Query at step i sees steps i-M .. i of its own episode, nothing else.

    Recurrent interface (VPT): ``initial_state(batch)``; ``forward(x, first, state) -> (y, state)``; ``first``
    (B, T) bool marks episode starts and cuts the memory there. Calling it on T steps at once or on one step at a
    time with the returned state gives the same outputs.
    """

    def __init__(self, d: int, n_heads: int, mlp_ratio: int, memory: int):
        super().__init__()
        self.n_heads, self.memory = n_heads, memory
        self.ln_1 = nn.LayerNorm(d)
        self.qkv = nn.Linear(d, 3 * d)
        self.proj = nn.Linear(d, d)
        self.rel_bias = nn.Parameter(torch.zeros(n_heads, memory + 1))  # bias by distance 0..M, per head
        self.ln_2 = nn.LayerNorm(d)
        self.mlp = MLP(d, mlp_ratio)

    def initial_state(self, batch: int, device: Union[str, torch.device, None] = None,
                      dtype: torch.dtype = torch.float32) -> XLState:
        hd = self.proj.in_features // self.n_heads
        z = torch.zeros(batch, self.n_heads, self.memory, hd, device=device, dtype=dtype)
        return XLState(z, z.clone(), torch.zeros(batch, self.memory, dtype=torch.bool, device=device), self.memory)

    def _append(self, state: XLState, k: torch.Tensor, v: torch.Tensor) -> tuple[XLState, int]:
        """Buffers holding [memory, new steps] and the index where the new steps start."""
        M, T, end = self.memory, k.shape[2], state.end
        if torch.is_grad_enabled() or end + T > state.k.shape[2] or state.k.dtype != k.dtype:
            cap = M + T if torch.is_grad_enabled() else max(2 * M, M + T) + T
            B, H, _, hd = k.shape
            kb, vb = k.new_empty(B, H, cap, hd), v.new_empty(B, H, cap, hd)
            valid = state.valid.new_zeros(B, cap)
            kb[:, :, :M], vb[:, :, :M] = state.k[:, :, end - M:end], state.v[:, :, end - M:end]
            valid[:, :M] = state.valid[:, end - M:end]
            state, end = XLState(kb, vb, valid, M), M
        state.k[:, :, end:end + T] = k
        state.v[:, :, end:end + T] = v
        state.valid[:, end:end + T] = True
        return state, end

    def forward(self, x: torch.Tensor, first: torch.Tensor, state: XLState) -> tuple[torch.Tensor, XLState]:
        # x (B, T, C), first (B, T) bool
        B, T, C = x.shape
        H, M = self.n_heads, self.memory
        q, k, v = self.qkv(self.ln_1(x)).view(B, T, 3, H, C // H).permute(2, 0, 3, 1, 4)  # 3 x (B, H, T, hd)
        buf, end = self._append(state, k, v)
        keys, values = buf.k[:, :, end - M:end + T], buf.v[:, :, end - M:end + T]  # (B, H, M + T, hd)
        seg_q = torch.cumsum(first.long(), dim=1)  # (B, T) episode number within this call
        seg_k = torch.cat([seg_q.new_zeros(B, M), seg_q], dim=1)  # (B, M + T); memory belongs to episode 0
        valid_k = buf.valid[:, end - M:end + T]  # (B, M + T)
        dist = M + torch.arange(T, device=x.device)[:, None] - torch.arange(M + T, device=x.device)[None, :]  # (T, M+T)
        in_window = (dist >= 0) & (dist <= M)
        allowed = in_window & valid_k[:, None, :] & (seg_k[:, None, :] == seg_q[:, :, None])  # (B, T, M + T)
        bias = self.rel_bias[:, dist.clamp(0, M)].to(q.dtype)  # (H, T, M + T)
        attn_mask = bias.unsqueeze(0).masked_fill(~allowed.unsqueeze(1), float("-inf"))  # (B, H, T, M + T)
        y = F.scaled_dot_product_attention(q, keys, values, attn_mask=attn_mask)  # (B, H, T, hd)
        x = x + self.proj(y.transpose(1, 2).reshape(B, T, C))
        x = x + self.mlp(self.ln_2(x))
        # the next memory: the last M steps, minus those of an episode that ended inside this call
        keep = valid_k[:, T:] & (seg_k[:, T:] == seg_q[:, -1:])  # (B, M)
        valid = buf.valid.clone() if torch.is_grad_enabled() else buf.valid
        valid[:, end + T - M:end + T] = keep
        if torch.is_grad_enabled():
            return x, XLState(buf.k.detach(), buf.v.detach(), valid, end + T)
        return x, XLState(buf.k, buf.v, valid, end + T)


class PolicyDecoder(nn.Module):
    """M blocks, each = GatedCrossAttentionDense(kv = goal) then TransformerXLBlock. ``goal=None`` skips the
    cross-attention (the unconditioned policy; with zero gates the two are exactly equal). With
    ``conditioning="none"`` (VPT(bc)) there are no cross-attention layers at all: ``xattn`` is None."""

    def __init__(self, config: GrootConfig):
        super().__init__()
        d = config.d_model
        self.xattn = None if config.conditioning == "none" else nn.ModuleList(
            GatedCrossAttentionDense(d, config.n_heads, config.mlp_ratio, config.gate_init)
            for _ in range(config.n_decoder_layers))
        self.xl = nn.ModuleList(
            TransformerXLBlock(d, config.n_heads, config.mlp_ratio, config.memory) for _ in range(config.n_decoder_layers))

    def initial_state(self, batch: int, device: Union[str, torch.device, None] = None) -> list[XLState]:
        return [block.initial_state(batch, device) for block in self.xl]

    def forward(self, x: torch.Tensor, first: torch.Tensor, state: list[XLState],
                goal: Optional[torch.Tensor]) -> tuple[torch.Tensor, list[XLState]]:
        # x (B, T, d), first (B, T) bool, goal (B, N, d) or None
        if goal is not None and self.xattn is None:
            raise ValueError("an unconditioned policy (conditioning 'none') takes no goal")
        new_state = []
        for i, (xl, s) in enumerate(zip(self.xl, state)):
            if goal is not None:
                x = self.xattn[i](x, goal)
            x, s = xl(x, first, s)
            new_state.append(s)
        return x, new_state


class PrevActionEmbedding(nn.Module):
    """The previous action, added to the state embedding (the paper: "very useful" when training from scratch).
    As in the released code: an Embedding(2, e) per factored key and a Linear(2, e) on camera degrees,
    concatenated and projected to d. Reads joint indices and factors them with VPT's tables."""

    def __init__(self, config: GrootConfig):
        super().__init__()
        e, n_keys = config.action_embed_dim, len(A.BUTTONS_ALL)
        self.keys = nn.Parameter(torch.randn(n_keys, 2, e) * 0.02)
        self.camera = nn.Linear(2, e)
        self.proj = nn.Linear((n_keys + 1) * e, config.d_model)
        self.register_buffer("button_bits", torch.from_numpy(A.BUTTON_FACTORED.astype("int64")), persistent=False)
        self.register_buffer("camera_on", torch.from_numpy(A.BUTTON_CAMERA_ON), persistent=False)
        self.register_buffer("camera_deg", torch.from_numpy(A.CAMERA_INDEX_DEGREES).float(), persistent=False)

    def forward(self, button: torch.Tensor, camera: torch.Tensor) -> torch.Tensor:  # (B, T) joint indices -> (B, T, d)
        bits = self.button_bits[button]  # (B, T, 20)
        key_emb = self.keys[torch.arange(bits.shape[-1], device=bits.device), bits]  # (B, T, 20, e)
        camera = torch.where(self.camera_on[button], camera, torch.full_like(camera, A.NULL_CAMERA))
        cam_emb = self.camera(self.camera_deg[camera] / A.CAMERA_MAXVAL)  # (B, T, e)
        return self.proj(torch.cat([key_emb.flatten(-2), cam_emb], dim=-1))


class ActionHeads(nn.Module):
    """relu -> linear -> layer norm, then 8641 button / 121 camera logits divided by the temperature (as the
    released pi head, in training and sampling alike). The released lastlayer also has a LayerNorm before its
    linear and a relu after it (VPT's FanInInitReLULayer); these heads do not (see the module docstring)."""

    def __init__(self, d: int, temperature: float = 1.0):
        super().__init__()
        self.temperature = float(temperature)
        self.last = nn.Linear(d, d)
        self.ln = nn.LayerNorm(d)
        self.button = nn.Linear(d, A.N_BUTTONS)
        self.camera = nn.Linear(d, A.N_CAMERA)
        for head in (self.button, self.camera):  # near-uniform initial policy, as VPT's pi head (std 0.01)
            nn.init.normal_(head.weight, std=0.01)
            nn.init.zeros_(head.bias)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:  # (B, T, d) -> (B, T, 8641), (B, T, 121)
        h = self.ln(self.last(F.relu(x)))
        if self.temperature == 1.0:
            return self.button(h), self.camera(h)
        return self.button(h) / self.temperature, self.camera(h) / self.temperature


# ============================================================================================ the agent
class Groot(nn.Module):
    def __init__(self, config: GrootConfig):
        super().__init__()
        self.config = config
        self.backbone = build_backbone(config)
        side = feature_grid(config)
        self.pool = SpatialPool(self.backbone.out_channels, side * side, config)
        # video: q(g | s_0:T); last_frames: the goal encoder (its mean, of the last goal_frames frames); none: absent
        self.posterior = None if config.conditioning == "none" else VideoEncoder(config)
        # p(g | s_0:tau), same architecture, only for GROOT's KL term
        self.prior = VideoEncoder(config) if config.conditioning == "video" else None
        self.prev_action = PrevActionEmbedding(config)
        self.decoder = PolicyDecoder(config)
        self.ln_f = nn.LayerNorm(config.d_model)
        self.heads = ActionHeads(config.d_model, config.temperature)
        self._init_weights()

    def _init_weights(self) -> None:
        n_res = 2 * (self.config.n_decoder_layers + self.config.n_encoder_layers)
        for name, m in self.named_modules():
            if isinstance(m, nn.Linear) and not name.startswith("heads.") and "backbone" not in name:
                nn.init.normal_(m.weight, std=0.02)
                if name.endswith(".proj") and ("attn" in name or "mlp" in name or "ffw" in name or ".xl." in name):
                    nn.init.normal_(m.weight, std=0.02 / math.sqrt(n_res))  # nanoGPT's residual scaling
                nn.init.zeros_(m.bias)
        if self.config.conditioning == "video":
            nn.init.constant_(self.posterior.log_sigma.bias, math.log(self.config.posterior_sigma_init))

    def num_params(self, include_prior: bool = True) -> int:
        n = sum(p.numel() for p in self.parameters())
        if include_prior or self.prior is None:
            return n
        return n - sum(p.numel() for p in self.prior.parameters())

    # ---------------------------------------------------------------- pieces
    def embed_frames(self, frames: torch.Tensor) -> torch.Tensor:
        """frames (B, T, H, W, 3) uint8 (or float in [0, 1]) -> state embeddings x (B, T, d)."""
        B, T, H, W, _ = frames.shape
        size = self.config.image_size
        if (H, W) != (size, size):
            raise ValueError(f"frames are {H}x{W}, this model takes {size}x{size} (resize with groot.frames.resize_frames)")
        img = frames.reshape(B * T, H, W, 3).permute(0, 3, 1, 2)
        img = img.float() / 255.0 if img.dtype == torch.uint8 else img.float()
        return self.pool(self.backbone(img)).view(B, T, -1)

    def encode(self, x: torch.Tensor, mask: Optional[torch.Tensor] = None,
               prior: bool = False) -> tuple[torch.Tensor, torch.Tensor]:
        """Frame embeddings (B, T, d) -> (mu, log_sigma), each (B, N, d), from the posterior (or the prior)."""
        encoder = self.prior if prior else self.posterior
        if encoder is None:
            raise ValueError(f"a {self.config.conditioning!r}-conditioned model has no "
                             f"{'prior' if prior else 'goal'} encoder")
        return encoder(x, mask)

    def goal_window(self, frames: torch.Tensor) -> torch.Tensor:
        """The frames of a reference (B, T, ...) that make its goal: the first max_video_len (GROOT) or the last
        goal_frames (STEVE-1(visual): the end of the reference is the state to reach)."""
        if self.config.conditioning == "last_frames":
            return frames[:, -self.config.goal_frames:]
        return frames[:, : self.config.max_video_len]

    def embed_goal(self, frames: torch.Tensor, mask: Optional[torch.Tensor] = None) -> torch.Tensor:
        """STEVE-1(visual)'s goal: goal frames (B, K, H, W, 3) -> the goal encoder's mean (B, N, d), no sampling."""
        mu, _ = self.encode(self.embed_frames(frames), mask)
        return mu

    @torch.no_grad()
    def encode_video(self, frames: torch.Tensor) -> torch.Tensor:
        """Reference video(s) (B, T, H, W, 3) -> goal embeddings (B, N, d) = mu of q (the paper: mean at inference).
        Only ``goal_window`` is used (GROOT: the first 128 frames; STEVE-1(visual): the last 16). The frames should
        be those training would keep (idle ones dropped: ``groot.frames.active_frames``); ``GrootAgent`` does that
        before it calls this."""
        return self.goal_distribution(frames)[0]

    @torch.no_grad()
    def goal_distribution(self, frames: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``encode_video`` with the posterior's log sigma too: (mu, log_sigma), each (B, N, d)."""
        frames = self.goal_window(frames)
        # embed a few frames at a time: 128 frames of EfficientNet-B0 activations at 224 at once take gigabytes
        x = torch.cat([self.embed_frames(frames[:, i:i + 16]) for i in range(0, frames.shape[1], 16)], dim=1)
        return self.encode(x)

    def initial_state(self, batch: int, device: Union[str, torch.device, None] = None) -> list[XLState]:
        return self.decoder.initial_state(batch, device)

    def policy(self, x: torch.Tensor, prev_button: torch.Tensor, prev_camera: torch.Tensor, first: torch.Tensor,
               goal: Optional[torch.Tensor],
               state: list[XLState]) -> tuple[tuple[torch.Tensor, torch.Tensor], list[XLState]]:
        """One recurrent call of the goal-conditioned policy.

        x (B, T, d) state embeddings, prev_button / prev_camera (B, T) joint indices of a_{t-1}, first (B, T) bool,
        goal (B, N, d) or None, state from ``initial_state``. Returns ((button (B,T,8641), camera (B,T,121)), state).
        """
        h = x + self.prev_action(prev_button, prev_camera)  # (B, T, d)
        h, state = self.decoder(h, first, state, goal)
        return self.heads(self.ln_f(h)), state

    # ---------------------------------------------------------------- training forward
    def forward(self, frames: torch.Tensor, prev_button: torch.Tensor, prev_camera: torch.Tensor, first: torch.Tensor,
                button: Optional[torch.Tensor] = None, camera: Optional[torch.Tensor] = None,
                mask: Optional[torch.Tensor] = None, goal: Optional[torch.Tensor] = None,
                state: Optional[list[XLState]] = None, bc_weight: float = 1.0, kl_weight: float = 0.01,
                generator: Optional[torch.Generator] = None, bc_reduction: str = "mean",
                free_bits: float = 0.0, goal_frames: Optional[torch.Tensor] = None,
                goal_mask: Optional[torch.Tensor] = None, goal_noise: float = 1.0,
                step_weight: Optional[torch.Tensor] = None) -> tuple[dict, Optional[torch.Tensor]]:
        """Self-imitation on a segment (paper eq. 3): g ~ q(g | s_0:T) (reparameterised while training, mu in
        eval), pi(a_t | s_0:t, a_<t, g), loss = bc_weight * mean NLL + kl_weight * KL(q || p(g | s_0:tau)).

        frames (B, T, H, W, 3); prev_button, prev_camera, first (B, T); button, camera (B, T) targets (optional);
        mask (B, T) bool valid steps. ``goal`` given: skip the encoders (no KL). Returns (output dict, loss or None).

        The twins (``config.conditioning``): "none" (VPT(bc)) = plain BC, no goal, no KL; "last_frames"
        (STEVE-1(visual)) = BC with goal = ``embed_goal(goal_frames, goal_mask)`` (B, K, H, W, 3), the frames of the
        hindsight-relabelled goal (``groot.data.EpisodeDataset.goal_batch``), no KL.

        bc_reduction: "mean" = the NLL averaged over valid steps (the paper's weights then put KL at 0.01 of a per-step
        NLL); "sum" = summed over the steps of each segment, averaged over segments (MineStudio's convention: the same
        kl_weight is then T times weaker relative to BC). free_bits: nats per goal slot below which the KL is not
        penalised (Kingma et al. 2016: max(free_bits, batch-mean KL of the slot)); out["kl"] stays the raw KL.
        goal_noise: in training the decoder's goal is mu + goal_noise * sigma * eps (1: the paper's sample; 0: the
        posterior mean, as at inference); the KL does not depend on it.
        step_weight (B, T) float: how much each step's NLL counts in the loss (None: 1 each; e.g. more on an
        episode's first step, where the shared start's tool is chosen). out["bc"] stays the unweighted per-step
        mean, so held-out numbers compare across recipes; out["nll_steps"] (B, T) is the weighted per-step NLL the
        loss reduces (``bc_term``), out["bc_loss"] its per-step mean.
        """
        if bc_reduction not in BC_REDUCTIONS:
            raise ValueError(f"bc_reduction {bc_reduction!r}: use one of {', '.join(BC_REDUCTIONS)}")
        B, T = frames.shape[:2]
        if mask is None:
            mask = torch.ones(B, T, dtype=torch.bool, device=frames.device)
        x = self.embed_frames(frames)  # (B, T, d)
        out: dict = {}
        conditioning = self.config.conditioning
        if conditioning == "none":
            if goal is not None or goal_frames is not None:
                raise ValueError("an unconditioned policy (conditioning 'none') takes no goal")
        elif goal is None and conditioning == "last_frames":
            if goal_frames is None:
                raise ValueError("a 'last_frames' model trains on goal_frames (hindsight-relabelled goals)")
            goal = self.embed_goal(goal_frames, goal_mask)
        elif goal is None:
            mu_q, log_sigma_q = self.encode(x, mask)
            goal = sample_goal(mu_q, log_sigma_q, goal_noise, generator) if self.training else mu_q
            # prior on a prefix s_0:tau, tau ~ U{1..length} per sequence: an unbiased estimate of the mean over tau
            length = mask.sum(1)  # (B,)
            u = torch.rand(B, generator=generator, device=frames.device)
            tau = 1 + (u * length).long().clamp(max=T - 1)  # (B,) in [1, length]
            prefix = mask & (torch.arange(T, device=frames.device)[None, :] < tau[:, None])
            mu_p, log_sigma_p = self.encode(x, prefix, prior=True)
            kl_slots = gaussian_kl(mu_q.float(), log_sigma_q.float(), mu_p.float(), log_sigma_p.float()).mean(0)  # (N,)
            out["kl"] = kl_slots.sum()
            out["kl_penalised"] = kl_slots.clamp(min=free_bits).sum() if free_bits > 0 else out["kl"]
            out["goal_mu"] = mu_q
        if state is None:
            state = self.initial_state(B, frames.device)
        (button_logits, camera_logits), state = self.policy(x, prev_button, prev_camera, first, goal, state)
        out.update(button_logits=button_logits, camera_logits=camera_logits, state=state)
        if button is None:
            return out, None
        lp_b = F.log_softmax(button_logits.float(), -1).gather(-1, button[..., None])[..., 0]  # (B, T)
        lp_c = F.log_softmax(camera_logits.float(), -1).gather(-1, camera[..., None])[..., 0]
        # The camera head only matters when the chosen button has camera-meta on (VPT's hierarchy): mask it otherwise.
        cam_on = self.prev_action.camera_on[button] & mask
        step_b, step_c = -lp_b * mask.float(), -lp_c * cam_on.float()  # (B, T) per-step NLL, 0 where masked
        n = mask.float().sum().clamp(min=1)
        nll_b, nll_c = step_b.sum() / n, step_c.sum() / n
        out["bc"] = nll_b + nll_c  # always the unweighted per-step mean (comparable across conventions)
        out["bc_button"], out["bc_camera"] = nll_b.detach(), nll_c.detach()
        out["nll_steps"] = step_b + step_c if step_weight is None else (step_b + step_c) * step_weight.float()
        out["bc_loss"] = bc_term(out["nll_steps"], mask, "mean")
        bc = bc_term(out["nll_steps"], mask, bc_reduction)
        loss = bc_weight * bc
        if "kl" in out:
            loss = loss + kl_weight * out["kl_penalised"]
        return out, loss
