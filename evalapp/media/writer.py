"""Writing videos in the serving format (:mod:`evalapp.media.video_format`: H.264 640x360, 20 fps, faststart MP4,
the app's one set of x264 settings, no encoder tag, creation time or SEI), and reading their frames back.

The world may be rendered at another size; its frames are scaled into the format, so every rollout video is served
like every imported one. x264 runs with one thread and no lookahead: the same frames give the same bytes, which is
what makes "same seed, same video" testable. A video is written under ``VIDEO_DIR/.tmp/rollout-<pid>-<id>.mp4``
(:func:`new_tmp_path`): a name that says which process wrote it, for :func:`evalapp.rollout.register.clean_stray`.
"""
from __future__ import annotations

import os
import re
import secrets
from pathlib import Path
from typing import Optional

import av
import numpy as np

from .video_format import SERVING, FormatWriter

FPS = SERVING.fps
DEFAULT_SIZE = SERVING.size  # the render size that needs no scaling
VideoWriter = FormatWriter  # rollouts (serving size) and reference videos (their own size) share the one encoder
TMP_PREFIX = "rollout-"


def parse_size(text: str) -> tuple[int, int]:
    """"640x360" -> (640, 360); even sizes only (yuv420p needs them); ASCII digits only (re.ASCII: ``\\d`` would
    take "٣٢٠x١٨٠", which int() reads as 320x180)."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", str(text), re.ASCII)
    if not m:
        raise ValueError(f"size must look like 640x360, got {text!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if not (16 <= w <= 3840 and 16 <= h <= 2160) or w % 2 or h % 2:
        raise ValueError(f"size must be even, between 16x16 and 3840x2160, got {w}x{h}")
    return w, h


def tmp_dir(video_dir: str | Path) -> Path:
    d = Path(video_dir) / ".tmp"
    d.mkdir(parents=True, exist_ok=True)
    return d


def new_tmp_path(video_dir: str | Path) -> Path:
    """A fresh temp name carrying this process's pid (so that :func:`clean_stray` knows whose it is)."""
    return tmp_dir(video_dir) / f"{TMP_PREFIX}{os.getpid()}-{secrets.token_hex(6)}.mp4"


def read_frames(path: str | Path, limit: Optional[int] = None) -> np.ndarray:
    """Decode a video into (T, H, W, 3) uint8 RGB (at most ``limit`` frames)."""
    frames = []
    with av.open(str(path)) as c:
        for frame in c.decode(video=0):
            frames.append(frame.to_ndarray(format="rgb24"))
            if limit is not None and len(frames) >= limit:
                break
    if not frames:
        raise ValueError(f"{path}: no decodable video frames")
    return np.stack(frames)
