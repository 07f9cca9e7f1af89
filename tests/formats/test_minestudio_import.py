"""`evalapp import` of MineStudio recordings: v1 and v2 folders bring their actions (and v2 its task, policy, seed
and outcome); a changed journal or observation is named and rejected; bad input is a CLI error naming the file,
and what was stored before stays as it was."""
from __future__ import annotations

import json
import pickle

import numpy as np
import pytest
from sqlalchemy import select
from tests.helpers.minestudio import rewrite_manifest, steps, stored_step, v1_episode, v2_attempt
from tests.helpers.rollout import evalapp, store_files

from evalapp.formats import info_codec
from evalapp.store.models import Agent, Video, VideoActions


def _rows(db):
    with db.session() as s:
        out = []
        for v, name, acts in s.execute(select(Video, Agent.name, VideoActions).join(Agent)
                                       .outerjoin(VideoActions, VideoActions.video_id == Video.id).order_by(Video.id)):
            out.append(dict(id=v.id, agent=name, task=v.task_id, seed=v.seed, episode=v.episode, level=v.level,
                            success=v.success, frames=v.frames, sha=v.sha256, source_sha=v.source_sha256,
                            actions=None if acts is None else acts.actions,
                            steps=None if acts is None else acts.steps,
                            reset_frame=None if acts is None else acts.reset_frame,
                            source=None if acts is None else acts.source,
                            rewards=None if acts is None else acts.rewards,
                            total_reward=None if acts is None else acts.total_reward))
        return out


def _state(inst):
    return _rows(inst.db), store_files(inst.video_dir)


def test_v1_folder_imports_with_its_actions(make_instance, tmp_path):
    inst = make_instance()
    folder = tmp_path / "v1" / "GROOT" / "collect_wood"
    acts0, acts1 = steps(32, seed=1), steps(29, seed=2)  # 1.65 s and 1.5 s: over the 1 s minimum
    v1_episode(folder, 0, acts0)
    v1_episode(folder, 1, acts1, seed=5, numpy_style=True)  # buttons saved as one-element lists
    (folder / "episode_1_info.json").write_text("[]")  # other RecordCallback files are left alone
    (folder / "action_3f2a.pkl").write_bytes(pickle.dumps({"attack": 1}))

    r = evalapp(inst.folder, "import", str(tmp_path / "v1"))
    assert r.exit_code == 0, r.output
    assert "imported 2, skipped 0 already present, rejected 1" in r.output
    assert "GROOT/collect_wood/action_3f2a.pkl: pickle data, never loaded" in r.output
    rows = _rows(inst.db)
    assert [(v["agent"], v["task"], v["episode"], v["frames"]) for v in rows] == [
        ("GROOT", "collect_wood", 0, 33), ("GROOT", "collect_wood", 1, 30)]
    assert rows[0]["actions"] == [stored_step(a) for a in acts0]
    assert rows[1]["actions"] == [stored_step(a) for a in acts1]
    assert all(v["reset_frame"] and v["source"] == "minestudio-v1" and v["steps"] == v["frames"] - 1 for v in rows)
    assert all(v["seed"] is None and v["level"] is None and v["rewards"] is None for v in rows)  # v1 has none

    before = _state(inst)
    r = evalapp(inst.folder, "import", str(tmp_path / "v1"))
    assert r.exit_code == 0 and "imported 0, skipped 2 already present" in r.output
    assert _state(inst) == before


def test_v1_actions_reach_a_video_imported_before_them(make_instance, tmp_path):
    inst = make_instance()
    folder = tmp_path / "v1" / "GROOT" / "collect_wood"
    acts = steps(26)
    v1_episode(folder, 0, acts)
    actions = (folder / "episode_0_action.json").read_bytes()
    (folder / "episode_0_action.json").unlink()
    assert evalapp(inst.folder, "import", str(tmp_path / "v1")).exit_code == 0
    assert _rows(inst.db)[0]["actions"] is None
    (folder / "episode_0_action.json").write_bytes(actions)
    r = evalapp(inst.folder, "import", str(tmp_path / "v1"))
    assert r.exit_code == 0 and "skipped 1 already present" in r.output
    assert _rows(inst.db)[0]["actions"] == [stored_step(a) for a in acts]


