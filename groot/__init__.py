"""GROOT: a video-instructed Minecraft agent (Cai et al.), in plain PyTorch.

Stand-alone: imports nothing from ``evalapp``; inference (agent and what it loads) imports no training code. The
pieces:

    groot.actions      VPT's action space (8641 joint buttons x 121 joint camera bins), MineRL dict conversion
    groot.config       GrootConfig and the presets "paper" and "small"
    groot.backbone     the CNNs (EfficientNet-B0, a cheap IMPALA-style one)
    groot.model        the model: video encoder (goal space), prior, gated-xattn Transformer-XL policy, heads;
                       forward(obs, goal, state) -> (logits, state)
    groot.frames       what the model is shown: frames resized to its input, idle frames dropped
    groot.checkpoint   saving and loading checkpoints, the bundled files, the compatibility of older files
    groot.agent        GrootAgent: load, reset(reference_video, bias_video, cond_scale), act(obs)
    groot.data         the episode format, the lazy segment loader, synthetic episodes for tests
    groot.losses       the training losses (BC + KL) and their options
    groot.train        the training loop
    groot.bench        the speed measurements behind ``groot bench``
    groot.experiments  research experiments: levers, goal_probe
    groot.cli          the ``groot`` command, every subcommand (train, export, bench, goal-probe, levers)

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
