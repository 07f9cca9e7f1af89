"""What the model is shown of a video: frames resized to its input as VPT resizes them, and only the frames
training keeps (a video encoder trained on segments without null-action steps must see references filtered the
same way). Used by training (groot.data) and inference (groot.agent) alike."""
from __future__ import annotations

from typing import Optional, Sequence

import cv2
import numpy as np

from . import actions as A


def resize_frames(frames: np.ndarray, size: int) -> np.ndarray:
    """(T, H, W, 3) uint8 -> (T, size, size, 3) uint8 with cv2 INTER_LINEAR (VPT's resize)."""
    frames = np.asarray(frames)
    if frames.shape[1:3] == (size, size):
        return np.array(frames, dtype=np.uint8)  # a writable copy (frames may be a read-only memory map)
    out = np.empty((len(frames), size, size, 3), dtype=np.uint8)
    for i, f in enumerate(frames):
        out[i] = cv2.resize(np.ascontiguousarray(f), (size, size), interpolation=cv2.INTER_LINEAR)
    return out


IDLE_TOL = 1.0  # mean |frame[t+1] - frame[t]| (0-255 units) at or below which frame t counts as idle


def active_frames(frames: np.ndarray, actions: Optional[Sequence[dict]] = None, tol: float = IDLE_TOL) -> np.ndarray:
    """The frames training would keep from a video: those whose action is not null (``actions`` given: exactly the
    rule of ``EpisodeDataset(drop_null=True)``), or, for a bare video, those after which the picture changes (a
    null action leaves a still world's next frame unchanged, so frame t is idle when frame t+1 equals it within
    ``tol``; the last frame is kept). The video encoder is trained on segments with null-action steps dropped, so a
    reference video shown at inference must be filtered the same way. If nothing would be left, all frames are."""
    frames = np.asarray(frames)
    if actions is not None:
        if len(actions) != len(frames):
            raise ValueError(f"{len(frames)} frames but {len(actions)} actions")
        buttons, cameras = A.env_to_agent_batch(list(actions))
        keep = ~((buttons == A.NULL_BUTTON) & (cameras == A.NULL_CAMERA))
    else:
        if len(frames) < 2:
            return frames
        diff = np.abs(frames[1:].astype(np.int16) - frames[:-1].astype(np.int16)).reshape(len(frames) - 1, -1)
        keep = np.append(diff.mean(1) > tol, True)
    return frames[keep] if keep.any() else frames
