"""The `evalapp` command end to end on real instance folders: errors are one line, never a traceback."""
from __future__ import annotations

import csv
import io
import json
import sqlite3
from pathlib import Path

import numpy as np

from evalapp.cli import main
from evalapp.store.db import Database
from tests.helpers.cli import instance_db, run
from tests.helpers.rows import add_judgments
from tests.helpers.videos import corrupt, decode, encode, h264_with_metadata, opencv_mp4v


def test_init_twice_and_bad_task_file(inst, tmp_path):
    out = run("--instance", str(inst), "init").output
    assert "30 tasks (30 added" in out and "study 'default' created" in out
    out = run("--instance", str(inst), "init").output
    assert "30 tasks (0 added, 0 updated)" in out and "study 'default' present" in out
    bad = tmp_path / "mine.json"
    bad.write_text(json.dumps({"tasks": [{"id": "ride_pig", "group": "tools", "title": "Ride", "description": "D",
                                          "rubric": ["a", "b"]}]}))
    res = run("init", "--tasks", str(bad), ok=False)
    assert f"Error: {bad}: task 'ride_pig': field 'group'" in res.output and "did you mean 'tool'" in res.output
    bad.write_text(json.dumps({"tasks": [{"id": "ride_pig", "group": "tool", "title": "Ride", "description": "D",
                                          "rubric": ["a", "b"]}]}))
    assert "31 tasks (1 added" in run("init", "--tasks", str(bad)).output


def test_commands_refuse_an_uninitialised_database(inst):
    res = run("agents", "list", ok=False)
    assert "is empty; run `evalapp init` first" in res.output


def test_a_fresh_instance_lists_the_builtin_agents_with_their_kind_and_files(inst, tmp_path):
    from evalapp.agents.registry import BUILTIN, BUNDLED_FILES

    run("init")
    rows = json.loads(run("agents", "list", "--format", "json").output)
    assert [r["name"] for r in rows] == sorted(BUILTIN)
    by = {r["name"]: r for r in rows}
    for name, kind in BUILTIN.items():
        assert by[name]["kind"] == kind and by[name]["builtin"] and by[name]["id"] is None
        if name in BUNDLED_FILES:
            assert Path(by[name]["files"]).name == BUNDLED_FILES[name] and Path(by[name]["files"]).is_file()
        else:
            assert by[name]["files"] is None
    table = run("agents", "list").output
    assert "groot-small-skillforge.pt" in table and "scripted" in table and "(none)" not in table
    h264_with_metadata(tmp_path / "src" / "GROOT" / "collect_wood" / "episode_1.mp4", "GROOT", seed=1)
    run("import", str(tmp_path / "src"))
    rows = json.loads(run("agents", "list", "--format", "json").output)
    groot = [r for r in rows if r["name"] == "GROOT"]
    assert len(groot) == 1 and groot[0]["id"] is not None and groot[0]["videos"] == 1 and groot[0]["builtin"]


def test_fresh_instance_has_an_empty_leaderboard_and_plots(inst, tmp_path):
    run("init")
    board = json.loads(run("leaderboard", "--format", "json").output)
    assert board["agents"] == [] and board["judgments"] == 0 and "no agents yet" in board["anchor"]["note"]
    assert "no agents yet" in run("leaderboard").output
    assert len(run("plot", "--out", str(tmp_path / "p")).output.split()) == 3
    assert run("export", "judgments").output.startswith("judgment_id,assignment_id,study,task")


