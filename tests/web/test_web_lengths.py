"""Videos of different lengths are judged: a study's length rule per task (pad, trim, equal), the padded copy with its
"episode ended" mark, and every place that says why a study serves no pair, with numbers."""
from __future__ import annotations

import json

import numpy as np
import pytest

from evalapp.store.models import Agent, Assignment, Video
from tests.helpers.arena import signed_in
from tests.helpers.videos import decode, encode

LENGTHS = {"short": (41, 45, 50), "middle": (70, 80, 90), "long": (100, 110, 120)}  # agent -> frames of its 3 videos


def _import_nine(arena, folder):
    """9 recordings of collect_wood by 3 agents, 41 to 120 frames, through the real importer."""
    from evalapp.arena.imports import import_path

    for k, (agent, lengths) in enumerate(LENGTHS.items()):
        for e, n in enumerate(lengths):
            rng = np.random.default_rng(10 * k + e)
            base = rng.integers(0, 255, (96, 128, 3), dtype=np.uint8)
            frames = [np.roll(base, 3 * i, axis=1) for i in range(n)]
            encode(folder / agent / "collect_wood" / f"episode_{e}.mp4", frames, fps=20)
    report = import_path(arena.db, arena.video_dir, folder)
    assert not report.rejected and len(report.imported) == 9


def _serve_all(arena, token, tmp_path, fetch=True):
    c = signed_in(arena.app, token)
    served = []
    for _ in range(60):
        pair = c.get("/api/next").get_json()
        if pair["assignment"] is None:
            return served, pair
        with arena.db.session() as s:
            a = s.get(Assignment, pair["assignment"])
            rows = [s.get(Video, a.left_video_id), s.get(Video, a.right_video_id)]
            item = {"agents": [s.get(Agent, v.agent_id).name for v in rows], "frames": [v.frames for v in rows],
                    "served": a.frames}
        if fetch:
            item["decoded"] = []
            for side in ("left", "right"):
                r = c.get(pair[side]["url"])
                assert r.status_code == 200
                path = tmp_path / f"{pair['assignment']}-{side}.mp4"
                path.write_bytes(r.data)
                item["decoded"].append(decode(path)[1])
                item.setdefault("paths", []).append(path)
        served.append(item)
        assert c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "left"},
                      headers={"X-CSRFToken": c.csrf}).status_code == 201
    raise AssertionError("the study never ran out of pairs")


# sqlite_only: what is checked is which pairs are served and the files' pictures (the SQL is the same queries
# the other tests here run on both backends); each run decodes dozens of videos
@pytest.mark.sqlite_only
def test_nine_videos_of_41_to_120_frames_are_all_served_padded(empty_arena, tmp_path):
    _import_nine(empty_arena, tmp_path / "in")
    _, token = empty_arena.annotator("ann")
    served, last = _serve_all(empty_arena, token, tmp_path)
    assert len(served) == 27  # every pair of two agents' videos (3 x 3 x 3), none left out for its length
    shortest = [p for p in served if "short" in p["agents"]]
    assert len(shortest) == 18
    for p in served:
        assert p["served"] == max(p["frames"]) and p["decoded"] == [max(p["frames"])] * 2
    # the export says at which length each pair was shown
    import csv
    import io

    from evalapp.arena.exports import export_judgments
    rows = list(csv.DictReader(io.StringIO(export_judgments(empty_arena.db, "csv"))))
    assert sorted(int(r["served_frames"]) for r in rows) == sorted(max(p["frames"]) for p in served)
    # the padded side holds its last frame, marked: the band at the bottom is dark with white letters
    p = next(p for p in served if p["frames"][0] != p["frames"][1])
    short_side = int(np.argmin(p["frames"]))
    import av
    with av.open(str(p["paths"][short_side])) as cont:
        pics = [f.to_ndarray(format="rgb24") for f in cont.decode(video=0)]
    held, before = pics[-1], pics[min(p["frames"]) - 1]
    band = held[int(360 * 0.8):]
    assert (band > 200).all(axis=2).sum() > 300  # the letters
    assert band.mean() < before[int(360 * 0.8):].mean()  # the darkened band
    assert np.abs(pics[-1].astype(int) - pics[-2].astype(int)).mean() < 2  # held, not moving


# sqlite_only: what is checked is which pairs are served and the files' pictures (the SQL is the same queries
# the other tests here run on both backends); each run decodes dozens of videos
@pytest.mark.sqlite_only
def test_trim_serves_both_at_the_shorter_length(empty_arena, tmp_path):
    _import_nine(empty_arena, tmp_path / "in")
    empty_arena.set_study(length_rules={"*": "trim"})
    _, token = empty_arena.annotator("ann")
    served, _ = _serve_all(empty_arena, token, tmp_path)
    assert len(served) == 27
    for p in served:
        assert p["served"] == min(p["frames"]) and p["decoded"] == [min(p["frames"])] * 2


