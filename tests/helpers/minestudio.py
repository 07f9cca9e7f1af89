"""MineStudio recordings made the way MineStudio's own writers lay them out, for the import tests.

v1 is what ``RecordCallback(record_actions=True)`` leaves: ``episode_<i>.mp4`` (reset frame + one frame per step)
and ``episode_<i>_action.json`` (``{}`` for the reset, then one MineRL action per step). v2 is what the
TrajectoryRecorder and VideoRecorder of MineStudio 2.0 write for one attempt: ``<run>/<attempt>/manifest.json``,
``reset.json``, ``transitions.jsonl``, ``observations/NNNNNNNN.npy`` and ``<run>/videos/<attempt>.mp4``. The typed
info encoding is spelled out here by hand (a mapping is ``{"type": "mapping", "items": [[k, v], ...]}``), not
borrowed from the code under test.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import av
import numpy as np

W, H = 96, 64  # the smallest side at the import limit (evalapp.media.normalise.MIN_SIDE)
MS_BUTTONS = ("attack", "back", "forward", "jump", "left", "right", "sneak", "sprint", "use", "drop", "inventory",
              *(f"hotbar.{i}" for i in range(1, 10)))


def frames(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.integers(0, 255, (n, H, W, 3), dtype=np.uint8)


def write_mp4(path: Path, images: np.ndarray) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(path), "w", format="mp4") as out:
        st = out.add_stream("libx264", rate=20)
        st.width, st.height, st.pix_fmt = W, H, "yuv420p"
        st.codec_context.thread_count = 1
        for img in images:
            for p in st.encode(av.VideoFrame.from_ndarray(img, format="rgb24")):
                out.mux(p)
        for p in st.encode():
            out.mux(p)
    return path


def steps(n: int, seed: int = 0) -> list[dict]:
    """``n`` MineRL actions (as the environment takes them) with a few buttons held and a camera turn."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        a = {"forward": int(rng.random() < 0.7), "attack": int(rng.random() < 0.3), "jump": int(rng.random() < 0.1),
             "camera": [round(float(rng.uniform(-10, 10)), 3), round(float(rng.uniform(-10, 10)), 3)]}
        out.append(a)
    return out


def stored_step(a: dict) -> dict:
    """What evalapp stores for a MineRL action: camera and the buttons held."""
    return {"camera": [float(a["camera"][0]), float(a["camera"][1])], **{k: 1 for k, v in a.items()
                                                                         if k != "camera" and v}}


def v1_episode(folder: Path, i: int, actions: list[dict], seed: int = 0, numpy_style: bool = False) -> Path:
    """``episode_<i>.mp4`` with len(actions) + 1 frames and its ``episode_<i>_action.json``."""
    write_mp4(folder / f"episode_{i}.mp4", frames(len(actions) + 1, seed))
    entries = [{}]
    for a in actions:  # RecordCallback dumps the env's action dict; NumPy values become lists
        e = {k: ([v] if numpy_style and k != "camera" else v) for k, v in a.items()}
        entries.append(e)
    (folder / f"episode_{i}_action.json").write_text(json.dumps(entries))
    return folder / f"episode_{i}.mp4"


def _m(d: dict) -> dict:
    """MineStudio's typed encoding of a mapping (recursively; lists as typed lists)."""
    def enc(v):
        if isinstance(v, dict):
            return _m(v)
        if isinstance(v, (list, tuple)):
            return {"type": "tuple" if isinstance(v, tuple) else "list", "items": [enc(x) for x in v]}
        return v
    return {"type": "mapping", "items": [[k, enc(v)] for k, v in d.items()]}


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def v2_attempt(run: Path, attempt_id: str, actions: list[dict], *, task: str = "collect_wood",
               policy: str = "VPT(bc)", seed: int = 7, success: bool = True, rewards: list[float] | None = None,
               extra: dict[int, list[str]] | None = None, video_frames: int | None = None,
               image_seed: int = 0) -> Path:
    """One completed attempt of ``len(actions)`` transitions; returns its folder. ``extra[step]`` puts buttons
    MineStudio lacks into that step's info; ``video_frames`` makes a video of another length than T + 1."""
    attempt = run / attempt_id
    (attempt / "observations").mkdir(parents=True)
    imgs = frames(len(actions) + 1, image_seed)

    def frame(i: int) -> dict:
        p = attempt / "observations" / f"{i:08d}.npy"
        np.save(p, imgs[i], allow_pickle=False)
        return {"path": f"observations/{i:08d}.npy", "sha256": _sha(p)}

    (attempt / "reset.json").write_text(json.dumps({"observation": frame(0), "info": _m({})}, indent=2))
    rewards = rewards or [0.0] * len(actions)
    with open(attempt / "transitions.jsonl", "w") as f:
        for i, a in enumerate(actions):
            buttons = {b: int(a.get(b, 0)) for b in MS_BUTTONS}
            info = {"evalapp.extra_buttons": (extra or {})[i]} if i in (extra or {}) else {}
            rec = {"index": i, "action": {"buttons": buttons, "camera": list(a["camera"])}, "reward": rewards[i],
                   "terminated": False, "truncated": i == len(actions) - 1, "info": _m(info),
                   "next_observation": frame(i + 1)}
            f.write(json.dumps(rec) + "\n")
    context = {"run_id": run.name, "case_id": 0, "attempt_id": attempt_id, "seed": seed, "metadata": {
        "suite": {"id": "fixture", "version": "1"},
        "task": {"id": task, "version": "1", "instruction": "chop a tree", "initialization": [], "rewards": [],
                 "success": [], "failure": [], "max_episode_steps": len(actions)},
        "repeat": 0, "policy": {"id": policy, "revision": None, "processor_revision": None, "codec_revision": None},
        "deterministic": True, "policy_rng": "caller-managed"}}
    outcome = {"context": context, "status": "completed", "num_steps": len(actions), "total_reward": sum(rewards),
               "terminated": False, "truncated": True, "error": None, "success": success,
               "end_reason": "max_steps", "error_type": None}
    manifest = {"format": "minestudio.trajectory", "schema_version": 1, "status": "completed",
                "metadata": _m({"context": context, "minestudio_version": "2.0.0a2"}), "fps": 20.0,
                "action_format": "minecraft-native-v1", "observation_format": "rgb-uint8-hwc-v1",
                "num_transitions": len(actions), "outcome": _m(outcome),
                "journal_sha256": _sha(attempt / "transitions.jsonl"), "reset_sha256": _sha(attempt / "reset.json")}
    (attempt / "manifest.json").write_text(json.dumps(manifest, indent=2))
    n = len(actions) + 1 if video_frames is None else video_frames
    write_mp4(run / "videos" / f"{attempt_id}.mp4", imgs[:n] if n <= len(imgs) else frames(n, image_seed))
    return attempt


def rewrite_manifest(attempt: Path, **changes) -> None:
    path = attempt / "manifest.json"
    m = json.loads(path.read_text())
    m.update(changes)
    path.write_text(json.dumps(m, indent=2))
