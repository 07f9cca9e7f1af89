"""Rollouts keep their actions; `evalapp export rollouts --format minestudio` writes them as MineStudio v2 attempts
that `evalapp import` reads back into a fresh instance with the same videos, actions, levels, seeds and agents."""
from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from tests.helpers.rollout import SIZE, evalapp, rollout_rows

from evalapp.media.writer import VideoWriter, parse_size, read_frames
from evalapp.store.models import Video
from evalapp.arena.trajectories import trajectory_of

STEPS = 40


def _rollout(folder):
    r = evalapp(folder, "rollout", "--agents", "scripted,random", "--tasks", "collect_wood", "--episodes", "1",
                "--steps", str(STEPS), "--size", SIZE, "--quiet")
    assert r.exit_code == 0, r.output


@pytest.mark.slow  # ~10 s: every episode is played a second time
def test_stored_actions_replay_to_the_same_video(make_instance, tmp_path):
    from evalapp.agents.filming import ARENA_START
    from evalapp.sim import make_env

    inst = make_instance()
    _rollout(inst.folder)
    for v in rollout_rows(inst.db):
        t = trajectory_of(inst.db, v["id"])
        assert t is not None and t.steps == v["frames"] == STEPS and not t.reset_frame and t.source == "rollout"
        env = make_env(v["task"], seed=v["seed"], render_size=parse_size(SIZE), max_steps=STEPS, start=ARENA_START)
        env.reset()
        w = VideoWriter(tmp_path / f"replay-{v['id']}.mp4")  # rendered at SIZE, stored in the serving format
        total, info = 0.0, {}
        for step in t.actions:  # a stored step is a MineRL action the world takes as it is
            obs, reward, _, _, info = env.step(step)
            w.write(obs["pov"])
            total += reward
        w.close()
        assert hashlib.sha256(w.path.read_bytes()).hexdigest() == v["sha"], f"{v['agent']}: replay differs"
        assert info["level"] == v["level"] and total == t.total_reward


def test_export_then_import_into_a_fresh_instance_gives_the_same_videos_actions_and_levels(make_instance, tmp_path):
    a = make_instance(tmp_path / "a")
    _rollout(a.folder)
    out = tmp_path / "export"
    r = evalapp(a.folder, "export", "rollouts", "--format", "minestudio", "--out", str(out))
    assert r.exit_code == 0, r.output
    assert "wrote 2 MineStudio v2 attempts" in r.output
    run = out / "evalapp-rollouts"
    originals = rollout_rows(a.db)
    for v in originals:
        manifest = json.loads((run / f"video-{v['id']}" / "manifest.json").read_text())
        assert manifest["format"] == "minestudio.trajectory" and manifest["schema_version"] == 1
        assert manifest["num_transitions"] == STEPS and len(manifest["journal_sha256"]) == 64
        assert (run / "videos" / f"video-{v['id']}.mp4").read_bytes() == (a.video_dir / v["path"]).read_bytes()

    b = make_instance(tmp_path / "b")
    r = evalapp(b.folder, "import", str(out))
    assert r.exit_code == 0, r.output
    assert "imported 2, skipped 0 already present, rejected 0" in r.output
    imported = {(v["agent"], v["task"]): v for v in rollout_rows(b.db)}
    for v in originals:
        w = imported[(v["agent"], v["task"])]
        with b.db.session() as s:
            source_sha = s.get(Video, w["id"]).source_sha256
        assert source_sha == v["sha"]  # the very file the rollout stored
        # an import is re-encoded into the serving format (docs/app-data.md), so the pictures are the rollout's
        # up to the generation loss of one more encode
        got, want = read_frames(b.video_dir / w["path"]), read_frames(a.video_dir / v["path"])
        assert got.shape == want.shape and w["path"] != v["path"]
        assert np.abs(got.astype(int) - want.astype(int)).mean() < 3
        assert (w["seed"], w["episode"], w["level"], w["success"], w["frames"]) == \
            (v["seed"], v["episode"], v["level"], v["success"], v["frames"])
        ta, tb = trajectory_of(a.db, v["id"]), trajectory_of(b.db, w["id"])
        assert tb.actions == ta.actions and tb.sha256 == ta.sha256 and tb.reset_frame is False
        assert tb.rewards == ta.rewards and tb.total_reward == ta.total_reward and tb.source == "minestudio-v2"

    again = evalapp(b.folder, "import", str(out))
    assert again.exit_code == 0 and "imported 0, skipped 2 already present" in again.output
    r = evalapp(a.folder, "export", "rollouts", "--format", "minestudio", "--out", str(out))
    assert r.exit_code == 1 and f"{run} already exists" in r.output


def test_export_without_rollouts_says_so(make_instance, tmp_path):
    inst = make_instance()
    r = evalapp(inst.folder, "export", "rollouts", "--out", str(tmp_path / "x"))
    assert r.exit_code == 1 and "no rollout videos with actions to export" in r.output
    assert not (tmp_path / "x" / "evalapp-rollouts").exists()
