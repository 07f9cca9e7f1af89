"""GROOT: a video-instructed Minecraft agent (Cai et al.), in plain PyTorch.

Stand-alone: imports nothing from ``evalapp``. The pieces:

    groot.actions   VPT's action space (8641 joint buttons x 121 joint camera bins), MineRL dict conversion
    groot.config    GrootConfig and the presets "paper" and "small"
    groot.model     the model: video encoder (goal space), prior, gated-xattn Transformer-XL policy, heads
    groot.agent     GrootAgent: load, reset(reference_video, bias_video, cond_scale), act(obs)
    groot.data      the episode format, the lazy segment loader, synthetic episodes for tests
    groot.train     the BC + KL training loop and self-describing checkpoints
    groot.cli       the ``groot`` command (train, export, bench)

``from groot import GrootAgent`` works too (imported on first use, so ``import groot`` stays cheap).
"""
from __future__ import annotations

__all__ = ["GrootAgent", "GrootConfig", "get_preset", "load_checkpoint"]


def __getattr__(name: str):
    if name == "GrootAgent":
        from .agent import GrootAgent

        return GrootAgent
    if name in ("GrootConfig", "get_preset"):
        from . import config

        return getattr(config, name)
    if name == "load_checkpoint":
        from .checkpoint import load_checkpoint

        return load_checkpoint
    raise AttributeError(f"module 'groot' has no attribute {name!r}")