def test_import_list_and_errors(inst, tmp_path):
    run("init")
    src = tmp_path / "src"
    h264_with_metadata(src / "GROOT" / "collect_wood" / "episode_1.mp4", "GROOT", seed=1)
    opencv_mp4v(src / "VPT(bc)" / "collect_wood" / "episode_1.mp4")
    corrupt(src / "VPT(bc)" / "collect_wood" / "episode_2.mp4")
    out = run("import", str(src)).output  # some rejected, some imported: success
    assert "imported 2, skipped 0 already present, rejected 1" in out
    assert "rejected VPT(bc)/collect_wood/episode_2.mp4: not a decodable video" in out
    files = sorted(p for p in (inst / "videos").rglob("*.mp4"))
    out = run("import", str(src)).output
    assert "imported 0, skipped 2 already present, rejected 1" in out
    assert sorted(p for p in (inst / "videos").rglob("*.mp4")) == files

    vids = json.loads(run("videos", "list", "--format", "json").output)
    assert {(v["agent"], v["codec"], v["frames"], v["episode"]) for v in vids} == {
        ("GROOT", "h264", 20, 1), ("VPT(bc)", "h264", 20, 1)}
    table = run("agents", "list").output
    assert "GROOT" in table and "imported" in table

    res = run("import", str(src / "GROOT" / "collect_wood" / "episode_1.mp4"), "--agent", "X", "--task", "colect_wood",
              ok=False)
    assert "unknown task 'colect_wood'; did you mean 'collect_wood'" in res.output
    res = run("import", str(tmp_path / "nothing-here"), ok=False)
    assert f"Error: {tmp_path / 'nothing-here'}: no such file or folder" in res.output
    res = run("import", str(src / "VPT(bc)" / "collect_wood" / "episode_2.mp4"), "--agent", "A", "--task",
              "collect_wood", ok=False)  # everything failed -> exit 1
    assert "rejected 1" in res.output and "episode_2.mp4" in res.output
    mp4v = opencv_mp4v(tmp_path / "cv.mp4", seed=9)
    res = run("import", str(mp4v), "--agent", "A", "--task", "collect_dirt", "--no-transcode", ok=False)
    assert ("cv.mp4: the video is mpeg4 96x64 at 20 fps, not the serving format (H.264 640x360 at 20 fps); "
            "import without --no-transcode to convert it") in res.output
    tiny = encode(tmp_path / "tiny.mp4", [np.zeros((2, 2, 3), np.uint8)] * 20)  # the 2x2 video
    res = run("import", str(tiny), "--agent", "A", "--task", "collect_dirt", ok=False)
    assert "rejected tiny.mp4: the video is 2x2; accepted are 64 to 1920 px per side" in res.output


