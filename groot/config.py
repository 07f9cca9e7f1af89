"""GROOT configuration: one dataclass, a reason per field, and the two presets. (What older checkpoints lack of
it, and how they load, is groot/checkpoint.py's.)

``paper``  the paper's Table "Hyperparameters for training GROOT" (+ the released groot_eff_1x.yaml where the
           paper is silent: 16 heads, pointwise ratio 4, pi-head temperature 2.0).
``small``  the same architecture at a size that trains on a 2-core CPU and steps a batch of 8 episodes at
           well over 100 env steps/s: the bundled model.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass


CONDITIONINGS = ("video", "none", "last_frames")  # GROOT, VPT(bc), STEVE-1(visual): GrootConfig.conditioning
# the trained small-preset checkpoints shipped in groot/weights/ (how each was made: its README), by the name a
# checkpoint argument takes them by; here, apart from the model code, so that a registry can list them cheaply
BUNDLED_WEIGHTS = {"bundled": "groot-small-skillforge.pt",                 # GROOT
                   "bundled:vpt-bc": "vpt-bc-small-skillforge.pt",         # VPT(bc), conditioning "none"
                   "bundled:steve1-visual": "steve1-visual-small-skillforge.pt"}  # STEVE-1(visual), "last_frames"


@dataclass(frozen=True)
class GrootConfig:
    # --- observation / backbone
    image_size: int = 128          # square input; VPT resizes to 128, the paper to 224 (to read item icons)
    backbone: str = "impala"       # "efficientnet_b0" (paper) or "impala" (small, cheap strided CNN)
    cnn_widths: tuple[int, ...] = (16, 32, 64)  # impala: stem width, then one /2 stage per further width; narrow
                                   # enough for ~13 MMAC a frame at 128, so a CPU steps a batch of episodes fast
    cnn_stem: int = 4              # impala patchify stem (kernel = stride): 128 -> 32 before the stages, the cheap
                                   # way down to a grid the stages can afford at full width
    # --- widths
    d_model: int = 256             # hidden size everywhere (paper: 1024); goal embeddings have this size too
    n_heads: int = 8               # attention heads of every attention layer (released: 16 at d=1024)
    mlp_ratio: int = 4             # feed-forward width / d_model (released pointwise_ratio 4)
    # --- spatial pooling ([sp] token through a shallow transformer)
    n_pool_layers: int = 1         # "shallow": 1-2 layers; the last only updates the [sp] token (all that is read)
    # --- video encoder (posterior q(g|s_0:T)) and prior p(g|s_0:tau), same architecture
    n_encoder_layers: int = 4      # paper: minGPT without causal mask, 8 blocks
    n_slots: int = 1               # condition slots N; the paper's ablation found N = 1 best
    max_video_len: int = 128       # reference/segment length the encoder sees (paper: first 128 frames)
    # --- policy decoder
    n_decoder_layers: int = 4      # paper: 4 Transformer-XL blocks, each after a gated cross-attention layer
    memory: int = 128              # past steps of keys/values kept (attention memory 256 = 128 chunk + 128 past)
    chunk: int = 128               # training segment length T (paper: trajectory chunk 128)
    gate_init: float = 0.0         # initial pre-tanh value of every cross-attention gate. 0 = Flamingo's init: the
                                   # policy starts exactly unconditioned, and then the BC loss sends exactly zero
                                   # gradient into the goal encoder (d loss / d goal = tanh(0) * ... = 0), so only
                                   # the KL term moves it and the goal collapses onto the prior. Flamingo can start
                                   # at 0 because its vision encoder is pretrained; here nothing is, so the bundled
                                   # GROOT opens them at 1. The released code has no gate (= a gate of 1).
    posterior_sigma_init: float = 1.0  # GROOT's posterior sigma at initialisation (the log-sigma head's bias is
                                   # log of this). 1 = a standard-normal-sized noise on every goal dimension from the
                                   # first step, against goal means of rms ~0.7: the decoder then learns from goals
                                   # that are mostly noise; a narrower start lets the goal carry its task sooner
                                   # (docs/groot.md measures both).
    # --- action heads
    temperature: float = 1.0       # divides the head's logits, in training and at sampling, as the released pi
                                   # head does (groot_eff_1x: 2.0), so that a model is trained on the very
                                   # distribution it samples from
    # --- what the policy is conditioned on (the paper's agent and its two baselines share trunk and heads)
    conditioning: str = "video"    # "video": GROOT (the posterior's goal from a 128-frame reference video, BC + KL);
                                   # "none": VPT(bc), the behaviour-cloning baseline: no encoder, no cross-attention,
                                   # no KL, so its actions cannot depend on any reference; "last_frames":
                                   # STEVE-1(visual), the goal = a deterministic embedding of the last ``goal_frames``
                                   # frames of the reference (STEVE-1 embeds 16 frames with MineCLIP), trained by
                                   # hindsight relabelling. One field, so that the twins differ from GROOT in the
                                   # goal pathway only.
    goal_frames: int = 16          # last_frames: frames the goal is embedded from (STEVE-1: MineCLIP's 16-frame clip)
    # --- misc
    action_embed_dim: int = 64     # released code: Embedding(2, 64) per key + Linear(2, 64) for the camera

    def __post_init__(self) -> None:
        if self.d_model % self.n_heads:
            raise ValueError(f"d_model {self.d_model} is not divisible by n_heads {self.n_heads}")
        if self.backbone not in ("impala", "efficientnet_b0"):
            raise ValueError(f"unknown backbone {self.backbone!r}: use 'impala' or 'efficientnet_b0'")
        if self.memory < 1 or self.chunk < 1 or self.n_slots < 1:
            raise ValueError("memory, chunk and n_slots must be >= 1")
        if self.conditioning not in CONDITIONINGS:
            raise ValueError(f"unknown conditioning {self.conditioning!r}: use {', '.join(map(repr, CONDITIONINGS))}")
        if not 1 <= self.goal_frames <= self.max_video_len:
            raise ValueError(f"goal_frames must be in 1..max_video_len ({self.max_video_len}), got {self.goal_frames}")
        if not self.posterior_sigma_init > 0:
            raise ValueError(f"posterior_sigma_init must be > 0, got {self.posterior_sigma_init}")
        if not self.temperature > 0:
            raise ValueError(f"temperature must be > 0, got {self.temperature}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "GrootConfig":
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown GrootConfig fields {sorted(unknown)}")
        d = dict(d)
        if "cnn_widths" in d:
            d["cnn_widths"] = tuple(d["cnn_widths"])
        return cls(**d)

    def replace(self, **changes) -> "GrootConfig":
        return dataclasses.replace(self, **changes)


PRESETS: dict[str, GrootConfig] = {
    "paper": GrootConfig(
        image_size=224, backbone="efficientnet_b0", d_model=1024, n_heads=16, mlp_ratio=4, n_pool_layers=2,
        n_encoder_layers=8, n_slots=1, max_video_len=128, n_decoder_layers=4, memory=128, chunk=128,
        temperature=2.0,
    ),
    "small": GrootConfig(
        image_size=128, backbone="impala", cnn_widths=(16, 32, 64), cnn_stem=4, d_model=256, n_heads=8, mlp_ratio=2,
        n_pool_layers=1, n_encoder_layers=2, n_slots=1, max_video_len=128, n_decoder_layers=4, memory=128,
        chunk=128, temperature=1.0,
    ),
}


def get_preset(name: str) -> GrootConfig:
    """The named preset, or a ValueError that lists the names (and suggests the closest)."""
    if name in PRESETS:
        return PRESETS[name]
    import difflib

    close = difflib.get_close_matches(name, PRESETS, n=1)
    hint = f" Did you mean {close[0]!r}?" if close else ""
    raise ValueError(f"unknown preset {name!r} (choose from {', '.join(PRESETS)}).{hint}")
