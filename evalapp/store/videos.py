"""The content-addressed video store: probe, re-encode into the serving format, store atomically.

Why each step:
- *probe by decoding* (PyAV): a file that opens but cannot be decoded would break the judging
  page for whoever is served it, so every frame is decoded once at import; the frame count and
  duration shown to admins are then the decoder's, not the container's guess.
- *limits, then re-encode* (:mod:`.normalise`): every stored file is in the one serving format
  (:mod:`.video_format`: H.264 640x360, 20 fps, the app's own encoder settings, no metadata, no
  SEI), so no byte of the container or the stream tells which tool - which agent - made it.
  Audio is dropped.
- *content-addressed* (``<sha[:2]>/<sha>.mp4`` of the stored bytes) and *atomic* (temp file +
  ``os.replace``): an interrupted import never leaves half a file under a real name, and two
  identical videos share one file. The encoder is deterministic, so the same source gives the
  same stored bytes and a re-import is recognised.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Optional

import av

from ..errors import InvalidInput

VIDEO_EXTENSIONS = {".mp4", ".webm", ".mov", ".mkv", ".avi", ".m4v"}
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


@dataclass(frozen=True)
class StoredVideo:
    """A file in the store: its place (relative to the store root), hash, probe, and what was done."""

    path: str  # "<sha[:2]>/<sha>.<ext>", relative to the store root
    sha256: str
    probe: Probe
    action: str  # "re-encoded" (same codec, size, rate) | "transcoded" (converted into the serving format)
    format: str = ""  # the serving format's key (video_format.SERVING.key), recorded on the row

    def columns(self) -> dict:
        """The ``Video`` row's columns that describe this file (the rest say whose video it is)."""
        p = self.probe
        return {"sha256": self.sha256, "path": self.path, "format": self.format, "duration_s": p.duration_s,
                "frames": p.frames, "width": p.width, "height": p.height, "codec": p.codec, "size_bytes": p.size_bytes}


def sha256_file(path: str | Path, chunk: int = 1 << 20) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()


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
        raise VideoError(f"not a decodable video ({_short(e)})") from None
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
    from .mp4_boxes import truncation

    try:
        return truncation(path)
    except OSError as e:
        raise VideoError(f"cannot read: {e.strerror or e}") from None


def _short(e: Exception) -> str:
    text = (getattr(e, "strerror", None) or str(e)).strip() or type(e).__name__
    return text if len(text) < 200 else text[:197] + "..."


def store_video(src: str | Path, video_dir: str | Path, transcode: bool = True,
                source_probe: Optional[Probe] = None) -> StoredVideo:
    """Re-encode ``src`` into the serving format and put it into the store; returns where it went.

    Raises :class:`VideoError` if ``src`` cannot be decoded, is outside the limits
    (:func:`~.normalise.check_limits`), or with ``transcode=False`` is in another codec, size, frame rate or
    pixel format than the serving one. Nothing is left behind on failure.
    """
    from .normalise import check_header, check_limits, converts, normalise
    from .video_format import SERVING

    video_dir = Path(video_dir)
    if source_probe is None:
        check_header(src)
    info = source_probe or probe(src)
    check_limits(info)
    if converts(info) and not transcode:
        raise VideoError(f"the video is {info.codec} {info.width}x{info.height} at {info.fps:g} fps, not the serving "
                         f"format ({SERVING.describe()}); import without --no-transcode to convert it")
    action = "transcoded" if converts(info) else "re-encoded"
    ext = ".mp4"
    tmp_dir = video_dir / ".tmp"
    tmp_dir.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(suffix=ext, dir=tmp_dir)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        try:
            written = normalise(src, tmp, info)
        except (av.error.FFmpegError, ValueError) as e:
            raise VideoError(f"cannot re-encode ({_short(e)})") from None
        stored = probe(tmp, decode_all=False)  # what annotators get opens and decodes; its own size
        if stored.frames != written:  # an encoder that lost frames must not pass silently
            raise VideoError(f"the stored copy has {stored.frames} frames, {written} were written")
        sha = sha256_file(tmp)
        rel = stored_name(sha, ext)
        final = video_dir / rel
        final.parent.mkdir(parents=True, exist_ok=True)
        os.replace(tmp, final)  # atomic; an identical file already there is simply replaced by itself
    finally:
        if tmp.exists():
            tmp.unlink()
    return StoredVideo(path=rel, sha256=sha, probe=stored, action=action, format=SERVING.key)


def stored_name(sha: str, ext: str = ".mp4") -> str:
    """A stored file's place in the store: ``<sha[:2]>/<sha><ext>``."""
    return f"{sha[:2]}/{sha}{ext}"


def video_path(video_dir: str | Path, sha256: str) -> Path:
    """The content-addressed location of a stored MP4 (``<store>/<sha[:2]>/<sha>.mp4``; rows older than
    ``Video.path`` are all there)."""
    return Path(video_dir) / stored_name(sha256)
