"""A still of a stored video as a JPEG: the poster an admin's player shows before it is played (a player that loads
nothing until asked is otherwise a black box)."""
from __future__ import annotations

from pathlib import Path

import av
import cv2

__all__ = ["poster_jpeg"]


def poster_jpeg(path: str | Path, at_frame: int = 0, width: int = 320) -> bytes:
    """Frame ``at_frame`` of the video (its last if it is shorter) as a JPEG ``width`` pixels wide."""
    last = None
    try:
        with av.open(str(path)) as container:
            for i, frame in enumerate(container.decode(video=0)):
                last = frame
                if i >= at_frame:
                    break
    except av.FFmpegError as e:
        raise ValueError(f"{path}: {e}") from None
    if last is None:
        raise ValueError(f"{path}: no frame to show")
    rgb = last.to_ndarray(format="rgb24")
    h, w = rgb.shape[:2]
    small = cv2.resize(rgb, (width, max(2, round(h * width / w))), interpolation=cv2.INTER_AREA)
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(small, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 80])
    if not ok:
        raise ValueError(f"{path}: the still could not be encoded")
    return buf.tobytes()
