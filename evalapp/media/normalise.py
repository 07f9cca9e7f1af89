"""An imported video, whatever made it, re-encoded into the serving format (:mod:`.video_format`).

Why always re-encode, even an H.264 file of the right size: a remux keeps the source's stream as it was coded -
its SPS/PPS (profile, level, reference frames, entropy coder), its SEI (x264's ``x264 - core ... options: ...``
string, other tools' user data) and its frame timing - and all of those differ by the tool that made the file,
that is, by agent. Decoding to pictures and encoding them again with the app's one encoder leaves nothing of
the source but the pictures.

Time: the output has the serving frame rate; output frame ``n`` shows the source frame on screen at ``n / fps``
(dropped or repeated frames for other rates, variable rates included), and lasts as long as the source (rounded
to whole frames).

Limits (on what the container declares before anything is decoded, then on the decoded probe): each side 64..1920 px - 64 is the smallest picture agents
record (MineRL's 64x64 POV), below it the 640x360 copy is a blur that marks its source; 1920 covers 1080p
screen captures, and larger frames cost decode time and memory for nothing after scaling to 640x360. Length
1..600 s: under a second there is nothing to judge; ten minutes is already more than an annotator watches
twice side by side (rollout jobs go up to 6000 steps, 300 s).
"""
from __future__ import annotations

from pathlib import Path

import av

from .video_format import SERVING, FormatWriter, fit_frame
from .probe import Probe, VideoError

__all__ = ["MIN_SIDE", "MAX_SIDE", "MIN_SECONDS", "MAX_SECONDS", "check_header", "check_limits", "converts", "output_frames",
           "normalise"]

MIN_SIDE, MAX_SIDE = 64, 1920
MIN_SECONDS, MAX_SECONDS = 1, 600
_EPS = 1e-6  # seconds: timestamps computed from different time bases that should be equal


def output_frames(source: Probe) -> int:
    """How many frames the serving copy of ``source`` has: its duration in whole serving-rate frames."""
    return max(1, round(source.duration_s * SERVING.fps))


def _check_size(w: int, h: int) -> None:
    if not (MIN_SIDE <= w <= MAX_SIDE and MIN_SIDE <= h <= MAX_SIDE):
        raise VideoError(f"the video is {w}x{h}; accepted are {MIN_SIDE} to {MAX_SIDE} px per side")


def _too_long(seconds: float, how: str = "") -> VideoError:
    return VideoError(f"the video lasts {seconds:.2f} s{how}; accepted are {MIN_SECONDS} to {MAX_SECONDS} s")


def check_header(path: str | Path) -> None:
    """The limits on what the container declares, before a frame is decoded (so that a 4000x4000 or a two-hour
    file costs nothing). A file that does not open is left to :func:`~.probe.probe`, which says why."""
    try:
        with av.open(str(path), metadata_errors="replace") as c:
            if not c.streams.video:
                return
            cc = c.streams.video[0].codec_context
            declared = c.duration / av.time_base if c.duration else None
            w, h = cc.width, cc.height
    except (av.error.FFmpegError, UnicodeDecodeError, ValueError, OSError):
        return
    if w and h:
        _check_size(w, h)
    if declared is not None and declared > MAX_SECONDS + 1:  # the decoded length is checked again after the probe
        raise _too_long(declared, " (as its container says)")


def check_limits(source: Probe) -> None:
    """Raise :class:`VideoError` when ``source`` (as decoded) is outside the accepted size or length."""
    _check_size(source.width, source.height)
    seconds = output_frames(source) / SERVING.fps
    if not (MIN_SECONDS <= seconds <= MAX_SECONDS):
        raise _too_long(source.duration_s)


def converts(source: Probe) -> bool:
    """Whether the serving copy changes more than the encoding: another codec, size, frame rate or pixel format."""
    return (source.codec != SERVING.codec or (source.width, source.height) != SERVING.size
            or abs(source.fps - SERVING.fps) > 0.01 or source.pix_fmt not in (SERVING.pix_fmt, "yuvj420p"))


def normalise(src: str | Path, dst: str | Path, source: Probe) -> int:
    """Write the serving copy of ``src`` (probed as ``source``) to ``dst``; returns its frame count."""
    total = output_frames(source)
    writer = FormatWriter(dst)
    try:
        with av.open(str(src), metadata_errors="replace") as c:
            st = c.streams.video[0]
            st.thread_type = "AUTO"
            start, shown, i = None, None, 0
            for frame in c.decode(st):
                t = frame.time if frame.time is not None else i / source.fps
                i += 1
                start = t if start is None else start
                picture = None  # fitted once, only if some slot shows it (a dropped frame costs no scaling)
                while shown is not None and writer.frames < total and writer.frames / SERVING.fps < t - start - _EPS:
                    picture = fit_frame(shown, SERVING.size) if picture is None else picture
                    writer.write_fitted(picture)  # the slots before this frame's time show the previous one
                shown = frame
            if shown is None:
                raise VideoError("no decodable frames")
            picture = fit_frame(shown, SERVING.size)
            while writer.frames < total:
                writer.write_fitted(picture)
        return writer.close()
    except BaseException:
        writer.abort()
        raise
