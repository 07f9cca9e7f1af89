"""`evalapp rollout` end to end on real SQLite files and real H.264 files decoded by PyAV."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers.rollout import SIZE, assert_h264, evalapp, make_clip, rollout_rows, store_files

TASKS = "collect_wood,collect_dirt"


def test_two_agents_two_tasks_two_episodes_then_rerun_creates_nothing(inst):
    folder, db = inst
    video_dir = folder / "videos"
    r = evalapp(folder, "rollout", "--agents", "noop,random", "--tasks", TASKS, "--episodes", "2", "--steps", "100",
                "--size", SIZE, "--workers", "2", "--quiet")
    assert r.exit_code == 0, r.output
    assert "made 8 videos" in r.output
    rows = rollout_rows(db)
    assert len(rows) == 8
    assert {(v["agent"], v["task"], v["episode"]) for v in rows} == {
        (a, t, k) for a in ("noop", "random") for t in TASKS.split(",") for k in (0, 1)}
    for v in rows:
        assert v["origin"] == "rollout" and v["frames"] == 100 and v["level"] is not None and v["success"] is not None
        assert_h264(video_dir / v["path"], 100)
    # episode k of a task is the same world for both agents; different episodes are different worlds
    seeds = {(v["task"], v["episode"]): set() for v in rows}
    for v in rows:
        seeds[(v["task"], v["episode"])].add(v["seed"])
    assert all(len(s) == 1 for s in seeds.values())
    assert len({next(iter(s)) for s in seeds.values()}) == 4
    assert store_files(video_dir) == {v["path"] for v in rows}

    before = (store_files(video_dir), [v["id"] for v in rows])
    r = evalapp(folder, "rollout", "--agents", "noop,random", "--tasks", TASKS, "--episodes", "2", "--steps", "100",
                "--size", SIZE, "--quiet")
    assert r.exit_code == 0, r.output
    assert "made 0 videos, skipped 8" in r.output
    assert (store_files(video_dir), [v["id"] for v in rollout_rows(db)]) == before


def test_scripted_same_seed_same_bytes(make_instance, tmp_path):
    """Two fresh instances, the same seed: byte-identical videos; --force remakes the same file."""
    shas = []
    for name in ("a", "b"):
        folder = tmp_path / name
        db = make_instance(folder).db
        r = evalapp(folder, "rollout", "--agents", "scripted", "--tasks", "collect_wood", "--episodes", "2",
                    "--steps", "60", "--size", SIZE, "--seed", "7", "--quiet")
        assert r.exit_code == 0, r.output
        rows = rollout_rows(db)
        shas.append([v["sha"] for v in sorted(rows, key=lambda v: v["episode"])])
        assert [ (folder / "videos" / v["path"]).exists() for v in rows] == [True, True]
        if name == "a":
            r = evalapp(folder, "rollout", "--agents", "scripted", "--tasks", "collect_wood", "--episodes", "1",
                        "--steps", "60", "--size", SIZE, "--seed", "7", "--force", "--quiet")
            assert r.exit_code == 0 and "made 1 videos" in r.output, r.output
            assert [v["sha"] for v in sorted(rollout_rows(db), key=lambda v: v["episode"])] == shas[0]
            assert store_files(folder / "videos") == {v["path"] for v in rollout_rows(db)}
        db.dispose()
    assert shas[0] == shas[1]
    assert shas[0][0] != shas[0][1]  # episode 1 is another world


def test_killed_run_resumes_to_exactly_the_expected_set(inst):
    folder, db = inst
    video_dir = folder / "videos"
    args = ["rollout", "--agents", "noop,random", "--tasks", TASKS, "--episodes", "2", "--steps", "100", "--size", SIZE,
            "--quiet"]
    exe = str(Path(sys.executable).with_name("evalapp"))
    proc = subprocess.Popen([exe, "--instance", str(folder), *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 150
        while len(rollout_rows(db)) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert proc.poll() is None, "the rollout ended before it could be killed"
        time.sleep(0.3)  # in the middle of the next episode
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    killed = rollout_rows(db)
    assert 2 <= len(killed) < 8
    for v in killed:  # what was registered is whole
        assert_h264(video_dir / v["path"], 100)

    r = evalapp(folder, *args)
    assert r.exit_code == 0, r.output
    assert f"skipped {len(killed)}" in r.output
    rows = rollout_rows(db)
    assert len(rows) == 8
    assert len({(v["agent"], v["task"], v["episode"]) for v in rows}) == 8
    assert store_files(video_dir) == {v["path"] for v in rows}, "orphan or missing files"
    assert not [p for p in (video_dir / ".tmp").iterdir() if p.name.startswith("rollout-")]


def test_clean_stray_removes_a_moved_but_unregistered_file(inst):
    """A run killed between moving its file into the store and committing the row leaves a journal: the next
    start removes the file (and the journal); a file that is registered stays."""
    from evalapp.rollout.register import clean_stray

    folder, db = inst
    video_dir = folder / "videos"
    r = evalapp(folder, "rollout", "--agents", "noop", "--tasks", "collect_dirt", "--episodes", "1", "--steps", "20",
                "--size", SIZE, "--quiet")
    assert r.exit_code == 0, r.output
    kept = rollout_rows(db)[0]["path"]
    orphan = video_dir / "ab" / ("ab" + "0" * 62 + ".mp4")
    orphan.parent.mkdir(parents=True, exist_ok=True)
    orphan.write_bytes(b"half")
    dead = 2**22 + 12345  # above the default pid_max: no such process
    tmp = video_dir / ".tmp"
    (tmp / f"rollout-{dead}-aa11.pending").write_text(str(orphan.relative_to(video_dir)))
    (tmp / f"rollout-{dead}-bb22.pending").write_text(kept)
    (tmp / f"rollout-{dead}-cc33.mp4").write_bytes(b"half an encode")
    (tmp / f"rollout-{os.getpid()}-dd44.mp4").write_bytes(b"ours, still being written")
    removed = clean_stray(db, video_dir)
    assert str(orphan.relative_to(video_dir)) in removed
    assert not orphan.exists() and (video_dir / kept).exists()
    assert sorted(p.name for p in tmp.iterdir()) == [f"rollout-{os.getpid()}-dd44.mp4"]


def test_groot_rollout_with_imported_references(inst, groot_checkpoint, tmp_path):
    folder, db = inst
    r = evalapp(folder, "agents", "add", "GROOT-untrained", "--kind", "groot", "--checkpoint", str(groot_checkpoint),
                "--batch", "2", "--cond-scale", "1.5")
    assert r.exit_code == 0, r.output
    for key in ("collect_wood", "bias"):
        clip = make_clip(tmp_path / f"{key}.mp4", frames=40, seed=len(key))
        flag = ["--bias"] if key == "bias" else ["--task", key]
        r = evalapp(folder, "references", "import", str(clip), *flag)
        assert r.exit_code == 0 and "40 frames" in r.output, r.output
    r = evalapp(folder, "references", "list")
    assert "collect_wood" in r.output and "bias" in r.output and "imported" in r.output
    r = evalapp(folder, "rollout", "--agents", "GROOT-untrained", "--tasks", "collect_wood", "--episodes", "2",
                "--steps", "30", "--size", SIZE, "--quiet")
    assert r.exit_code == 0, r.output
    rows = rollout_rows(db)
    assert [(v["agent"], v["episode"], v["frames"]) for v in rows] == [("GROOT-untrained", 0, 30), ("GROOT-untrained", 1, 30)]
    for v in rows:
        assert_h264(folder / "videos" / v["path"], 30)
    from sqlalchemy import select

    from evalapp.store.models import Agent
    with db.session() as s:
        a = s.scalar(select(Agent).where(Agent.name == "GROOT-untrained"))
        assert a.kind == "groot" and a.settings["cond_scale"] == 1.5


@pytest.mark.parametrize("args, message", [
    (["--agents", "nosuch"], "unknown agent 'nosuch'"),
    (["--agents", "scriptd"], "did you mean 'scripted'"),
    (["--agents", "noop", "--tasks", "collect_woood"], "did you mean 'collect_wood'"),
    (["--agents", "noop", "--tasks", "group:colect"], "did you mean 'collect'"),
    (["--agents", "noop", "--tasks", "craft_ladder"], "did you mean 'craft_ladders'"),  # all 30 are implemented
    (["--agents", "noop", "--size", "641x360"], "even"),
])
def test_bad_rollout_arguments_are_one_line_errors(inst, args, message):
    folder, db = inst
    r = evalapp(folder, "rollout", *args, "--episodes", "1", "--steps", "1")  # cheap, should it run by mistake
    assert r.exit_code == 1
    assert message in r.output and "Traceback" not in r.output


def test_agent_files_and_their_errors(inst, groot_checkpoint, tmp_path):
    folder, db = inst
    good = tmp_path / "agents.toml"
    good.write_text(f'[[agents]]\nname = "GROOT-mine"\nkind = "groot"\ncheckpoint = "{groot_checkpoint}"\ncond_scale = 1.0\n'
                    '[[agents]]\nname = "jittery"\nkind = "random"\ncamera_deg = 20\n')
    r = evalapp(folder, "agents", "add", "--file", str(good))
    assert r.exit_code == 0 and "GROOT-mine" in r.output and "jittery" in r.output, r.output
    cases = {
        "kind.toml": ('name = "x"\nkind = "grot"\n', "unknown kind 'grot'"),
        "nockpt.json": ('{"name": "x", "kind": "groot", "checkpoint": "missing.pt"}', "checkpoint missing.pt not found"),
        "typo.toml": ('name = "x"\nkind = "random"\ncamera_dge = 3\n', "did you mean 'camera_deg'"),
        "broken.json": ('{"name": ', "not valid JSON"),
        "agents.yaml": ("name: x", "must end in .toml or .json"),
    }
    for fname, (text, message) in cases.items():
        f = tmp_path / fname
        f.write_text(text)
        r = evalapp(folder, "agents", "add", "--file", str(f))
        assert r.exit_code == 1, (fname, r.output)
        assert str(f) in r.output and message in r.output, (fname, r.output)
    from evalapp.agents.registry import bundled_groot_checkpoint
    r = evalapp(folder, "agents", "add", "G2", "--kind", "groot")  # no checkpoint: the bundled one, if shipped
    if bundled_groot_checkpoint().is_file():
        assert r.exit_code == 0 and str(bundled_groot_checkpoint()) in r.output, r.output
    else:
        assert r.exit_code == 1 and "not found" in r.output and "Traceback" not in r.output, r.output
    # an imported agent (videos only) cannot make rollouts
    from evalapp.store.catalog import get_or_create_agent
    with db.write() as s:
        get_or_create_agent(s, "VPT(bc)", "imported")
    r = evalapp(folder, "rollout", "--agents", "VPT(bc)", "--tasks", "collect_wood")
    assert r.exit_code == 1 and "videos only" in r.output


def test_builtin_vpt_rolls_out_without_reference_videos(inst):
    """VPT(bc) is a built-in agent like GROOT; it is given no reference, so none is made for it."""
    folder, db = inst
    r = evalapp(folder, "rollout", "--agents", "VPT(bc)", "--tasks", "collect_wood", "--episodes", "2", "--steps", "15",
                "--size", SIZE, "--quiet")
    assert r.exit_code == 0, r.output
    rows = rollout_rows(db)
    assert [(v["agent"], v["frames"]) for v in rows] == [("VPT(bc)", 15), ("VPT(bc)", 15)]
    assert all(v["level"] is not None for v in rows)
    assert not list((folder / "references").glob("*.mp4"))
