"""Reading MineStudio's recordings (files only, no SQL): v1 action files and v2 trajectory attempts.

v1 (``RecordCallback(record_actions=True)``): ``episode_<i>.mp4`` beside ``episode_<i>_action.json``, a JSON
array with one MineRL action per video frame, the first ``{}`` for the reset frame. v2 (``minestudio.trajectory``
schema 1): ``<run>/<attempt>/manifest.json`` + ``transitions.jsonl`` (+ ``reset.json``, ``observations/*.npy``)
and the video ``<run>/videos/<attempt>.mp4``. Every SHA-256 a manifest gives is checked (journal, reset file,
each observation); observation files are checked by their NPY header and never unpickled, and pickle files
(MineStudio's Ray recorder writes ``action_<uuid>.pkl``) are refused by name. See docs/app-data.md.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from . import info_codec
from .trajectory import Trajectory, TrajectoryError, compact_action, sparse_rewards

FORMAT, SCHEMA_VERSION = "minestudio.trajectory", 1
ACTION_FORMAT, OBSERVATION_FORMAT = "minecraft-native-v1", "rgb-uint8-hwc-v1"
# MineStudio v2's complete button set; our world's other three (ESC, pickItem, swapHands) travel in a step's info
NATIVE_BUTTONS = ("attack", "back", "forward", "jump", "left", "right", "sneak", "sprint", "use", "drop",
                  "inventory", *(f"hotbar.{i}" for i in range(1, 10)))
EXTRA_BUTTONS = "evalapp.extra_buttons"
EVALAPP = "evalapp"  # our own block in a manifest's case metadata (level, episode, video hash, ...)
PICKLE_SUFFIXES = {".pkl", ".pickle"}


def pickle_refusal(name: str) -> str:
    return (f"{name}: pickle data, never loaded (unpickling an untrusted file can run any code); MineStudio's "
            "RecordCallback(record_actions=True) writes the actions as episode_<i>_action.json instead")


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(1 << 20):
            h.update(block)
    return h.hexdigest()


def _json_file(path: Path, name: str) -> Any:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise TrajectoryError(f"{name}: missing") from None
    except OSError as e:
        raise TrajectoryError(f"{name}: cannot read: {e.strerror or e}") from None
    if data[:1] == b"\x80":  # the first byte of every pickle since protocol 2; never a JSON text
        raise TrajectoryError(pickle_refusal(name))
    try:
        return json.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise TrajectoryError(f"{name}: not UTF-8 text, so not JSON") from None
    except json.JSONDecodeError as e:
        raise TrajectoryError(f"{name}: malformed JSON (line {e.lineno}, column {e.colno}: {e.msg})") from None


def _step(action: dict, where: str) -> dict:
    try:
        return compact_action(action)
    except ValueError as e:
        raise TrajectoryError(f"{where}: {e}") from None


# ---------------------------------------------------------------------------------------------- v1

def _v1_action(entry: object, where: str) -> dict:
    if not isinstance(entry, dict):
        raise TrajectoryError(f"{where}: an action must be a JSON object, got {type(entry).__name__}")
    if "buttons" in entry and not isinstance(entry["buttons"], dict):
        raise TrajectoryError(f"{where}: an agent-form action (VPT button and camera indices) is not read; "
                              "record the environment's MineRL actions")
    if isinstance(entry.get("buttons"), dict):  # the v2 native spelling, accepted here too
        return _native_step(entry, {}, where)
    action = {}
    for key, value in entry.items():
        if key != "camera" and isinstance(value, list) and len(value) == 1:
            value = value[0]  # MineStudio saves NumPy scalars of shape (1,) as one-element lists
        if key == "camera" and isinstance(value, list) and len(value) == 1 and isinstance(value[0], list):
            value = value[0]
        action[key] = value
    return _step(action, where)


def read_v1_actions(path: Path, name: str) -> Trajectory:
    """The actions of ``episode_<i>_action.json`` (``name``: how messages call the file)."""
    if path.suffix.lower() in PICKLE_SUFFIXES:
        raise TrajectoryError(pickle_refusal(name))
    data = _json_file(path, name)
    if not isinstance(data, list):
        raise TrajectoryError(f"{name}: expected a JSON array of actions, got a JSON {type(data).__name__}")
    if not data or data[0] != {}:
        raise TrajectoryError(f"{name}: the first element must be {{}} (MineStudio's entry for the reset frame)")
    steps = tuple(_v1_action(a, f"{name} element {i}") for i, a in enumerate(data[1:], start=1))
    return Trajectory(steps, "minestudio-v1", reset_frame=True)


# ---------------------------------------------------------------------------------------------- v2 actions

def native_action(step: dict) -> tuple[dict, list[str]]:
    """A stored step as MineStudio's ``{"buttons": {all 20}, "camera": [pitch, yaw]}`` and our buttons it lacks."""
    buttons = {b: int(step.get(b, 0)) for b in NATIVE_BUTTONS}
    extra = sorted(k for k in step if k != "camera" and k not in buttons)
    return {"buttons": buttons, "camera": [float(c) for c in step["camera"]]}, extra


