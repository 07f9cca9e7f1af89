"""What a video file is, as its decoder sees it: :func:`probe` decodes every frame once, so that a file that opens
but cannot be decoded (which would break the judging page for whoever is served it) is refused at import, and the
frame count and duration shown to admins are the decoder's, not the container's guess.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Optional

import av

from ..errors import InvalidInput
from .mp4_boxes import truncation

DEFAULT_FPS = 20  # Minecraft agents' videos (VPT/GROOT/MineStudio) are 20 fps


class VideoError(InvalidInput):
    """A file that cannot be stored: not a video, undecodable, outside the limits, or (with transcode off) in
    another format than the serving one."""


@dataclass(frozen=True)
class Probe:
    """What the decoder saw in one video file."""

    codec: str  # decoder name: "h264", "mpeg4", "vp9", ...
    pix_fmt: str
    width: int
    height: int
    frames: int  # decoded frames
    duration_s: float  # from the decoded frames' timestamps (last pts + one frame)
    fps: float
    size_bytes: int
    container: str  # demuxer name(s)
    has_audio: bool


def probe(path: str | Path, decode_all: bool = True) -> Probe:
    """Decode every frame of the first video stream; raises :class:`VideoError` naming the problem.

    ``decode_all=False`` (for files this module just wrote) decodes the first frame only and counts
    packets (one per video frame) for the frame count and duration.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError as e:
        raise VideoError(f"cannot read: {e.strerror or e}") from None
    if size == 0:
        raise VideoError("empty file")
    if cut := _truncation(path):  # a cut-off MP4 decodes up to the cut: say why, not what it leads to
        raise VideoError(cut)
    try:
        with av.open(str(path), metadata_errors="replace") as c:
            if not c.streams.video:
                raise VideoError("no video stream")
            st = c.streams.video[0]
            st.thread_type = "AUTO"  # frame + slice threads: several times faster on long H.264 files
            cc = st.codec_context
            frames, first, last = 0, None, None
            width, height, pix_fmt = cc.width, cc.height, cc.format.name if cc.format else ""
            if decode_all:
                for frame in c.decode(st):
                    frames += 1
                    t = frame.time
                    if t is not None:
                        first = t if first is None else min(first, t)
                        last = t if last is None else max(last, t)
                    width, height, pix_fmt = frame.width, frame.height, frame.format.name
            else:
                decoded = False
                for pkt in c.demux(st):
                    if pkt.size == 0:
                        continue
                    frames += 1
                    if pkt.pts is not None and pkt.time_base is not None:
                        t = float(pkt.pts * pkt.time_base)
                        first = t if first is None else min(first, t)
                        last = t if last is None else max(last, t)
                    if not decoded:
                        for frame in pkt.decode():
                            width, height, pix_fmt = frame.width, frame.height, frame.format.name
                            decoded = True
                if not decoded:  # the first frame may come out only when the decoder is flushed
                    for frame in cc.decode(None):
                        width, height, pix_fmt = frame.width, frame.height, frame.format.name
                        decoded = True
                        break
                if not decoded:
                    frames = 0
            rate = st.average_rate or st.guessed_rate or Fraction(DEFAULT_FPS)
            fps = float(rate) if rate else float(DEFAULT_FPS)
            has_audio = bool(c.streams.audio)
            container = c.format.name
            codec = cc.name
    except (av.error.FFmpegError, UnicodeDecodeError, ValueError) as e:
        raise VideoError(f"not a decodable video ({short_reason(e)})") from None
    if frames == 0:
        raise VideoError("no decodable frames")
    if width <= 0 or height <= 0:
        raise VideoError("video has no size")
    if first is not None and last is not None and frames > 1:
        duration = (last - first) + 1.0 / fps
    else:
        duration = frames / fps
    return Probe(codec=codec, pix_fmt=pix_fmt, width=width, height=height, frames=frames,
                 duration_s=float(duration), fps=fps, size_bytes=size, container=container, has_audio=has_audio)


def _truncation(path: Path) -> Optional[str]:
    try:
        return truncation(path)
    except OSError as e:
        raise VideoError(f"cannot read: {e.strerror or e}") from None


def short_reason(e: Exception) -> str:
    text = (getattr(e, "strerror", None) or str(e)).strip() or type(e).__name__
    return text if len(text) < 200 else text[:197] + "..."
