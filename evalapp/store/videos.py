"""The content-addressed video store: probe, make playable, strip metadata, store atomically.

Why each step:
- *probe by decoding* (PyAV): a file that opens but cannot be decoded would break the judging
  page for whoever is served it, so every frame is decoded once at import; the frame count and
  duration shown to admins are then the decoder's, not the container's guess.
- *playable in Chromium*: H.264 (8-bit 4:2:0), VP9 and AV1 play from MP4; MPEG-4 part 2 (OpenCV's
  ``mp4v``), VP8 (WebM-only) and the rest are transcoded to H.264 yuv420p (or rejected with
  ``transcode=False``). Every stored file is an MP4.
- *remux, never copy*: a playable file is remuxed (packets copied, no re-encode) into a fresh
  container with no metadata: titles, comments, encoder tags and handler names could name the
  agent and break the blinding. ``fflags=+bitexact`` keeps the muxer from writing its own encoder
  tag and a creation time, so the same input always gives the same bytes. Audio is dropped.
- *faststart*: the MP4 index (moov) goes before the data so the browser can start playing and
  seek before the whole file arrived.
- *content-addressed* (``<sha[:2]>/<sha>.<ext>`` of the stored bytes) and *atomic* (temp file +
  ``os.replace``): an interrupted import never leaves half a file under a real name, and two
  identical videos share one file.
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

PLAYABLE_CODECS = {"h264", "vp9", "av1"}  # what Debian's Chromium plays *in MP4* (VP8 only in WebM: transcoded)
H264_PIX_FMTS = {"yuv420p", "yuvj420p"}  # Chromium decodes 8-bit 4:2:0 H.264 only
VIDEO_EXTENSIONS = {".mp4", ".webm", ".mov", ".mkv", ".avi", ".m4v"}
TRANSCODE_CRF = 20  # visually lossless enough for judging; agents' pixel-level details stay visible
TRANSCODE_PRESET = "veryfast"  # import speed matters more than a few % of file size
DEFAULT_FPS = 20  # Minecraft agents' videos (VPT/GROOT/MineStudio) are 20 fps


class VideoError(InvalidInput, ValueError):
    """A file that cannot be stored: not a video, undecodable, or (with transcode off) unplayable."""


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

    @property
    def playable(self) -> bool:
        """Whether Chromium can play this stream as it is (after a remux)."""
        if self.codec == "h264":
            return self.pix_fmt in H264_PIX_FMTS
        return self.codec in PLAYABLE_CODECS


@dataclass(frozen=True)
class StoredVideo:
    """A file in the store: its place (relative to the store root), hash, probe, and what was done."""

    path: str  # "<sha[:2]>/<sha>.<ext>", relative to the store root
    sha256: str
    probe: Probe
    action: str  # "remuxed" | "transcoded"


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
    except VideoError:
        raise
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


def output_format(codec: str) -> tuple[str, str]:
    """(muxer, extension) for a playable codec. Always MP4 (H.264, VP9 and AV1 all play from MP4 in
    Chromium), so every stored file is ``<sha[:2]>/<sha>.mp4``; ``Video.path`` records it either way."""
    return "mp4", ".mp4"


def _container_options(fmt: str) -> dict[str, str]:
    opts = {"fflags": "+bitexact"}  # no encoder tag, no creation time: same input -> same bytes
    if fmt == "mp4":
        opts["movflags"] = "+faststart"
    return opts


def remux(src: str | Path, dst: str | Path, fmt: str) -> None:
    """Copy the first video stream's packets into a fresh ``fmt`` container without any metadata."""
    with av.open(str(src), metadata_errors="replace") as inp:
        ist = inp.streams.video[0]
        with av.open(str(dst), "w", format=fmt, container_options=_container_options(fmt)) as out:
            ost = out.add_stream_from_template(ist)
            for key in list(ost.metadata):
                del ost.metadata[key]
            for pkt in inp.demux(ist):
                if pkt.dts is None:  # the demuxer's final flush packet
                    continue
                pkt.stream = ost
                out.mux(pkt)


