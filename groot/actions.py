"""VPT's action space, exactly (openai/Video-Pre-Training lib/actions.py + lib/action_mapping.py).

Why exactly VPT's: GROOT's heads are VPT's heads (8641 joint buttons x 121 joint camera bins), so a policy
trained here speaks the same language as every Minecraft agent the paper compares against, and MineRL
action dicts convert losslessly (up to camera quantisation) in both directions.

Joint button index (VPT's ``CameraHierarchicalMapping``): the product of the groups
hotbar[none, hotbar.1..9] x fore_back[none, forward, back] x left_right[none, left, right]
x sprint_sneak[none, sprint, sneak] x use x drop x attack x jump x camera-meta[none, camera]
= 10*3*3*3*2*2*2*2*2 = 8640 entries, plus one "inventory" entry that excludes everything else: 8641.
(The paper's "8461" is a typo.) Index 0 is the null action. With camera-meta off the camera is its null bin.

Camera: degrees [pitch, yaw], clipped to +-10, mu-law (mu = 10) on the normalised value, 11 bins of size 2
per axis (null bin 5); the joint camera index is ``bin_pitch * 11 + bin_yaw`` (null index 60).
"""
from __future__ import annotations

import itertools
from typing import Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike

ACTION_SPACE_VERSION = "vpt-camera-hierarchical/buttons8641/camera121/mulaw10"

# VPT's Buttons.ALL order: the factored 20-button vector the previous-action embedding reads.
BUTTONS_ALL: tuple[str, ...] = (
    "attack", "back", "forward", "jump", "left", "right", "sneak", "sprint", "use", "drop", "inventory",
    *(f"hotbar.{i}" for i in range(1, 10)),
)
# Every key of a MineRL action dict (ESC, pickItem and swapHands are never produced by the agent: always 0).
MINERL_KEYS: tuple[str, ...] = (
    "ESC", "attack", "back", "camera", "drop", "forward", *(f"hotbar.{i}" for i in range(1, 10)),
    "inventory", "jump", "left", "pickItem", "right", "sneak", "sprint", "swapHands", "use",
)

BUTTON_GROUPS: dict[str, tuple[str, ...]] = {
    "hotbar": ("none", *(f"hotbar.{i}" for i in range(1, 10))),
    "fore_back": ("none", "forward", "back"),
    "left_right": ("none", "left", "right"),
    "sprint_sneak": ("none", "sprint", "sneak"),
    "use": ("none", "use"),
    "drop": ("none", "drop"),
    "attack": ("none", "attack"),
    "jump": ("none", "jump"),
    "camera": ("none", "camera"),
}
BUTTON_COMBINATIONS: list = list(itertools.product(*BUTTON_GROUPS.values())) + ["inventory"]
N_BUTTONS = len(BUTTON_COMBINATIONS)  # 8641
INVENTORY_INDEX = N_BUTTONS - 1
NULL_BUTTON = 0
_COMBINATION_TO_INDEX = {c: i for i, c in enumerate(BUTTON_COMBINATIONS)}

CAMERA_MAXVAL = 10.0
CAMERA_BINSIZE = 2
CAMERA_MU = 10.0
N_CAMERA_BINS = 11
CAMERA_NULL_BIN = N_CAMERA_BINS // 2  # 5
N_CAMERA = N_CAMERA_BINS * N_CAMERA_BINS  # 121
NULL_CAMERA = CAMERA_NULL_BIN * N_CAMERA_BINS + CAMERA_NULL_BIN  # 60

assert N_BUTTONS == 8641 and N_CAMERA == 121 and NULL_CAMERA == 60


# ---------------------------------------------------------------------------------------------- camera
def camera_to_bins(degrees: ArrayLike) -> np.ndarray:
    """Degrees (..., 2) -> bins (..., 2) int, VPT's mu-law quantiser (NumPy rounding, half to even)."""
    x = np.clip(np.asarray(degrees, dtype=np.float64), -CAMERA_MAXVAL, CAMERA_MAXVAL) / CAMERA_MAXVAL
    x = np.sign(x) * np.log1p(CAMERA_MU * np.abs(x)) / np.log1p(CAMERA_MU) * CAMERA_MAXVAL
    return np.round((x + CAMERA_MAXVAL) / CAMERA_BINSIZE).astype(np.int64)


def bins_to_camera(bins: ArrayLike) -> np.ndarray:
    """Bins (..., 2) -> degrees (..., 2) float, the inverse mu-law at the bin centre."""
    v = (np.asarray(bins, dtype=np.float64) * CAMERA_BINSIZE - CAMERA_MAXVAL) / CAMERA_MAXVAL
    return np.sign(v) * (np.power(1.0 + CAMERA_MU, np.abs(v)) - 1.0) / CAMERA_MU * CAMERA_MAXVAL


