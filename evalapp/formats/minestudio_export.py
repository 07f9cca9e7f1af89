"""Writing one stored video and its actions as a MineStudio v2 attempt (``minestudio.trajectory`` schema 1).

``<run>/<attempt>/manifest.json`` + ``transitions.jsonl`` and ``<run>/videos/<attempt>.mp4`` (the stored bytes,
copied), laid out and spelled as MineStudio's TrajectoryRecorder and VideoRecorder write them, so that
:func:`evalapp.formats.minestudio.read_attempt` reads back the same actions, task, policy, seed and outcome.
What MineStudio has and a rollout does not keep - the lossless observation files and the reset frame - is not
invented: there is no ``reset.json`` and no ``next_observation``, which is why MineStudio's own reader, which
needs them, does not load these attempts (docs/app-data.md says what is and is not kept).
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from . import info_codec
from .minestudio import ACTION_FORMAT, EVALAPP, EXTRA_BUTTONS, FORMAT, OBSERVATION_FORMAT, SCHEMA_VERSION, native_action
from .trajectory import Trajectory, TrajectoryError


def _write_json(path: Path, value: object) -> None:
    path.write_text(json.dumps(value, ensure_ascii=False, indent=2, allow_nan=False) + "\n", encoding="utf-8")


def _copy_checked(src: Path, dst: Path, sha256: str) -> None:
    """Copy ``src`` and check on the way that its bytes are still those stored (a changed store file is named)."""
    h = hashlib.sha256()
    with open(src, "rb") as f, open(dst, "xb") as g:
        while block := f.read(1 << 20):
            h.update(block)
            g.write(block)
    if h.hexdigest() != sha256:
        raise TrajectoryError(f"stored video {src}: its bytes no longer hash to {sha256} (the store file changed)")


def write_attempt(run_dir: Path, run_id: str, attempt_id: str, case_id: int, v: Any, t: Trajectory,
                  video_file: Path) -> Path:
    """Write video ``v`` with its actions ``t`` as attempt ``attempt_id`` of run ``run_id`` in the folder
    ``run_dir``; returns the attempt folder. ``v`` is the store's row of the video (``ActedVideo``: its id and
    hash, agent, task, seed, episode, outcome, frames and duration), passed in: formats know no store."""
    attempt = run_dir / attempt_id
    attempt.mkdir(parents=True)
    rewards = dict(t.rewards or ())
    with open(attempt / "transitions.jsonl", "w", encoding="utf-8") as f:
        for i, step in enumerate(t.actions):
            action, extra = native_action(step)
            record = {"index": i, "action": action, "reward": float(rewards.get(i, 0.0)), "terminated": False,
                      # a rollout ends when its step budget is spent: MineStudio's truncation
                      "truncated": i == t.steps - 1, "info": info_codec.encode({EXTRA_BUTTONS: extra} if extra else {})}
            f.write(json.dumps(record, allow_nan=False) + "\n")
    journal_sha = hashlib.sha256((attempt / "transitions.jsonl").read_bytes()).hexdigest()
    context = {"run_id": run_id, "case_id": case_id, "attempt_id": attempt_id, "seed": v.seed, "metadata": {
        "task": {"id": v.task, "version": "evalapp", "instruction": v.task_title, "max_episode_steps": t.steps},
        "policy": {"id": v.agent, "revision": None, "processor_revision": None, "codec_revision": None},
        EVALAPP: {"video_id": v.video_id, "agent_kind": v.agent_kind, "episode": v.episode, "level": v.level,
                  "success": v.success, "video_sha256": v.sha256, "actions_sha256": t.sha256,
                  "reset_frame": t.reset_frame, "actions_source": t.source}}}
    total = t.total_reward if t.total_reward is not None else float(sum(rewards.values()))
    outcome = {"context": context, "status": "completed", "num_steps": t.steps, "total_reward": total,
               "terminated": False, "truncated": True, "error": None, "success": v.success,
               "end_reason": "max_steps", "error_type": None}
    fps = round(v.frames / v.duration_s, 6) if v.duration_s > 0 else 20.0
    _write_json(attempt / "manifest.json", {
        "format": FORMAT, "schema_version": SCHEMA_VERSION, "status": "completed",
        "metadata": info_codec.encode({"context": context, "writer": "evalapp"}), "fps": fps,
        "action_format": ACTION_FORMAT, "observation_format": OBSERVATION_FORMAT, "num_transitions": t.steps,
        "outcome": info_codec.encode(outcome), "journal_sha256": journal_sha})
    videos = run_dir / "videos"
    videos.mkdir(exist_ok=True)
    _copy_checked(video_file, videos / f"{attempt_id}.mp4", v.sha256)
    return attempt