def test_equal_serves_nothing_here_and_says_why_with_numbers(empty_arena, tmp_path):
    _import_nine(empty_arena, tmp_path / "in")
    empty_arena.set_study(length_rules={"*": "equal"}, tasks=["collect_wood"])
    _, token = empty_arena.annotator("boss", is_admin=True)
    served, last = _serve_all(empty_arena, token, tmp_path, fetch=False)
    assert served == []
    msg = last["message"]
    assert "can serve no pair" in msg and "collect_wood" in msg
    assert "long has 3 videos, 1 of the judged length (120 frames)" in msg
    assert "short has 3 videos, 0 of the judged length" in msg and "use pad or trim" in msg
    # an annotator who is not an admin is told nothing about agents
    _, token2 = empty_arena.annotator("ann")
    c = signed_in(empty_arena.app, token2)
    said = c.get("/api/next").get_json()["message"]
    assert said == "There are no more pairs for you to judge in 'default' right now. Thank you!"
    # the study page says the same
    c = signed_in(empty_arena.app, token)
    page = c.get("/admin/studies/default").get_data(as_text=True)
    assert "short has 3 videos, 0 of the judged length" in page and 'id="length-rule">equal' in page


def test_study_create_and_set_take_a_length_rule_and_list_says_what_is_served(empty_arena, tmp_path, monkeypatch):
    from click.testing import CliRunner

    from evalapp.cli import main

    _import_nine(empty_arena, tmp_path / "in")
    monkeypatch.setenv("EVALAPP_DATABASE_URL", empty_arena.app.config["DATABASE_URL"])
    runner, inst = CliRunner(), ["--instance", empty_arena.app.instance_path]

    def cli(*args):
        return runner.invoke(main, [*inst, *args])

    r = cli("study", "create", "s1", "--agents", "short,middle", "--tasks", "collect_wood", "--length", "equal")
    assert r.exit_code == 0, r.output
    r = cli("study", "list")
    assert r.exit_code == 0 and "s1: Study 's1' can serve no pair: collect_wood: short has 3 videos, 0 of the " \
                               "judged length" in r.output.replace("\n", " ")
    r = cli("study", "set", "s1", "--length", "pad,collect_wood=trim")
    assert r.exit_code == 0, r.output
    rows = json.loads(cli("study", "list", "--format", "json").output)
    s1 = next(d for d in rows if d["name"] == "s1")
    assert s1["length_rules"] == {"*": "pad", "collect_wood": "trim"} and s1["serving"]["tasks"] == 1
    r = cli("study", "set", "s1", "--length", "padd")
    assert r.exit_code == 1 and "'padd' is not a rule" in r.output and "Did you mean 'pad'?" in r.output
    r = cli("study", "set", "s1", "--length", "colect_wood=trim")
    assert r.exit_code == 1 and "Did you mean 'collect_wood'?" in r.output


def test_a_task_with_one_agents_videos_says_so(empty_arena, tmp_path):
    from evalapp.arena.studies import serving_status

    _import_nine(empty_arena, tmp_path / "in")
    empty_arena.set_study(agents=["short", "nobody-yet"], tasks=["collect_wood"])
    report = serving_status(empty_arena.db, "default")
    assert report["tasks"] == 0
    assert report["gaps"] == ["collect_wood: short has 3 videos, nobody-yet has 0 videos (a pair needs videos of 2 "
                              "agents)"]


def test_length_rules_parse_and_describe():
    from evalapp.arena.lengths import LengthRuleError, describe_rules, parse_length_rules, rule_for, served_frames

    tasks = ["collect_wood", "collect_dirt"]
    assert parse_length_rules("pad", tasks) == {"*": "pad"}
    assert parse_length_rules(" trim , collect_wood=EQUAL", tasks) == {"*": "trim", "collect_wood": "equal"}
    assert parse_length_rules("collect_wood=trim", tasks) == {"collect_wood": "trim", "*": "pad"}
    assert parse_length_rules("", tasks) is None and parse_length_rules(None, tasks) is None
    with pytest.raises(LengthRuleError, match="'cut' is not a rule"):
        parse_length_rules("cut", tasks)
    assert describe_rules({"*": "pad", "collect_wood": "trim"}) == "pad, collect_wood=trim"
    assert describe_rules(None) == "pad"
    assert rule_for(None, "x") == "pad" and rule_for({"*": "trim", "x": "equal"}, "x") == "equal"
    assert served_frames("pad", 41, 120) == 120 and served_frames("trim", 41, 120) == 41
    assert served_frames("equal", 41, 120) is None and served_frames("pad", 60, 60) is None
