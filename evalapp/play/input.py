"""What a player's browser sends, turned into one MineRL action per world step.

The page posts batches: ``{"tab", "seq", "action": {<held button>: 1, "camera": [dpitch, dyaw]}, "pressed": [...]}``,
where ``action`` is a MineRL action dict of the buttons held now plus the mouse movement since the last post (in
degrees), and ``pressed`` the buttons that went down since the last post. Why both: a key tapped between two world
steps (a 30 ms click, E, Q, a hotbar key) is down in no snapshot of held buttons, and would be lost; the step after
a press gets it held for one step whatever came after. Mouse movement adds up until a step takes it.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass

from ..errors import InvalidInput
from ..sim.actions import BUTTONS, CAMERA_LIMIT, validate

MAX_BATCH_KEYS = 64


class BadInput(InvalidInput):
    """A malformed input post; the message says what is wrong. Nothing of it is applied."""


@dataclass(frozen=True)
class InputPost:
    seq: int
    held: dict          # button -> 0/1, every MineRL button
    pitch: float
    yaw: float
    pressed: frozenset


def parse_post(body: object) -> InputPost:
    """Check a decoded JSON input post (BadInput naming the field)."""
    if not isinstance(body, dict):
        raise BadInput("an input post must be a JSON object with seq, action and pressed")
    unknown = set(body) - {"tab", "seq", "action", "pressed"}
    if unknown:
        raise BadInput(f"unknown field(s) {', '.join(sorted(map(str, unknown)))} (fields: tab, seq, action, pressed)")
    seq = body.get("seq")
    if isinstance(seq, bool) or not isinstance(seq, int) or not 0 <= seq < 2**53:
        raise BadInput(f"seq must be a whole number >= 0, got {seq!r}")
    action = body.get("action", {})
    _check_json_action(action)
    try:
        held, pitch, yaw = validate(action)
    except ValueError as e:
        raise BadInput(f"action: {e}") from None
    pressed = body.get("pressed", [])
    if not isinstance(pressed, list) or len(pressed) > MAX_BATCH_KEYS:
        raise BadInput("pressed must be a list of MineRL button names")
    for b in pressed:
        if not isinstance(b, str) or b not in BUTTONS:
            raise BadInput(f"pressed: {str(b)[:40]!r} is not a MineRL button")
    return InputPost(seq, held, pitch, yaw, frozenset(pressed))


def _check_json_action(action: object) -> None:
    """The JSON types of an action, before :func:`~evalapp.sim.actions.validate` reads its values: a button is the
    number 0 or 1, the camera two finite numbers within +-180 (JSON's strings, booleans and 400-digit integers are
    not numbers a browser's mouse makes)."""
    if not isinstance(action, dict):
        raise BadInput(f"action must be an object of MineRL keys, got {type(action).__name__}")
    if len(action) > MAX_BATCH_KEYS:
        raise BadInput(f"action has {len(action)} keys; a MineRL action has {len(BUTTONS) + 1}")
    for k, v in action.items():
        if k == "camera":
            if not isinstance(v, list) or len(v) != 2 or not all(_finite_within(x, CAMERA_LIMIT) for x in v):
                raise BadInput(f"action: camera must be two numbers [pitch, yaw] within +-{CAMERA_LIMIT:g} degrees, "
                               f"got {_short(v)}")
        elif k in BUTTONS and not (type(v) in (int, float) and v in (0, 1)):
            raise BadInput(f"action: {k} must be 0 or 1, got {_short(v)}")


def _finite_within(x: object, limit: float) -> bool:
    if type(x) is int:
        return -limit <= x <= limit  # compared as an int: float() of a 400-digit int overflows
    return type(x) is float and math.isfinite(x) and -limit <= x <= limit


def _short(v: object) -> str:
    text = repr(v)
    return text if len(text) <= 60 else f"{text[:60]}... ({len(text)} characters)"


class LatestInput:
    """The input a world step takes: the latest held buttons, every press since the last step, the summed mouse
    movement (clipped to what one MineRL camera action may turn). Thread-safe: posts arrive on request threads."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._held = dict.fromkeys(BUTTONS, 0)
        self._pressed: set[str] = set()
        self._pitch = self._yaw = 0.0
        self.seq = -1          # the newest post taken in
        self.applied_seq = -1  # the newest post a world step has used

    def post(self, p: InputPost) -> bool:
        """Take in a post; an older one than already seen (posts may overtake each other) only adds its
        presses and mouse movement. Returns whether it was the newest."""
        with self._lock:
            newest = p.seq > self.seq
            if newest:
                self._held, self.seq = dict(p.held), p.seq
            self._pressed |= p.pressed
            self._pitch += p.pitch
            self._yaw += p.yaw
            return newest

    def release_all(self) -> None:
        """The player left (pointer released, tab hidden): nothing stays held."""
        with self._lock:
            self._held = dict.fromkeys(BUTTONS, 0)

    def take(self) -> dict:
        """The MineRL action of the next step; presses and mouse movement are used up."""
        with self._lock:
            a = {k: int(v or k in self._pressed) for k, v in self._held.items()}
            pitch = max(-CAMERA_LIMIT, min(CAMERA_LIMIT, self._pitch))
            yaw = max(-CAMERA_LIMIT, min(CAMERA_LIMIT, self._yaw))
            self._pitch, self._yaw = self._pitch - pitch, self._yaw - yaw
            if not (math.isfinite(self._pitch) and math.isfinite(self._yaw)):
                self._pitch = self._yaw = 0.0
            self._pressed.clear()
            self.applied_seq = self.seq
        a["camera"] = [pitch, yaw]
        return a