def transcode_h264(src: str | Path, dst: str | Path, fps: float) -> None:
    """Re-encode the first video stream to H.264 yuv420p (even size), constant ``fps``, faststart MP4."""
    rate = Fraction(fps).limit_denominator(1001) if fps > 0 else Fraction(DEFAULT_FPS)
    with av.open(str(src), metadata_errors="replace") as inp:
        ist = inp.streams.video[0]
        ist.thread_type = "AUTO"
        with av.open(str(dst), "w", format="mp4", container_options=_container_options("mp4")) as out:
            ost = None
            n = 0
            for frame in inp.decode(ist):
                if ost is None:
                    ost = out.add_stream("libx264", rate=rate)
                    ost.width, ost.height = frame.width - frame.width % 2, frame.height - frame.height % 2
                    ost.pix_fmt = "yuv420p"
                    ost.codec_context.time_base = 1 / rate
                    ost.options = {"crf": str(TRANSCODE_CRF), "preset": TRANSCODE_PRESET}
                img = frame.reformat(width=ost.width, height=ost.height, format="yuv420p")
                img.pts = n
                img.time_base = 1 / rate
                n += 1
                for pkt in ost.encode(img):
                    out.mux(pkt)
            if ost is None:
                raise VideoError("no decodable frames")
            for pkt in ost.encode():
                out.mux(pkt)


def store_video(src: str | Path, video_dir: str | Path, transcode: bool = True,
                source_probe: Optional[Probe] = None) -> StoredVideo:
    """Make ``src`` playable and metadata-free and put it into the store; returns where it went.

    Raises :class:`VideoError` if ``src`` cannot be decoded, or is unplayable with ``transcode=False``.
    Nothing is left behind on failure.
    """
    video_dir = Path(video_dir)
    info = source_probe or probe(src)
    if info.playable:
        fmt, ext = output_format(info.codec)
        action = "remuxed"
    elif transcode:
        fmt, ext = "mp4", ".mp4"
        action = "transcoded"
    else:
        raise VideoError(f"codec {info.codec} ({info.pix_fmt}) does not play in Chromium; "
                         "import without --no-transcode to convert it to H.264")
    tmp_dir = video_dir / ".tmp"
    tmp_dir.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(suffix=ext, dir=tmp_dir)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        try:
            if action == "remuxed":
                remux(src, tmp, fmt)
            else:
                transcode_h264(src, tmp, info.fps)
        except VideoError:
            raise
        except (av.error.FFmpegError, ValueError) as e:
            raise VideoError(f"cannot {action[:-1]} ({_short(e)})") from None
        stored = probe(tmp, decode_all=False)  # what annotators get opens and decodes; its own size
        if not stored.playable:
            raise VideoError(f"the stored file is {stored.codec}, which does not play in Chromium")
        if stored.frames != info.frames:  # a remux/transcode that lost frames must not pass silently
            raise VideoError(f"the stored copy has {stored.frames} frames, the source {info.frames}")
        sha = sha256_file(tmp)
        rel = stored_name(sha, ext)
        final = video_dir / rel
        final.parent.mkdir(parents=True, exist_ok=True)
        os.replace(tmp, final)  # atomic; an identical file already there is simply replaced by itself
    finally:
        if tmp.exists():
            tmp.unlink()
    return StoredVideo(path=rel, sha256=sha, probe=stored, action=action)


def stored_name(sha: str, ext: str = ".mp4") -> str:
    """A stored file's place in the store: ``<sha[:2]>/<sha><ext>``."""
    return f"{sha[:2]}/{sha}{ext}"


def video_path(video_dir: str | Path, sha256: str) -> Path:
    """The content-addressed location of a stored MP4 (``<store>/<sha[:2]>/<sha>.mp4``; rows older than
    ``Video.path`` are all there)."""
    return Path(video_dir) / stored_name(sha256)