# ---------------------------------------------------------------------------------------------- lookup tables
def _build_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    factored = np.zeros((N_BUTTONS, len(BUTTONS_ALL)), dtype=np.int8)
    camera_on = np.zeros(N_BUTTONS, dtype=bool)
    for idx, comb in enumerate(BUTTON_COMBINATIONS):
        if comb == "inventory":
            factored[idx, BUTTONS_ALL.index("inventory")] = 1
            continue
        for choice in comb[:-1]:
            if choice != "none":
                factored[idx, BUTTONS_ALL.index(choice)] = 1
        camera_on[idx] = comb[-1] == "camera"
    cam_bins = np.stack(np.divmod(np.arange(N_CAMERA), N_CAMERA_BINS), axis=-1)  # (121, 2) [pitch bin, yaw bin]
    return factored, camera_on, cam_bins


BUTTON_FACTORED, BUTTON_CAMERA_ON, CAMERA_INDEX_BINS = _build_tables()  # (8641, 20) int8, (8641,) bool, (121, 2)
CAMERA_INDEX_DEGREES = bins_to_camera(CAMERA_INDEX_BINS)  # (121, 2) float64


def _group_choice(pressed: Mapping[str, bool], group: str) -> str:
    options = BUTTON_GROUPS[group]
    if group == "fore_back" and pressed["forward"] and pressed["back"]:
        return "none"  # both together count as neither (VPT)
    if group == "left_right" and pressed["left"] and pressed["right"]:
        return "none"
    choice = "none"
    for option in options[1:]:  # the later one wins (e.g. hotbar.1 + hotbar.2 -> hotbar.2)
        if pressed[option]:
            choice = option
    return choice


def env_to_agent(action: Mapping) -> tuple[int, int]:
    """MineRL action dict -> (joint button index, joint camera index). Missing keys count as not pressed."""
    pressed = {b: bool(np.asarray(action.get(b, 0)).item()) for b in BUTTONS_ALL}
    cam_bins = camera_to_bins(np.asarray(action.get("camera", (0.0, 0.0)), dtype=np.float64).reshape(2))
    if pressed["inventory"]:
        return INVENTORY_INDEX, NULL_CAMERA  # inventory excludes everything else, camera included
    camera_is_null = bool(np.all(cam_bins == CAMERA_NULL_BIN))
    key = tuple(_group_choice(pressed, g) for g in BUTTON_GROUPS if g != "camera")
    key = key + ("none" if camera_is_null else "camera",)
    return _COMBINATION_TO_INDEX[key], int(cam_bins[0] * N_CAMERA_BINS + cam_bins[1])


def agent_to_env(button: int, camera: int) -> dict:
    """(joint button index, joint camera index) -> MineRL action dict (all MINERL_KEYS; camera in degrees)."""
    button, camera = int(button), int(camera)
    if not (0 <= button < N_BUTTONS):
        raise ValueError(f"button index {button} outside [0, {N_BUTTONS})")
    if not (0 <= camera < N_CAMERA):
        raise ValueError(f"camera index {camera} outside [0, {N_CAMERA})")
    action = {k: 0 for k in MINERL_KEYS}
    for name, on in zip(BUTTONS_ALL, BUTTON_FACTORED[button]):
        action[name] = int(on)
    if not BUTTON_CAMERA_ON[button]:
        camera = NULL_CAMERA
    action["camera"] = CAMERA_INDEX_DEGREES[camera].astype(np.float32)
    return action


def null_action() -> dict:
    """The MineRL dict of VPT's null action (no key, no camera movement)."""
    return agent_to_env(NULL_BUTTON, NULL_CAMERA)


def is_null(action: Mapping) -> bool:
    """True when the dict maps to VPT's null action (what VPT's BC drops)."""
    return env_to_agent(action) == (NULL_BUTTON, NULL_CAMERA)


# ---------------------------------------------------------------------------------------------- batched
def agent_to_env_batch(buttons: ArrayLike, cameras: ArrayLike) -> list[dict]:
    """Arrays (B,) -> list of B MineRL dicts (vectorised table lookups)."""
    buttons = np.asarray(buttons, dtype=np.int64).reshape(-1)
    cameras = np.asarray(cameras, dtype=np.int64).reshape(-1)
    cameras = np.where(BUTTON_CAMERA_ON[buttons], cameras, NULL_CAMERA)
    fact = BUTTON_FACTORED[buttons]
    degs = CAMERA_INDEX_DEGREES[cameras].astype(np.float32)
    out = []
    for b in range(len(buttons)):
        action = {k: 0 for k in MINERL_KEYS}
        for j, name in enumerate(BUTTONS_ALL):
            action[name] = int(fact[b, j])
        action["camera"] = degs[b]
        out.append(action)
    return out


def env_to_agent_batch(actions: Iterable[Mapping]) -> tuple[np.ndarray, np.ndarray]:
    """List of MineRL dicts -> (buttons (B,), cameras (B,)) int64."""
    pairs = [env_to_agent(a) for a in actions]
    if not pairs:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    b, c = zip(*pairs)
    return np.asarray(b, dtype=np.int64), np.asarray(c, dtype=np.int64)
