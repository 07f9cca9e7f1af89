"""MineRL action dicts: the key set, the no-op, and validation with clear messages."""
from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from ..suggest import did_you_mean

BUTTONS = ("ESC", "attack", "back", "drop", "forward", "hotbar.1", "hotbar.2", "hotbar.3", "hotbar.4",
           "hotbar.5", "hotbar.6", "hotbar.7", "hotbar.8", "hotbar.9", "inventory", "jump", "left",
           "pickItem", "right", "sneak", "sprint", "swapHands", "use")
KEYS = tuple(sorted(BUTTONS + ("camera",)))
CAMERA_LIMIT = 180.0


def noop() -> dict:
    """MineRL's no-op: every button 0, camera [0, 0]."""
    a = dict.fromkeys(BUTTONS, 0)
    a["camera"] = np.zeros(2, np.float64)
    return a


def validate(action: object) -> tuple[dict, float, float]:
    """Check a MineRL action dict; returns (buttons as 0/1 ints, pitch delta, yaw delta).

    Missing keys are 0 (MineRL's no-op). Unknown keys, non-0/1 buttons, and cameras that are not two
    finite numbers in [-180, 180] raise ValueError naming the key.
    """
    if not isinstance(action, dict):
        raise ValueError(f"action must be a dict of MineRL keys, got {type(action).__name__}")
    buttons = dict.fromkeys(BUTTONS, 0)
    pitch = yaw = 0.0
    for k, v in action.items():
        # fast paths for the common spellings (a plain 0/1 int, a camera of two Python numbers); anything else
        # takes the general checks below, which give the same answers
        if v.__class__ is int and k in buttons and (v == 0 or v == 1):
            buttons[k] = v
            continue
        if k == "camera" and v.__class__ in (list, tuple) and len(v) == 2 and v[0].__class__ in (float, int) \
                and v[1].__class__ in (float, int) and abs(v[0]) <= CAMERA_LIMIT and abs(v[1]) <= CAMERA_LIMIT:
            pitch, yaw = float(v[0]), float(v[1])  # (an int is compared before float(), which overflows past 1e308)
            if math.isfinite(pitch) and math.isfinite(yaw):
                continue
        if k == "camera":
            if isinstance(v, (list, tuple)) and any(isinstance(x, (str, bytes, bool)) for x in v):
                raise ValueError(f"action key 'camera' must be two numbers [pitch, yaw] in degrees, got {v!r:.80}")
            try:
                arr = np.asarray(v, dtype=np.float64)
            except (TypeError, ValueError, OverflowError):
                raise ValueError(f"action key 'camera' must be two numbers [pitch, yaw] in degrees, got {v!r:.80}") \
                    from None
            if arr.shape != (2,):
                raise ValueError(f"action key 'camera' must have shape (2,) = [pitch, yaw], got shape {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"action key 'camera' must be finite, got {arr.tolist()}")
            if np.any(np.abs(arr) > CAMERA_LIMIT):
                raise ValueError(f"action key 'camera' must lie in [-180, 180] degrees, got {arr.tolist()}")
            pitch, yaw = float(arr[0]), float(arr[1])
        elif k in buttons:
            if isinstance(v, np.ndarray):
                if v.size != 1:
                    raise ValueError(f"action key {k!r} must be 0 or 1, got an array of shape {v.shape}")
                v = v.reshape(()).item()
            if isinstance(v, (bool, np.bool_)):
                buttons[k] = int(v)
            elif isinstance(v, Integral) or (isinstance(v, Real) and not math.isnan(v) and float(v).is_integer()):
                if int(v) not in (0, 1):
                    raise ValueError(f"action key {k!r} must be 0 or 1, got {v!r}")
                buttons[k] = int(v)
            else:
                raise ValueError(f"action key {k!r} must be 0 or 1, got {v!r} ({type(v).__name__})")
        else:
            raise ValueError(f"unknown action key {k!r}{did_you_mean(k, KEYS)} (MineRL keys: {', '.join(KEYS)})")
    return buttons, pitch, yaw
