"""GROOT: a video-instructed Minecraft agent (Cai et al.), in plain PyTorch.

Stand-alone: imports nothing from ``evalapp``.
"""