def _native_step(action: object, info: dict, where: str) -> dict:
    if not isinstance(action, dict) or set(action) != {"buttons", "camera"} or not isinstance(action["buttons"], dict):
        raise TrajectoryError(f"{where}: action must be {{\"buttons\": {{...}}, \"camera\": [pitch, yaw]}}")
    extra = info.get(EXTRA_BUTTONS, [])
    if not isinstance(extra, list) or not all(isinstance(b, str) for b in extra):
        raise TrajectoryError(f"{where}: info {EXTRA_BUTTONS!r} must be a list of button names")
    return _step({**action["buttons"], **dict.fromkeys(extra, 1), "camera": action["camera"]}, where)


# ---------------------------------------------------------------------------------------------- v2 attempts

@dataclass(frozen=True)
class Recording:
    """One v2 attempt read and checked: where its video is and what the manifest says about it."""

    label: str  # the attempt folder, relative to what is imported
    video: Path
    agent: Optional[str]  # the policy id
    task: Optional[str]
    seed: Optional[int]
    episode: Optional[int]
    level: Optional[int]
    success: Optional[bool]
    trajectory: Trajectory
    video_sha256: Optional[str]  # what the writer says the video's bytes hash to (our exports say it)


def find_manifests(path: Path) -> list[Path]:
    """The ``manifest.json`` files of v2 attempts under ``path`` (or ``path`` itself); hidden folders skipped."""
    if path.is_file():
        return [path] if path.name == "manifest.json" else []
    if not path.is_dir():
        return []
    return sorted(p for p in path.rglob("manifest.json")
                  if p.is_file() and not any(part.startswith(".") for part in p.relative_to(path).parts))


def _mapping(value: object, where: str) -> dict:
    if not isinstance(value, dict):
        raise TrajectoryError(f"{where} must be a mapping")
    return value


def _decoded(value: object, where: str) -> dict:
    try:
        return _mapping(info_codec.decode(value, where), where)
    except ValueError as e:
        raise TrajectoryError(str(e)) from None


def _check_npy(path: Path, name: str) -> None:
    """An observation must be a uint8 (H, W, 3) NPY array: read from the header only, so nothing is unpickled."""
    try:
        with open(path, "rb") as f:
            version = np.lib.format.read_magic(f)
            readers = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
            if version not in readers:
                raise ValueError(f"NPY version {version[0]}.{version[1]} is not read")
            shape, _, dtype = readers[version](f)
    except (ValueError, OSError) as e:
        raise TrajectoryError(f"{name}: not an NPY array ({e})") from None
    if dtype.hasobject:
        raise TrajectoryError(f"{name}: an object array, i.e. pickle data, never loaded")
    if dtype != np.uint8 or len(shape) != 3 or shape[2] != 3:
        raise TrajectoryError(f"{name}: expected a uint8 (H, W, 3) RGB frame, got {dtype} {shape}")


