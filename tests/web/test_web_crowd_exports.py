"""The payment export, and the leaderboard and every export agreeing on which judgments count."""
from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from click.testing import CliRunner

from evalapp.arena.exports import export_judgments
from evalapp.cli import main
from evalapp.arena.leaderboards import leaderboard
from evalapp.arena.payments import export_annotators
from evalapp.store.annotators import set_excluded
from evalapp.store.crowd import participants_of_study
from tests.helpers.crowd import crowd_study, ids, participant, vote


def participant_of_study(db):
    from evalapp.store.studies import study_id
    return participants_of_study(db, study_id(db, "crowd"))


def _judge(c, n, outcome="left"):
    for _ in range(n):
        pair = c.get("/api/next").get_json()
        assert vote(c, pair["assignment"], outcome).status_code == 201


def _judge_preferring(arena, c, n):
    """n votes, each for the side whose agent's name sorts first: a consistent preference, so the others' consensus
    has a favourite in every agent pair (always "left" has none once sides are counterbalanced)."""
    from sqlalchemy import select

    from evalapp.store.models import Agent, Assignment, Video

    for _ in range(n):
        pair = c.get("/api/next").get_json()
        with arena.db.session() as s:
            a = s.get(Assignment, pair["assignment"])
            names = [s.scalar(select(Agent.name).join(Video, Video.agent_id == Agent.id).where(Video.id == v))
                     for v in (a.left_video_id, a.right_video_id)]
        assert vote(c, pair["assignment"], "left" if names[0] <= names[1] else "right").status_code == 201


def _counted(db) -> tuple[int, int, int, int]:
    board = leaderboard(db, "crowd", bootstrap=0)
    rows = list(csv.DictReader(io.StringIO(export_judgments(db, "csv", study="crowd"))))
    jl = [json.loads(x) for x in export_judgments(db, "jsonl", study="crowd").splitlines()]
    pay = json.loads(export_annotators(db, "crowd", "json"))
    return (board["judgments"], sum(r["counted"] == "True" for r in rows), sum(r["counted"] for r in jl),
            sum(p["counted_judgments"] for p in pay))


def test_payment_export_and_every_count_agree(arena):
    crowd_study(arena, quota=3, completion_code="PAYME", allow_both_bad=True)
    a = participant(arena.app, "crowd", ids("alice"))
    _judge(a, 3)
    assert a.get("/api/next").get_json()["completion"]["code"] == "PAYME"
    b = participant(arena.app, "crowd", ids("bob"))
    _judge(b, 2, "both_bad")
    assert _counted(arena.db) == (5, 5, 5, 5)

    pay = json.loads(export_annotators(arena.db, "crowd", "json"))
    assert [p["participant_id"] for p in pay] == ["alice", "bob"]
    alice, bob = pay
    assert alice["judgments"] == 3 and alice["completion_code"] == "PAYME" and alice["completed_at"]
    assert bob["judgments"] == 2 and bob["completion_code"] == "" and bob["excluded"] is False
    assert alice["time_spent_s"] >= 0 and alice["median_seconds_per_judgment"] is not None
    assert isinstance(alice["flags"], list)

    bob_id = participant_of_study(arena.db)[1].annotator_id
    set_excluded(arena.db, bob_id, True)
    assert _counted(arena.db) == (3, 3, 3, 3)
    set_excluded(arena.db, bob_id, False)  # undone
    assert _counted(arena.db) == (5, 5, 5, 5)

    inst = ["--instance", arena.app.config["INSTANCE"]]
    r = CliRunner().invoke(main, [*inst, "export", "annotators", "--study", "crowd", "--format", "csv"])
    assert r.exit_code == 0, r.output
    rows = list(csv.DictReader(io.StringIO(r.output)))
    assert rows[0]["participant_id"] == "alice" and rows[0]["completion_code"] == "PAYME"
    out = Path(arena.app.config["INSTANCE"]) / "pay" / "crowd.csv"
    to_file = CliRunner().invoke(main, [*inst, "export", "annotators", "--study", "crowd", "--out", str(out)])
    assert to_file.exit_code == 0 and f"wrote the annotators of crowd to {out}" in to_file.output, to_file.output
    assert out.read_text(encoding="utf-8") == r.output
    bad = CliRunner().invoke(main, [*inst, "export", "annotators", "--study", "nope"])
    assert bad.exit_code == 1 and "no study called 'nope'" in bad.output


def test_admin_annotators_page_shows_the_outlier_test_with_exclude(arena):
    from tests.helpers.arena import signed_in
    crowd_study(arena, quota=12)
    _, token = arena.annotator("boss", is_admin=True)
    for who in ("p1", "p2", "p3"):
        _judge_preferring(arena, participant(arena.app, "crowd", ids(who)), 12)
    admin = signed_in(arena.app, token)
    page = admin.get("/admin/annotators?study=crowd").get_data(as_text=True)
    assert "Consensus agreement" in page and 'class="outlier" data-outlier=' in page
    assert page.count('name="excluded" value="1"') >= 3  # one-click exclude beside each
    q = admin.get("/admin/annotators.json?study=crowd").get_json()
    p1 = next(a for a in q["annotators"] if a["name"].startswith("p1@"))
    assert p1["consensus_tested"] > 0 and q["outlier_alpha"] == 0.01 and p1["outlier"] in (True, False)


def test_admin_form_sets_the_crowd_settings(arena):
    from evalapp.arena.studies import get_study
    from tests.helpers.arena import signed_in
    _, token = arena.annotator("boss", is_admin=True)
    admin = signed_in(arena.app, token)
    form = {"csrf_token": admin.csrf, "name": "crowd", "scheduler": "uniform", "repeat_fraction": "0",
            "gold_fraction": "0", "public": "on", "quota": "12", "daily_cap": "30", "min_watch": "75%",
            "completion_code": "XYZ", "completion_url": "https://example.org/c?cc=XYZ", "instructions": "Be fair.",
            "criteria": "task progress, human-likeness", "allow_both_bad": "on", "ask_reason": "on",
            "participant_params": "workerId,,assignmentId"}
    r = admin.post("/admin/studies", data=form)
    assert r.status_code == 302, r.get_data(as_text=True)[-400:]
    d = get_study(arena.db, "crowd")
    assert (d["public"], d["quota"], d["daily_cap"], d["min_watch_share"], d["completion_code"]) == \
        (True, 12, 30, 0.75, "XYZ")
    assert d["criteria"] == ["task progress", "human-likeness"] and d["allow_both_bad"] and d["ask_reason"]
    assert d["participant_params"] == ["workerId", "", "assignmentId"]
    page = admin.get("/admin/studies/crowd").get_data(as_text=True)
    assert "/s/crowd?workerId={{%workerId%}}&amp;assignmentId={{%assignmentId%}}" in page
    bad = admin.post("/admin/studies/crowd", data={**form, "min_watch": "soon", "completion_url": "ftp://x"})
    assert bad.status_code == 400 and "min_watch" in bad.get_data(as_text=True)
    assert get_study(arena.db, "crowd")["min_watch_share"] == 0.75  # nothing changed
