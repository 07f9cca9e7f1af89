"""A stored video served at another length: padded (its last frame held, marked "episode ended") or trimmed.

A pair of videos of different lengths is served at one length (``evalapp.arena.lengths``). The copy is made from the
stored file by the serving format's one encoder (:class:`~evalapp.media.video_format.FormatWriter`), so the two files
of a pair are alike byte for byte outside the coded pictures, as two stored videos of one length are. The mark on
the held frames is drawn the same way on every agent's video: it says only that the episode ended.

Copies live at ``VIDEO_DIR/fitted/<sha>-<frames>.mp4``, made on the first request for them (written under
``VIDEO_DIR/.tmp`` and moved into place, so a reader never sees half a file) and kept: the encoder is deterministic,
so a second copy made by another process is the same bytes.
"""
from __future__ import annotations

import os
import threading
from pathlib import Path

import av
import cv2
import numpy as np

from .video_format import FormatWriter

__all__ = ["ENDED_TEXT", "fitted_path", "fitted_video", "mark_ended"]

ENDED_TEXT = "episode ended"
_locks: dict[str, threading.Lock] = {}
_locks_guard = threading.Lock()


def fitted_path(video_dir: str | Path, sha: str, frames: int) -> Path:
    return Path(video_dir) / "fitted" / f"{sha}-{int(frames)}.mp4"


def mark_ended(rgb: np.ndarray) -> np.ndarray:
    """The frame with a dark band across its lower part reading "episode ended" (a new array)."""
    out = rgb.copy()
    h, w = out.shape[:2]
    top = int(h * 0.78)
    out[top:] = (out[top:].astype(np.uint16) * 2 // 7).astype(np.uint8)
    scale = h / 360 * 1.1
    (tw, th), _ = cv2.getTextSize(ENDED_TEXT, cv2.FONT_HERSHEY_SIMPLEX, scale, 2)
    org = ((w - tw) // 2, top + (h - top + th) // 2)
    cv2.putText(out, ENDED_TEXT, org, cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), 2, cv2.LINE_AA)
    return out


def _write(src: Path, dst: Path, frames: int) -> None:
    tmp = dst.parent.parent / ".tmp" / f"{dst.stem}.{os.getpid()}.{threading.get_ident()}.mp4"
    tmp.parent.mkdir(parents=True, exist_ok=True)
    writer = FormatWriter(tmp)
    try:
        last = None
        with av.open(str(src)) as container:
            for frame in container.decode(video=0):
                if writer.frames >= frames:
                    break
                writer.write(frame)
                last = frame
        if last is None:
            raise ValueError(f"{src}: no frame to pad from")
        if writer.frames < frames:
            held = av.VideoFrame.from_ndarray(mark_ended(last.to_ndarray(format="rgb24")), format="rgb24")
            fitted = held.reformat(format=writer.fmt.pix_fmt)
            while writer.frames < frames:
                writer.write_fitted(fitted)
        writer.close()
    except BaseException:
        writer.abort()
        raise
    dst.parent.mkdir(parents=True, exist_ok=True)
    os.replace(tmp, dst)


def fitted_video(video_dir: str | Path, sha: str, src: Path, frames: int) -> Path:
    """The stored video ``src`` (content hash ``sha``) as a file of exactly ``frames`` frames, made if missing."""
    dst = fitted_path(video_dir, sha, frames)
    if dst.is_file():
        return dst
    with _locks_guard:
        lock = _locks.setdefault(str(dst), threading.Lock())
    with lock:  # concurrent Range requests of one video make it once
        if not dst.is_file():
            _write(src, dst, frames)
    return dst