def _frame(ref: object, attempt: Path, rel: str, where: str) -> None:
    if not isinstance(ref, dict) or not isinstance(ref.get("path"), str) or not isinstance(ref.get("sha256"), str):
        raise TrajectoryError(f"{where}: an observation must be {{\"path\", \"sha256\"}}")
    path = (attempt / ref["path"]).resolve()
    if not path.is_relative_to(attempt.resolve()):
        raise TrajectoryError(f"{where}: observation path {ref['path']!r} leaves the attempt folder")
    name = f"{rel}/{ref['path']}"
    if not path.is_file():
        raise TrajectoryError(f"{name}: missing (named by {where})")
    if path.suffix.lower() in PICKLE_SUFFIXES:
        raise TrajectoryError(pickle_refusal(name))
    actual = _sha256(path)
    if actual != ref["sha256"]:
        raise TrajectoryError(f"{name}: SHA-256 {actual[:16]}... does not match {ref['sha256'][:16]}... given by {where}")
    _check_npy(path, name)


def _journal(attempt: Path, rel: str, manifest: dict, terminal: bool) -> tuple[list[dict], list[float], bool]:
    journal, name = attempt / "transitions.jsonl", f"{rel}/transitions.jsonl"
    if not journal.is_file():
        raise TrajectoryError(f"{name}: missing")
    expected = manifest.get("journal_sha256")
    if not isinstance(expected, str):
        raise TrajectoryError(f"{rel}/manifest.json: no journal_sha256 (the journal cannot be checked)")
    actual = _sha256(journal)
    if actual != expected:
        raise TrajectoryError(f"{name}: SHA-256 {actual[:16]}... does not match the manifest's journal_sha256 "
                              f"{expected[:16]}... (the journal was changed or cut short after it was written)")
    steps, rewards, boundary = [], [], False
    with open(journal, encoding="utf-8", errors="replace") as f:
        for n, line in enumerate(f, start=1):
            where = f"{name} line {n}"
            if boundary:
                raise TrajectoryError(f"{where}: a transition after the episode ended")
            try:
                item = _mapping(json.loads(line), where)
            except json.JSONDecodeError as e:
                raise TrajectoryError(f"{where}: malformed JSON ({e.msg})") from None
            if item.get("index") != n - 1:
                raise TrajectoryError(f"{where}: index {item.get('index')!r}, expected {n - 1}")
            reward = item.get("reward")
            if isinstance(reward, bool) or not isinstance(reward, (int, float)) or not math.isfinite(reward):
                raise TrajectoryError(f"{where}: reward must be a finite number, got {reward!r}")
            if type(item.get("terminated")) is not bool or type(item.get("truncated")) is not bool:
                raise TrajectoryError(f"{where}: terminated and truncated must be true or false")
            info = _decoded(item.get("info", {"type": "mapping", "items": []}), f"{where} info")
            steps.append(_native_step(item.get("action"), info, where))
            rewards.append(float(reward))
            if "next_observation" in item:
                _frame(item["next_observation"], attempt, rel, where)
            boundary = item["terminated"] or item["truncated"]
    if manifest.get("num_transitions") != len(steps):
        raise TrajectoryError(f"{rel}/manifest.json: num_transitions {manifest.get('num_transitions')!r}, "
                              f"but {name} has {len(steps)}")
    if terminal and steps and not boundary:
        raise TrajectoryError(f"{name}: a completed attempt must end with a terminated or truncated transition")
    return steps, rewards, boundary


def _whole(value: object, where: str, label: str) -> Optional[int]:
    if value is None:
        return None
    if type(value) is not int or value < 0:
        raise TrajectoryError(f"{label}: {where} must be a whole number >= 0, got {value!r}")
    return value