def test_leaderboard_export_plot_backup(inst, tmp_path, database):
    run("init")
    db = instance_db(inst)
    seq = [("VPT(bc)", "GROOT", "right", "collect_wood"), ("STEVE-1(visual)", "VPT(bc)", "left", "build_pillar"),
           ("GROOT", "STEVE-1(visual)", "tie", "build_pillar"), ("GROOT", "VPT(bc)", "left", "collect_dirt"),
           ("STEVE-1(visual)", "GROOT", "right", "collect_wood")]
    ids = add_judgments(db, seq)
    board = json.loads(run("leaderboard", "--format", "json", "--bootstrap", "50").output)
    assert board["anchor"] == {**board["anchor"], "agent": "VPT(bc)", "rating": 1500.0}
    for row in board["agents"]:
        assert {"name", "elo", "trueskill_mu", "trueskill_sigma", "games", "wins", "losses", "ties"} <= set(row)
    assert {r["name"]: r["elo"] for r in board["agents"]}["VPT(bc)"] == 1500.0
    assert {r["name"]: r["games"] for r in board["agents"]} == {"GROOT": 4, "VPT(bc)": 3, "STEVE-1(visual)": 3}
    for fmt, marker in [("table", "Anchor: VPT(bc) = 1500"), ("markdown", "| GROOT |"), ("csv", "name,elo"),
                        ("latex", r"\begin{tabular}")]:
        assert marker in run("leaderboard", "--format", fmt, "--bootstrap", "0").output
    g = json.loads(run("leaderboard", "--group", "build", "--format", "json", "--bootstrap", "0").output)
    assert g["judgments"] == 2
    assert "unknown task group 'bild'; did you mean 'build'" in run("leaderboard", "--group", "bild", ok=False).output
    assert "unknown study 'nope'" in run("leaderboard", "--study", "nope", ok=False).output
    gone = json.loads(run("leaderboard", "--anchor", "HUMAN", "--format", "json", "--bootstrap", "0").output)
    assert "HUMAN" in gone["anchor"]["note"] and gone["anchor"]["agent"] != "HUMAN"

    out = tmp_path / "exp" / "j.csv"
    run("export", "judgments", "--out", str(out))
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert [int(r["judgment_id"]) for r in rows] == ids
    assert [r["agent_left"] for r in rows] == [s[0] for s in seq] and rows[0]["winner"] == "GROOT"
    jl = run("export", "judgments", "--format", "jsonl").output.splitlines()
    assert [json.loads(x)["agent_right"] for x in jl] == [s[1] for s in seq]

    pdir = tmp_path / "plots"
    listed = run("plot", "--out", str(pdir)).output.split()
    assert sorted(Path(p).name for p in listed) == ["elo_history.png", "ratings.png", "win_rates.png"]
    import matplotlib.image as mpimg

    for p in listed:
        assert Path(p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        img = mpimg.imread(p)
        assert img.shape[0] > 100 and img.shape[1] > 100 and img.std() > 0.01  # not blank

    backup = tmp_path / "bk" / "copy.db"
    out = run("db", "backup", str(backup)).output
    if database.is_postgres:  # pg_dump's archive, restored into a fresh database by pg_restore
        assert "pg_dump custom format" in out
        _restore_and_count(database, backup)
    else:
        assert "pages" in out
        with sqlite3.connect(backup) as c:
            assert c.execute("select count(*) from judgment").fetchone()[0] == 5
            assert c.execute("select count(*) from task").fetchone()[0] == 30
            assert c.execute("pragma integrity_check").fetchone()[0] == "ok"
    db.dispose()


def _restore_and_count(database, archive):
    import subprocess

    from sqlalchemy import func, select

    from evalapp.store.models import Judgment, Task

    server = database.server
    url = database.url(archive.parent / "restored")
    libpq = url.replace("postgresql+psycopg://", "postgresql://")
    res = subprocess.run([str(server.bindir / "pg_restore"), "--no-owner", f"--dbname={libpq}", str(archive)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    restored = Database(url)
    with restored.session() as s:
        assert s.scalar(select(func.count(Judgment.id))) == 5 and s.scalar(select(func.count(Task.id))) == 30
    restored.dispose()


def test_backup_refuses_other_databases_and_names_a_failed_dump(inst, monkeypatch, tmp_path):
    monkeypatch.setenv("EVALAPP_DATABASE_URL", "mysql://u:secret@db.example/arena")
    res = run("db", "backup", str(tmp_path / "x.db"), ok=False)
    assert "copies SQLite and PostgreSQL databases only" in res.output and "secret" not in res.output
    assert not (tmp_path / "x.db").exists()
    # a PostgreSQL server that is not there: pg_dump's own reason, one line, the password masked
    monkeypatch.setenv("EVALAPP_DATABASE_URL", f"postgresql://u:secret@/arena?host={tmp_path / 'nosock'}")
    res = run("db", "backup", str(tmp_path / "x.db"), ok=False)
    assert ("pg_dump failed" in res.output or "pg_dump, which is not installed" in res.output), res.output
    assert "secret" not in res.output and not (tmp_path / "x.db").exists()


def test_annotator_add_prints_a_working_link(inst):
    from evalapp.store.annotators import find_by_token

    run("init")
    out = run("annotator", "add", "alice", "--admin").output
    link = [w for w in out.split() if w.startswith("http://") and "/login/" in w][0]
    assert link.startswith("http://127.0.0.1:5000/login/")
    assert "no running server of this instance found: the link assumes http://127.0.0.1:5000" in out
    a = find_by_token(instance_db(inst), link.rsplit("/", 1)[1])
    assert a is not None and a.name == "alice" and a.is_admin
    assert "already exists" in run("annotator", "add", "alice", ok=False).output


def test_annotator_link_replaces_a_lost_link(inst):
    from evalapp.store.annotators import find_by_token

    run("init")
    old = run("annotator", "add", "bob").output.split()[-1]
    new = run("annotator", "link", "bob", "--url", "https://arena.example.org").output.split()[-1]
    assert new.startswith("https://arena.example.org/login/")
    assert find_by_token(instance_db(inst), old.rsplit("/", 1)[1]) is None          # the lost link no longer signs in
    assert find_by_token(instance_db(inst), new.rsplit("/", 1)[1]).name == "bob"
    out = run("annotator", "link", "bobb", ok=False).output
    assert "no annotator named 'bobb'" in out and "annotator add bobb" in out


def test_up_makes_demo_data_once(inst, monkeypatch):
    """`evalapp up` (what `make run` runs) films demo rollouts in the embedded world once, blinded."""
    import evalapp.rollout.demo as demo

    monkeypatch.setattr(demo, "DEMO_STEPS", 20)  # the real demo is 200 steps; the mechanism is the same
    monkeypatch.setattr(demo, "DEMO_EPISODES", 1)
    out = run("up", "--no-serve").output
    assert "making demo rollouts" in out and "/login/" in out
    n = len(demo.DEMO_AGENTS) * len(demo.DEMO_TASKS)
    assert "reference video bias" in out and f"[1/{n}]" in out and f"[{n}/{n}]" in out  # progress while it films
    assert "reference video bias (free walking and turning" in out  # what the bias video is
    assert f"filming {n} videos" in out and "so far, about " in out and " left)" in out  # a count and an estimate
    vids = json.loads(run("videos", "list", "--format", "json").output)
    assert {v["agent"] for v in vids} == set(demo.DEMO_AGENTS)
    assert {v["task"] for v in vids} == set(demo.DEMO_TASKS)
    assert len(vids) == len(demo.DEMO_AGENTS) * len(demo.DEMO_TASKS)
    for v in vids:
        codec, frames, cmeta, smeta = decode(inst / "videos" / v["path"])
        assert codec == "h264" and frames == 20
        assert not any(n in str(x) for n in demo.DEMO_AGENTS for x in [*cmeta.values(), *smeta.values()])
    first = [w for w in out.split() if "/login/" in w][0]
    out = run("up", "--no-serve").output  # videos exist: no new demo, a fresh link for the same admin
    assert "making demo" not in out and "/login/" in out
    assert len(json.loads(run("videos", "list", "--format", "json").output)) == len(vids)
    from evalapp.store.annotators import find_by_token, list_annotators
    second = [w for w in out.split() if "/login/" in w][0]
    assert [a["name"] for a in list_annotators(instance_db(inst)) if a["is_admin"]] == ["admin"]
    assert find_by_token(instance_db(inst), first.rsplit("/", 1)[1]) is None
    assert find_by_token(instance_db(inst), second.rsplit("/", 1)[1]).is_admin


def test_flask_runner_uses_the_apps_instance(app, runner, database):
    res = runner.invoke(main, ["init"])
    assert res.exit_code == 0 and "30 tasks" in res.output
    res = runner.invoke(main, ["agents", "list", "--format", "json"])
    assert res.exit_code == 0 and [(r["id"], r["videos"]) for r in json.loads(res.output)] == [(None, 0)] * 6
    assert Path(app.config["INSTANCE"], "evalapp.db").exists() != database.is_postgres


def test_other_helpers_commands_are_registered_when_present():
    import importlib.util

    import click

    ctx = click.Context(main)
    listed = main.list_commands(ctx)
    assert {"init", "import", "agents", "videos", "annotator", "leaderboard", "export", "plot", "db", "serve",
            "up"} <= set(listed)
    for name, module in [("ratings", "evalapp.cli.ratings"), ("simulate", "evalapp.cli.ratings"),
                         ("sim", "evalapp.cli.sim")]:
        if importlib.util.find_spec(module) is not None:
            assert name in listed and main.get_command(ctx, name) is not None
    assert main.get_command(ctx, "no-such-command") is None


def test_any_evalapp_error_ends_as_one_line_and_exit_1(inst):
    """The group's one handler: an EvalappError from any command (here a fresh one) is `Error: <message>`."""
    from evalapp.errors import Conflict

    @main.command("test-conflict")
    def conflict_cmd() -> None:
        raise Conflict("already there")

    try:
        res = run("test-conflict", ok=False)
        assert res.exit_code == 1 and res.output.strip() == "Error: already there"
    finally:
        main.commands.pop("test-conflict", None)