def test_v2_folder_imports_actions_task_policy_seed_and_outcome(make_instance, tmp_path):
    inst = make_instance()
    run = tmp_path / "runs" / "demo" / "0f3c"
    a1, a2 = steps(30, seed=3), steps(27, seed=4)
    v2_attempt(run, "attempt-a", a1, seed=11, success=True, rewards=[0.0] * 4 + [1.0] + [0.0] * 4 + [2.5] + [0.0] * 20,
               extra={2: ["swapHands"]})
    v2_attempt(run, "attempt-b", a2, policy="STEVE-1(visual)", task="collect_dirt", seed=12, success=False,
               image_seed=9)
    r = evalapp(inst.folder, "import", str(tmp_path / "runs"))
    assert r.exit_code == 0, r.output
    assert "imported 2, skipped 0 already present, rejected 0" in r.output
    by_agent = {v["agent"]: v for v in _rows(inst.db)}
    va, vb = by_agent["VPT(bc)"], by_agent["STEVE-1(visual)"]
    assert (va["task"], va["seed"], va["success"], va["frames"], va["steps"]) == ("collect_wood", 11, True, 31, 30)
    assert (vb["task"], vb["seed"], vb["success"], vb["frames"], vb["steps"]) == ("collect_dirt", 12, False, 28, 27)
    expected = [stored_step(a) for a in a1]
    expected[2]["swapHands"] = 1  # a button MineStudio lacks, carried in the step's info
    assert va["actions"] == expected and vb["actions"] == [stored_step(a) for a in a2]
    assert va["rewards"] == [[4, 1.0], [9, 2.5]] and va["total_reward"] == 3.5 and va["reset_frame"] is True
    assert va["level"] is None  # a MineStudio reward is its task's own, not a rung of our rubric

    before = _state(inst)
    r = evalapp(inst.folder, "import", str(tmp_path / "runs"), "--agent", "GROOT")  # --agent overrides the policy
    assert r.exit_code == 0 and "imported 2" in r.output
    assert {v["agent"] for v in _rows(inst.db)} == {"VPT(bc)", "STEVE-1(visual)", "GROOT"}
    assert _rows(inst.db)[:2] == before[0]


def _good_run(tmp_path, name="runs"):
    run = tmp_path / name / "r1"
    v2_attempt(run, "att", steps(28, seed=6), image_seed=3)
    return run / "att"


def test_corrupted_journal_is_named_and_rejected_and_nothing_stored_is_lost(make_instance, tmp_path):
    inst = make_instance()
    first = tmp_path / "first" / "r0"
    v2_attempt(first, "att", steps(25, seed=8), image_seed=4)
    assert evalapp(inst.folder, "import", str(tmp_path / "first")).exit_code == 0
    before = _state(inst)

    attempt = _good_run(tmp_path)
    journal = attempt / "transitions.jsonl"
    lines = journal.read_text().splitlines(keepends=True)
    lines[3] = lines[3].replace('"forward": 0', '"forward": 1') if '"forward": 0' in lines[3] else \
        lines[3].replace('"forward": 1', '"forward": 0')
    journal.write_text("".join(lines))
    r = evalapp(inst.folder, "import", str(tmp_path / "runs"))
    assert r.exit_code == 1
    assert "r1/att/transitions.jsonl: SHA-256" in r.output and "journal_sha256" in r.output
    assert _state(inst) == before

    attempt = _good_run(tmp_path, "runs2")
    obs = attempt / "observations" / "00000004.npy"
    img = np.load(obs)
    img[0, 0, 0] ^= 1
    np.save(obs, img)
    r = evalapp(inst.folder, "import", str(tmp_path / "runs2"))
    assert r.exit_code == 1 and "r1/att/observations/00000004.npy: SHA-256" in r.output
    assert _state(inst) == before


def _v1(tmp_path, n=25):
    folder = tmp_path / "src" / "GROOT" / "collect_wood"
    v1_episode(folder, 0, steps(n))
    return folder


def _v1_bad_json(tmp_path):
    f = _v1(tmp_path)
    (f / "episode_0_action.json").write_text('[{}, {"forward": 1,,}]')


def _v1_count(tmp_path):
    f = _v1(tmp_path)
    acts = json.loads((f / "episode_0_action.json").read_text())
    (f / "episode_0_action.json").write_text(json.dumps(acts[:-2]))


def _v1_pickled(tmp_path):
    f = _v1(tmp_path)
    (f / "episode_0_action.json").write_bytes(pickle.dumps([{}, {"attack": 1}]))


def _v1_no_reset(tmp_path):
    f = _v1(tmp_path)
    acts = json.loads((f / "episode_0_action.json").read_text())
    (f / "episode_0_action.json").write_text(json.dumps(acts[1:] + [acts[1]]))


def _v1_bad_key(tmp_path):
    f = _v1(tmp_path)
    (f / "episode_0_action.json").write_text(json.dumps([{}] + [{"forwrd": 1, "camera": [0, 0]}] * 25))


def _v2_missing_journal(tmp_path):
    (_good_run(tmp_path, "src") / "transitions.jsonl").unlink()


def _v2_format(tmp_path):
    rewrite_manifest(_good_run(tmp_path, "src"), format="minestudio.dataset")


def _v2_schema(tmp_path):
    rewrite_manifest(_good_run(tmp_path, "src"), schema_version=2)


