"""The remote agent protocol, ``skillforge-agent/1``: what goes over HTTP/JSON between a rollout and an agent server.

Every request is a ``POST`` of a JSON object, every answer ``200`` with a JSON object (or an error status with
``{"error": "..."}``):

``POST /reset``  ``{"protocol", "task", "episode", "seed", "steps", "reference"}`` -> ``{"session"}``.
                 ``reference``: the task's reference video, ``{"encoding": "mp4", "data": base64}`` (H.264), or null.
``POST /act``    ``{"session", "step", "observation", "info"}`` -> ``{"action"}``. ``step`` counts from 0;
                 ``observation`` is the MineRL observation dict with ``pov`` as
                 ``{"encoding": "png" | "raw", "shape": [H, W, 3], "data": base64}`` (raw: the H*W*3 uint8 RGB
                 bytes, row-major); ``info`` is the world's step info (``events``, ``level``, ``max_level``,
                 ``success``, ``step``, ...; after reset, the reset's). ``action`` is a MineRL action dict
                 (buttons 0/1, ``camera`` [pitch, yaw] in degrees). The same ``step`` asked again (a retry after a
                 lost answer) gets the same action, without the agent acting twice.
``POST /close``  ``{"session"}`` -> ``{}``: the episode is over.
``GET /``        ``{"protocol", "entry", "sessions"}``: who is serving.

The client (``remote.py``) waits ``timeout`` seconds for each answer and tries ``retries`` more times when the
server cannot be reached, does not answer in time or answers 502, 503 or 504; any other error status fails the
episode at once with the server's message.
"""
from __future__ import annotations

import base64
import json
from pathlib import Path
from typing import Any, Optional

import cv2
import numpy as np

from ..errors import InvalidInput

PROTOCOL = "skillforge-agent/1"
FRAME_ENCODINGS = ("png", "raw")


class WireError(InvalidInput):
    """A message that does not follow the protocol; the text says which field."""


def plain(value: Any) -> Any:
    """``value`` with NumPy (and torch-like ``tolist()``) values turned into JSON types."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def dumps(body: dict) -> bytes:
    return json.dumps(plain(body), separators=(",", ":")).encode()


def encode_frame(pov: np.ndarray, encoding: str = "png") -> dict:
    """An (H, W, 3) uint8 RGB frame as the protocol's frame object."""
    if encoding == "png":
        # zlib level 1 with run-length matching: the world's flat-shaded frames compress about as well (85 KB at
        # 640x360) for a quarter less CPU than level 1's default strategy
        ok, buf = cv2.imencode(".png", cv2.cvtColor(pov, cv2.COLOR_RGB2BGR),
                               [cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_RLE])
        data = buf.tobytes()
    elif encoding == "raw":
        data = np.ascontiguousarray(pov, dtype=np.uint8).tobytes()
    else:
        raise WireError(f"frame encoding must be one of {', '.join(FRAME_ENCODINGS)}, got {encoding!r}")
    return {"encoding": encoding, "shape": list(pov.shape), "data": base64.b64encode(data).decode()}


def decode_frame(frame: Any) -> np.ndarray:
    if not isinstance(frame, dict) or frame.get("encoding") not in FRAME_ENCODINGS:
        raise WireError(f"observation.pov must be {{\"encoding\": png|raw, \"shape\", \"data\"}}, got {str(frame)[:80]}")
    shape = frame.get("shape")
    if not (isinstance(shape, list) and len(shape) == 3 and shape[2] == 3 and all(isinstance(n, int) and n > 0
                                                                                  for n in shape)):
        raise WireError(f"observation.pov.shape must be [H, W, 3], got {shape!r}")
    try:
        data = base64.b64decode(frame.get("data", ""), validate=True)
    except (ValueError, TypeError):
        raise WireError("observation.pov.data is not base64") from None
    if frame["encoding"] == "raw":
        if len(data) != shape[0] * shape[1] * 3:
            raise WireError(f"observation.pov.data holds {len(data)} bytes, shape {shape} needs "
                            f"{shape[0] * shape[1] * 3}")
        return np.frombuffer(data, np.uint8).reshape(shape)
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if img is None or list(img.shape) != shape:
        raise WireError(f"observation.pov.data is not a PNG of shape {shape}")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def encode_observation(obs: dict, encoding: str = "png") -> dict:
    return {**{k: v for k, v in obs.items() if k != "pov"}, "pov": encode_frame(obs["pov"], encoding)}


def decode_observation(obs: Any) -> dict:
    if not isinstance(obs, dict) or "pov" not in obs:
        raise WireError("observation must be an object with a pov")
    return {**obs, "pov": decode_frame(obs["pov"])}


def encode_reference(path: Optional[Path]) -> Optional[dict]:
    if path is None or not Path(path).is_file():
        return None
    return {"encoding": "mp4", "data": base64.b64encode(Path(path).read_bytes()).decode()}


def decode_reference(ref: Any) -> Optional[np.ndarray]:
    """The reference video's frames, (T, H, W, 3) uint8 RGB, or None."""
    if ref is None:
        return None
    if not isinstance(ref, dict) or ref.get("encoding") != "mp4":
        raise WireError("reference must be null or {\"encoding\": \"mp4\", \"data\": base64}")
    import io

    import av

    try:
        with av.open(io.BytesIO(base64.b64decode(ref.get("data", ""), validate=True))) as c:
            return np.stack([f.to_ndarray(format="rgb24") for f in c.decode(video=0)])
    except (ValueError, TypeError, av.error.FFmpegError) as e:
        raise WireError(f"reference is not a readable MP4: {e}") from None