def read_attempt(manifest_path: Path, root: Path) -> Recording:
    """Read and check one v2 attempt (its manifest at ``manifest_path``; names relative to ``root``)."""
    attempt = manifest_path.parent
    rel = str(attempt.relative_to(root)) if attempt != root and attempt.is_relative_to(root) else attempt.name
    mname = f"{rel}/manifest.json"
    manifest = _mapping(_json_file(manifest_path, mname), mname)
    if manifest.get("format") != FORMAT:
        raise TrajectoryError(f"{mname}: unknown format {manifest.get('format')!r} (evalapp reads {FORMAT!r})")
    if manifest.get("schema_version") != SCHEMA_VERSION:
        raise TrajectoryError(f"{mname}: unknown schema_version {manifest.get('schema_version')!r} "
                              f"(evalapp reads {FORMAT} schema_version {SCHEMA_VERSION})")
    for key, known in (("action_format", ACTION_FORMAT), ("observation_format", OBSERVATION_FORMAT)):
        if manifest.get(key, known) != known:
            raise TrajectoryError(f"{mname}: unknown {key} {manifest.get(key)!r} (evalapp reads {known!r})")
    status = manifest.get("status")
    if status != "completed":
        raise TrajectoryError(f"{mname}: status {status!r}; only completed attempts are imported")
    if "reset_sha256" in manifest or (attempt / "reset.json").exists():
        _reset(attempt, rel, manifest)
    steps, rewards, _ = _journal(attempt, rel, manifest, terminal=True)
    metadata = _decoded(manifest.get("metadata"), f"{mname} metadata")
    outcome = _decoded(manifest.get("outcome"), f"{mname} outcome")
    context = _mapping(metadata.get("context", {}), f"{mname} metadata.context")
    case = _mapping(context.get("metadata", {}), f"{mname} metadata.context.metadata")
    ours = _mapping(case.get(EVALAPP, {}), f"{mname} metadata.context.metadata.{EVALAPP}")
    if outcome.get("status") != status or outcome.get("num_steps") != len(steps):
        raise TrajectoryError(f"{mname}: outcome says {outcome.get('num_steps')!r} steps ({outcome.get('status')!r}), "
                              f"the journal has {len(steps)} ({status!r})")
    success = outcome.get("success")
    if success is not None and type(success) is not bool:
        raise TrajectoryError(f"{mname}: outcome success must be true, false or null, got {success!r}")
    total = outcome.get("total_reward")
    if total is not None and (isinstance(total, bool) or not isinstance(total, (int, float))):
        raise TrajectoryError(f"{mname}: outcome total_reward must be a number, got {total!r}")
    reset_frame = ours.get("reset_frame", True)
    if type(reset_frame) is not bool:
        raise TrajectoryError(f"{mname}: {EVALAPP}.reset_frame must be true or false")
    attempt_id = context.get("attempt_id") if isinstance(context.get("attempt_id"), str) else attempt.name
    video = _video(attempt, attempt_id, rel)
    sha = ours.get("video_sha256")
    if sha is not None and _sha256(video) != sha:
        raise TrajectoryError(f"{_rel(video, root)}: SHA-256 does not match the manifest's {EVALAPP}.video_sha256")
    task, policy = case.get("task"), case.get("policy")
    return Recording(
        label=rel, video=video,
        agent=policy.get("id") if isinstance(policy, dict) and isinstance(policy.get("id"), str) else None,
        task=task.get("id") if isinstance(task, dict) and isinstance(task.get("id"), str) else None,
        seed=_whole(context.get("seed"), "metadata.context.seed", mname),
        episode=_whole(ours.get("episode"), f"{EVALAPP}.episode", mname),
        level=_whole(ours.get("level"), f"{EVALAPP}.level", mname), success=success,
        trajectory=Trajectory(tuple(steps), "minestudio-v2", reset_frame, sparse_rewards(rewards),
                              None if total is None else float(total)),
        video_sha256=sha if isinstance(sha, str) else None)


def _rel(path: Path, root: Path) -> str:
    return str(path.relative_to(root)) if path.is_relative_to(root) else str(path)


def _reset(attempt: Path, rel: str, manifest: dict) -> None:
    path, name = attempt / "reset.json", f"{rel}/reset.json"
    if not path.is_file():
        raise TrajectoryError(f"{name}: missing (the manifest gives its reset_sha256)")
    expected = manifest.get("reset_sha256")
    if expected is not None and _sha256(path) != expected:
        raise TrajectoryError(f"{name}: SHA-256 does not match the manifest's reset_sha256")
    reset = _mapping(_json_file(path, name), name)
    if "observation" in reset:
        _frame(reset["observation"], attempt, rel, name)


def _video(attempt: Path, attempt_id: str, rel: str) -> Path:
    """MineStudio's VideoRecorder writes ``<run>/videos/<attempt>.mp4``; an attempt folder of its own may hold it."""
    places = [attempt.parent / "videos" / f"{attempt_id}.mp4", attempt / "videos" / f"{attempt_id}.mp4"]
    for p in places:
        if p.is_file():
            return p
    raise TrajectoryError(f"{rel}: no video (looked for ../videos/{attempt_id}.mp4 and videos/{attempt_id}.mp4)")