def _v2_bad_manifest(tmp_path):
    (_good_run(tmp_path, "src") / "manifest.json").write_text('{"format": "minestudio.trajectory", ')


def _v2_missing_video(tmp_path):
    _good_run(tmp_path, "src")
    (tmp_path / "src" / "r1" / "videos" / "att.mp4").unlink()


def _v2_count(tmp_path):
    v2_attempt(tmp_path / "src" / "r1", "att", steps(28), video_frames=28)  # MineStudio's videos have T + 1 frames


def _v2_pickled_observation(tmp_path):
    attempt = _good_run(tmp_path, "src")
    obs = attempt / "observations" / "00000002.npy"
    np.save(obs, np.array([{"x": 1}], dtype=object), allow_pickle=True)
    lines = (attempt / "transitions.jsonl").read_text().splitlines(keepends=True)
    import hashlib

    rec = json.loads(lines[1])
    rec["next_observation"]["sha256"] = hashlib.sha256(obs.read_bytes()).hexdigest()
    lines[1] = json.dumps(rec) + "\n"
    (attempt / "transitions.jsonl").write_text("".join(lines))
    rewrite_manifest(attempt, journal_sha256=hashlib.sha256((attempt / "transitions.jsonl").read_bytes()).hexdigest())


def _v2_interrupted(tmp_path):
    rewrite_manifest(_good_run(tmp_path, "src"), status="interrupted")


@pytest.mark.parametrize("make_bad,message", [
    (_v1_bad_json, "GROOT/collect_wood/episode_0_action.json: malformed JSON (line 1"),
    (_v1_count, "GROOT/collect_wood/episode_0.mp4 actions: 23 actions for a video of 26 frames"),
    (_v1_pickled, "GROOT/collect_wood/episode_0_action.json: pickle data, never loaded"),
    (_v1_no_reset, "episode_0_action.json: the first element must be {}"),
    (_v1_bad_key, "episode_0_action.json element 1: unknown action key 'forwrd'; did you mean 'forward'?"),
    (_v2_missing_journal, "r1/att/transitions.jsonl: missing"),
    (_v2_format, "r1/att/manifest.json: unknown format 'minestudio.dataset'"),
    (_v2_schema, "r1/att/manifest.json: unknown schema_version 2"),
    (_v2_bad_manifest, "r1/att/manifest.json: malformed JSON"),
    (_v2_missing_video, "r1/att: no video (looked for ../videos/att.mp4"),
    (_v2_count, "28 actions for a video of 28 frames (expected 29 frames"),
    (_v2_pickled_observation, "r1/att/observations/00000002.npy: an object array, i.e. pickle data, never loaded"),
    (_v2_interrupted, "r1/att/manifest.json: status 'interrupted'; only completed attempts are imported"),
])
def test_bad_input_is_a_cli_error_naming_the_file(make_instance, tmp_path, make_bad, message):
    inst = make_instance()
    v2_attempt(tmp_path / "ok" / "r0", "kept", steps(24, seed=9), image_seed=8)
    assert evalapp(inst.folder, "import", str(tmp_path / "ok")).exit_code == 0
    before = _state(inst)
    make_bad(tmp_path)
    r = evalapp(inst.folder, "import", str(tmp_path / "src"))
    assert r.exit_code == 1, r.output
    assert message in r.output, r.output
    assert "Traceback" not in r.output
    assert _state(inst) == before


def test_a_minestudio_task_id_we_lack_says_how_to_file_it(make_instance, tmp_path):
    inst = make_instance()
    v2_attempt(tmp_path / "src" / "r1", "att", steps(24), task="collect_wod")
    r = evalapp(inst.folder, "import", str(tmp_path / "src"))
    assert r.exit_code == 1
    assert "r1/att/manifest.json: task 'collect_wod' is not one of this instance's; did you mean 'collect_wood'" \
        in r.output
    assert "(--task names the task to file it under)" in r.output
    r = evalapp(inst.folder, "import", str(tmp_path / "src"), "--task", "collect_wood")
    assert r.exit_code == 0 and "imported 1" in r.output


def test_info_codec_keeps_types_and_refuses_what_it_does_not_know():
    value = {"a": [1, 2.5, None], 3: ("x", True), "arr": np.arange(6, dtype=np.int16).reshape(2, 3)}
    back = info_codec.decode(json.loads(json.dumps(info_codec.encode(value))))
    assert back["a"] == [1, 2.5, None] and back[3] == ("x", True)
    assert back["arr"].dtype == np.int16 and back["arr"].tolist() == [[0, 1, 2], [3, 4, 5]]
    with pytest.raises(ValueError, match="unknown typed value 'pickle'"):
        info_codec.decode({"type": "pickle", "items": []})
    with pytest.raises(ValueError, match="dtype '\\|O'"):
        info_codec.decode({"type": "ndarray", "dtype": "|O", "shape": [1], "data": ""})
