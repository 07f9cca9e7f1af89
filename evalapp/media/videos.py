"""The content-addressed video store: probe, re-encode into the serving format, store atomically.

Why each step:
- *probe by decoding* (:mod:`.probe`): every frame is decoded once at import.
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
from pathlib import Path
from typing import Optional

import av

from .normalise import check_header, check_limits, converts, normalise
from .probe import Probe, VideoError, probe, short_reason
from .video_format import SERVING

VIDEO_EXTENSIONS = {".mp4", ".webm", ".mov", ".mkv", ".avi", ".m4v"}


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


def store_video(src: str | Path, video_dir: str | Path, transcode: bool = True,
                source_probe: Optional[Probe] = None) -> StoredVideo:
    """Re-encode ``src`` into the serving format and put it into the store; returns where it went.

    Raises :class:`VideoError` if ``src`` cannot be decoded, is outside the limits
    (:func:`~.normalise.check_limits`), or with ``transcode=False`` is in another codec, size, frame rate or
    pixel format than the serving one. Nothing is left behind on failure.
    """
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
            raise VideoError(f"cannot re-encode ({short_reason(e)})") from None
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
