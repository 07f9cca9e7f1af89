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
  Groot ....................... the whole agent: reference -> goal, frames + goal -> action logits; VPT's recurrent
                                interface ``forward(obs, goal, state) -> (logits, state)``. config.conditioning
                                picks the agent: "video" GROOT, "none" VPT(bc) (no encoder, no cross-attention),
                                "last_frames" STEVE-1(visual) (goal = the last 16 frames). The losses and their
                                options are training's: groot/losses.py.

Paper vs released code (CraftJarvis/GROOT, configs/policy/groot_eff_1x.yaml); docs/groot.md lists every departure:
  * gates: the paper inserts Flamingo *gated* cross-attention dense layers (tanh gates starting at 0); the released
    code has ungated cross-attention. Here: gated, with the gates' initial value a config field (``gate_init``,
    default 0 = the paper; at 0 the BC loss sends no gradient into the goal encoder, see config.py).
  * spatial pooling: the paper's policy "reuses the visual embeddings extracted by the video encoder"
    (x^(0) = x), i.e. pooling is goal-independent and shared; the released code conditions pooling on the goal.
    Here: one goal-independent [sp] pooling shared by the encoders and the policy.
  * prior: the paper's KL is a sum over tau of KL(q(g|s_0:T) || p(g|s_0:tau)); training (groot/losses.py)
    estimates its mean with one tau drawn uniformly per sequence (the released code draws tau in [T/2, T] only, and groot_eff_1x.yaml turns the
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

    # ---------------------------------------------------------------- frames -> state embeddings
    def embed_frames(self, frames: torch.Tensor) -> torch.Tensor:
        """frames (B, T, H, W, 3) uint8 (or float in [0, 1]) -> state embeddings x (B, T, d)."""
        B, T, H, W, _ = frames.shape
        size = self.config.image_size
        if (H, W) != (size, size):
            raise ValueError(f"frames are {H}x{W}, this model takes {size}x{size} (resize with groot.frames.resize_frames)")
        img = frames.reshape(B * T, H, W, 3).permute(0, 3, 1, 2)  # (B*T, 3, H, W)
        img = img.float() / 255.0 if img.dtype == torch.uint8 else img.float()
        return self.pool(self.backbone(img)).view(B, T, -1)

    # ---------------------------------------------------------------- the goal, by config.conditioning
    #   video ....... GROOT: the posterior q(g | s_0:T) of the reference's first max_video_len frames
    #   none ........ VPT(bc): no goal (no encoder, no cross-attention)
    #   last_frames . STEVE-1(visual): the goal encoder's mean of the reference's last goal_frames frames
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

    # ---------------------------------------------------------------- the goal-conditioned recurrent policy
    def initial_state(self, batch: int, device: Union[str, torch.device, None] = None) -> list[XLState]:
        return self.decoder.initial_state(batch, device)

    def policy(self, x: torch.Tensor, prev_button: torch.Tensor, prev_camera: torch.Tensor, first: torch.Tensor,
               goal: Optional[torch.Tensor],
               state: list[XLState]) -> tuple[tuple[torch.Tensor, torch.Tensor], list[XLState]]:
        """One recurrent call of the goal-conditioned policy on state embeddings (callers that embed the frames
        once for several uses: the condition scale's two branches, the training loss's encoder).

        x (B, T, d) state embeddings, prev_button / prev_camera (B, T) joint indices of a_{t-1}, first (B, T) bool,
        goal (B, N, d) or None, state from ``initial_state``. Returns ((button (B,T,8641), camera (B,T,121)), state).
        """
        h = x + self.prev_action(prev_button, prev_camera)  # (B, T, d)
        h, state = self.decoder(h, first, state, goal)
        return self.heads(self.ln_f(h)), state

    def forward(self, obs: dict, goal: Optional[torch.Tensor],
                state: list[XLState]) -> tuple[tuple[torch.Tensor, torch.Tensor], list[XLState]]:
        """pi(a_t | s_0:t, a_<t, g): the action logits of T steps of B episodes, and the memory after them.

        obs: "frames" (B, T, H, W, 3) uint8, "prev_button" / "prev_camera" (B, T) joint indices of a_{t-1},
        "first" (B, T) bool (episode starts; a ``groot.data.EpisodeDataset`` batch has these keys). goal (B, N, d)
        from ``encode_video`` (None for VPT(bc)); state from ``initial_state`` or the previous call. Returns
        ((button (B, T, 8641), camera (B, T, 121)), state). The losses are training's (groot/losses.py).
        """
        x = self.embed_frames(obs["frames"])  # (B, T, d)
        return self.policy(x, obs["prev_button"], obs["prev_camera"], obs["first"], goal, state)
