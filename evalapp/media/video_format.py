"""The one format every video an annotator can be served is in, and the one encoder that writes it.

Why one format for the whole instance rather than a study setting: a stored video belongs to an agent and a
task, not to a study; the same file is judged in every study that includes its agent and task. A format per
study would mean a copy per study and a re-encode whenever a study's setting changed, and two studies could then
serve one agent's videos in two formats. With one format, "every servable file is in it" is a property of the
store, checked where files are written (import, rollout) and recorded on each row (``Video.format``), so that a
row written before, or by other code, is simply never served.

The format (:data:`SERVING`): H.264 High, yuv420p, 640x360 (VPT's and MineStudio's recording size), 20 fps
(Minecraft's tick rate, the agents' step rate), in a faststart MP4. Every file is written here with the same
x264 settings: ``superfast``, CRF 23, no B-frames, a keyframe every 40 frames (2 s), one thread and no
lookahead, so the bytes are a function of the pictures and nothing else. ``fflags=+bitexact`` keeps the muxer's
encoder tag and creation time out, and the SEI NAL units are removed (``filter_units``): x264 writes one naming
its build and options, which would tell apart files made on another machine or after an upgrade - in practice,
made for another agent. Frames of another size are scaled to fit and centred on black, aspect ratio kept.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Optional

import av
import av.bitstream
import numpy as np

__all__ = ["VideoFormat", "SERVING", "FormatWriter", "fit_frame"]

SEI = 6  # H.264 NAL unit type of supplemental enhancement information (x264's version-and-options string)


@dataclass(frozen=True)
class VideoFormat:
    """A video format and the encoder settings that make it: what two served files share byte for byte."""

    width: int = 640
    height: int = 360
    fps: int = 20
    codec: str = "h264"
    profile: str = "High"  # what x264 picks for these settings with 8-bit 4:2:0
    pix_fmt: str = "yuv420p"
    crf: int = 23
    preset: str = "superfast"  # measured ~2.4x faster than veryfast at about the same size (docs/rollout.md)
    x264_params: str = "bframes=0:rc-lookahead=0:mbtree=0:scenecut=0:keyint=40:min-keyint=40"
    version: int = 1  # bumped whenever a setting above changes: rows of the old version are no longer served

    @property
    def size(self) -> tuple[int, int]:
        return self.width, self.height

    @property
    def key(self) -> str:
        """What ``Video.format`` records: a row is served only when it equals :data:`SERVING`'s key."""
        return f"{self.codec}-{self.width}x{self.height}-{self.fps}fps-{self.pix_fmt}-v{self.version}"

    def describe(self) -> str:
        return f"H.264 {self.width}x{self.height} at {self.fps} fps"


SERVING = VideoFormat()


def fit_frame(frame: av.VideoFrame, size: tuple[int, int]) -> av.VideoFrame:
    """``frame`` as a new yuv420p frame of exactly ``size``: scaled to fit, centred on black when the aspect differs.

    The planes are copied into a fresh frame, so whatever the decoder attached to ``frame`` (side data such as SEI
    user data, colour tags) is left behind and nothing but the picture reaches the encoder."""
    w, h = frame.width, frame.height
    out_w, out_h = size
    scale = min(out_w / w, out_h / h)
    sw = min(out_w, max(2, 2 * round(w * scale / 2)))
    sh = min(out_h, max(2, 2 * round(h * scale / 2)))
    flat = frame.reformat(width=sw, height=sh, format="yuv420p", interpolation="BICUBIC").to_ndarray().reshape(-1)
    if (sw, sh) == (out_w, out_h):
        return av.VideoFrame.from_ndarray(flat.reshape(-1, out_w).copy(), format="yuv420p")
    x0, y0 = (out_w - sw) // 4 * 2, (out_h - sh) // 4 * 2  # even: the chroma planes are half size
    n = sw * sh
    planes = []
    for k, (part, black) in enumerate(((flat[:n], 16), (flat[n:n + n // 4], 128), (flat[n + n // 4:], 128))):
        d = 1 if k == 0 else 2
        canvas = np.full((out_h // d, out_w // d), black, np.uint8)  # limited-range black, no colour
        canvas[y0 // d:(y0 + sh) // d, x0 // d:(x0 + sw) // d] = part.reshape(sh // d, sw // d)
        planes.append(canvas.reshape(-1))
    return av.VideoFrame.from_ndarray(np.concatenate(planes).reshape(-1, out_w), format="yuv420p")


class FormatWriter:
    """Append RGB frames (H, W, 3) uint8 or decoded frames; ``close()`` finishes the MP4 and returns the count.

    ``size`` defaults to the serving format's; frames of another size are fitted (:func:`fit_frame`). Rollouts
    write served videos with it, and reference videos (never served, own size) with the same settings."""

    def __init__(self, path: str | Path, size: Optional[tuple[int, int]] = None, fmt: VideoFormat = SERVING):
        self.path = Path(path)
        self.fmt = fmt
        self.size = (int(size[0]), int(size[1])) if size is not None else fmt.size
        rate = Fraction(fmt.fps)
        self._out = av.open(str(self.path), "w", format="mp4",
                            container_options={"movflags": "+faststart", "fflags": "+bitexact"})
        self._stream = self._out.add_stream("libx264", rate=rate)
        self._stream.width, self._stream.height = self.size
        self._stream.pix_fmt = fmt.pix_fmt
        self._stream.codec_context.time_base = 1 / rate
        self._stream.options = {"crf": str(fmt.crf), "preset": fmt.preset, "x264-params": fmt.x264_params}
        self._stream.codec_context.thread_count = 1  # x264 frame threads make the bytes depend on timing
        self._stream.codec_context.thread_type = "NONE"
        self._strip = av.bitstream.BitStreamFilterContext(f"filter_units=remove_types={SEI}", self._stream)
        self._rate = rate
        self.frames = 0

    def write(self, frame: np.ndarray | av.VideoFrame) -> None:
        """Append an RGB array or a decoded frame (fitted to the size; see :func:`fit_frame`)."""
        if isinstance(frame, np.ndarray):
            rgb = av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="rgb24")
            h, w = frame.shape[:2]
            img = rgb.reformat(format=self.fmt.pix_fmt) if (w, h) == self.size else fit_frame(rgb, self.size)
        else:
            img = fit_frame(frame, self.size)
        self.write_fitted(img)

    def write_fitted(self, img: av.VideoFrame) -> None:
        """Append a frame :func:`fit_frame` made for this size (a frame shown for several slots is fitted once)."""
        img.pts = self.frames
        img.time_base = 1 / self._rate
        self._mux(self._stream.encode(img))
        self.frames += 1

    def _mux(self, packets: list) -> None:
        for pkt in packets:
            for out in self._strip.filter(pkt):
                out.stream = self._stream
                self._out.mux(out)

    def close(self) -> int:
        if self._out is not None:
            self._mux(self._stream.encode())
            self._mux([None])  # the filter's own flush
            self._out.close()
            self._out = None
        return self.frames

    def abort(self) -> None:
        try:
            if self._out is not None:
                self._out.close()
        except Exception:  # noqa: BLE001 - we are throwing the file away anyway
            pass
        self._out = None
        self.path.unlink(missing_ok=True)
