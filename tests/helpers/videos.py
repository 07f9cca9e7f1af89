"""Real video files for tests: H.264 with agent-naming metadata (PyAV), OpenCV mp4v, VP9, corrupt, and any frames
encoded with any PyAV encoder, options and tags (:func:`encode`)."""
from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import av
import cv2
import numpy as np

W, H, FPS = 96, 64, 20  # the smallest side at the import limit (normalise.MIN_SIDE)


def _frame(i: int, seed: int) -> np.ndarray:
    img = np.zeros((H, W, 3), np.uint8)
    img[:, :, 0] = (i * 9 + seed * 37) % 256
    img[:, :, 1] = np.arange(W, dtype=np.uint8)[None, :] * 3
    cv2.rectangle(img, (i % W, 10), (i % W + 8, 20), (255, 255, 255), -1)
    return img


def h264_with_metadata(path: Path, agent: str, frames: int = 20, seed: int = 0, audio: bool = False) -> Path:
    """An H.264 MP4 whose title, comment, encoder and handler name all name ``agent``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(path), "w", format="mp4") as c:
        c.metadata["title"] = f"{agent} rollout"
        c.metadata["comment"] = f"agent={agent}"
        c.metadata["encoder"] = f"{agent}-recorder"
        st = c.add_stream("libx264", rate=FPS)
        st.width, st.height, st.pix_fmt = W, H, "yuv420p"
        st.codec_context.time_base = Fraction(1, FPS)
        # x264 with lookahead/threads may emit different bytes for the same pictures run to run (seen here
        # under load); tests that compare "same pictures, other tags" need one deterministic stream.
        st.codec_context.thread_count = 1
        st.options = {"x264-params": "bframes=0:rc-lookahead=0:mbtree=0:scenecut=0:threads=1"}
        st.metadata["handler_name"] = f"{agent} video"
        st.metadata["title"] = f"{agent} stream"
        a_st = None
        if audio:
            a_st = c.add_stream("aac", rate=16000)
            a_st.layout = "mono"
        for i in range(frames):
            fr = av.VideoFrame.from_ndarray(_frame(i, seed), format="bgr24")
            fr.pts = i
            for p in st.encode(fr):
                c.mux(p)
            if a_st is not None:
                samples = np.zeros((1, 800), np.float32)
                af = av.AudioFrame.from_ndarray(samples, format="fltp", layout="mono")
                af.sample_rate = 16000
                af.pts = i * 800
                for p in a_st.encode(af):
                    c.mux(p)
        for p in st.encode():
            c.mux(p)
        if a_st is not None:
            for p in a_st.encode():
                c.mux(p)
    return path


def opencv_mp4v(path: Path, frames: int = 20, seed: int = 1) -> Path:
    """What OpenCV writes with fourcc 'mp4v': MPEG-4 part 2, which Chromium does not play."""
    path.parent.mkdir(parents=True, exist_ok=True)
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), FPS, (W, H))
    assert w.isOpened()
    for i in range(frames):
        w.write(_frame(i, seed))
    w.release()
    return path


def vp9_webm(path: Path, frames: int = 20, seed: int = 2) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(path), "w", format="webm") as c:
        c.metadata["title"] = "secret title"
        st = c.add_stream("libvpx-vp9", rate=FPS)
        st.width, st.height, st.pix_fmt = W, H, "yuv420p"
        for i in range(frames):
            for p in st.encode(av.VideoFrame.from_ndarray(_frame(i, seed), format="bgr24")):
                c.mux(p)
        for p in st.encode():
            c.mux(p)
    return path


def encode(path: Path, frames, fps: float = 20, codec: str = "libx264", options=None, pix_fmt: str = "yuv420p",
           tags=None, stream_tags=None) -> Path:
    """Encode RGB frames (H, W, 3) uint8 with ``codec`` at ``fps``, with encoder ``options`` and container and
    stream ``tags`` (as recording tools write them: title, encoder, creation_time, handler_name...)."""
    frames = list(frames)
    h, w = frames[0].shape[:2]
    path.parent.mkdir(parents=True, exist_ok=True)
    rate = Fraction(fps).limit_denominator(1001)
    with av.open(str(path), "w", format="mp4" if path.suffix == ".mp4" else None) as c:
        for k, v in (tags or {}).items():
            c.metadata[k] = v
        st = c.add_stream(codec, rate=rate)
        st.width, st.height, st.pix_fmt = w, h, pix_fmt
        st.codec_context.time_base = 1 / rate
        st.codec_context.thread_count = 1
        for k, v in (stream_tags or {}).items():
            st.metadata[k] = v
        if options:
            st.options = options
        for i, img in enumerate(frames):
            fr = av.VideoFrame.from_ndarray(np.ascontiguousarray(img), format="rgb24")
            fr.pts = i
            fr.time_base = 1 / rate
            for p in st.encode(fr):
                c.mux(p)
        for p in st.encode():
            c.mux(p)
    return path


def corrupt(path: Path) -> Path:
    """Starts like an MP4, then garbage: opens as nothing decodable."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"\x00\x00\x00\x18ftypisom\x00\x00\x02\x00isomiso2" + bytes(range(256)) * 20)
    return path


def decode(path: Path) -> tuple[str, int, dict, dict]:
    """(codec, decoded frames, container metadata, stream metadata) as the browser's decoder would see it."""
    with av.open(str(path)) as c:
        st = c.streams.video[0]
        n = sum(1 for _ in c.decode(st))
        return st.codec_context.name, n, dict(c.metadata), dict(st.metadata)
