"""Crowd studies through the web API: the public link, ids checked, the watch rule, quotas and daily caps (also
under 8 concurrent clients of one participant), richer judgments, and exports agreeing with the leaderboard."""
from __future__ import annotations

import json
import threading

import pytest
from sqlalchemy import func, select

from evalapp.store.models import Annotator, Judgment, Participant
from tests.helpers.crowd import backdate, crowd_study, ids, participant, vote


def n_judgments(db, **where) -> int:
    with db.session() as s:
        q = select(func.count(Judgment.id))
        for k, v in where.items():
            q = q.where(getattr(Judgment, k) == v)
        return s.scalar(q)


def test_link_opens_instructions_then_resumes_the_same_annotator(arena):
    crowd_study(arena, instructions="Judge carefully.\nNo rush.")
    c = participant(arena.app, "crowd", ids("p1"))
    page = c.get("/s/crowd", query_string=ids("p1")).get_data(as_text=True)
    assert "Judge carefully." in page and 'id="start"' in page and "Collect" in page  # the study text and rubrics
    r = c.post("/s/crowd/start", data={"csrf_token": c.csrf})
    assert r.status_code == 302 and r.headers["Location"].endswith("/judge?study=crowd")
    pair = c.get("/api/next").get_json()
    assert pair["progress"] == {"done": 0, "quota": 3} and pair["vote"]["both_bad"] is False
    assert vote(c, pair["assignment"]).status_code == 201
    again = participant(arena.app, "crowd", ids("p1"))  # another browser, the same ids
    assert again.get("/api/next").get_json()["progress"]["done"] == 1
    with arena.db.session() as s:
        assert s.scalar(select(func.count(Participant.id))) == 1
        assert s.scalar(select(Annotator.name).join(Participant)) == "p1@s2"


def test_a_second_participant_sees_none_of_the_firsts_work(arena):
    crowd_study(arena)
    a = participant(arena.app, "crowd", ids("alice"))
    pair = a.get("/api/next").get_json()
    assert vote(a, pair["assignment"]).status_code == 201
    b = participant(arena.app, "crowd", ids("bob"))
    got = b.get("/api/next").get_json()
    assert got["progress"]["done"] == 0 and got["assignment"] != pair["assignment"]
    r = vote(b, a.get("/api/next").get_json()["assignment"])
    assert r.status_code == 403  # alice's pending pair is not bob's
    assert b.get(pair["left"]["url"]).status_code == 404  # nor are her videos
    assert b.get("/api/next", query_string={"study": "default"}).status_code == 403  # only their own study


@pytest.mark.parametrize("query, status", [
    ({}, 400),
    ({"PROLIFIC_PID": "p1"}, 400),  # no STUDY_ID / SESSION_ID
    (ids("p 1"), 400),
    (ids("x" * 65), 400),
    (ids("p1", session="<script>"), 400),
    (ids("p1") | {"PROLIFIC_PID": "ä"}, 400),
])
def test_malformed_ids_are_refused(arena, query, status):
    crowd_study(arena)
    c = arena.app.test_client()
    r = c.get("/s/crowd", query_string=query)
    text = r.get_data(as_text=True)
    assert r.status_code == status and any(p in text for p in ("PROLIFIC_PID", "STUDY_ID", "SESSION_ID"))
    assert c.get("/api/next").status_code == 401  # nobody signed in
    with arena.db.session() as s:
        assert s.scalar(select(func.count(Participant.id))) == 0


def test_forged_ids_are_refused_and_private_studies_have_no_link(arena):
    crowd_study(arena)
    participant(arena.app, "crowd", ids("p1"))
    c = arena.app.test_client()
    forged = c.get("/s/crowd", query_string=ids("p1", session="someone-else"))
    assert forged.status_code == 403 and "another" in forged.get_data(as_text=True)
    assert c.get("/s/crowd", query_string=ids("p1", study="OTHER")).status_code == 403
    assert c.get("/api/next").status_code == 401  # the refused visit signed nobody in
    assert c.get("/s/default", query_string=ids("p2")).status_code == 404  # not public
    assert c.get("/s/nope", query_string=ids("p2")).status_code == 404
    assert c.post("/s/crowd/start").status_code in (400, 401)


def test_custom_parameter_names(arena):
    crowd_study(arena, participant_params="workerId,,assignmentId")
    assert participant(arena.app, "crowd", {"workerId": "A1B2", "assignmentId": "X9"})
    assert arena.app.test_client().get("/s/crowd", query_string=ids("p1")).status_code == 400


def test_seconds_rule_refuses_an_early_vote_and_stores_nothing(arena):
    crowd_study(arena, min_watch="20")
    c = participant(arena.app, "crowd", ids("p1"))
    pair = c.get("/api/next").get_json()
    assert pair["vote"]["min_watch_s"] == 20
    early = vote(c, pair["assignment"], watched_ms={"left": 900, "right": 900})  # plausible: 1 s slack
    assert early.status_code == 409 and "s left" in early.get_json()["message"]
    assert n_judgments(arena.db) == 0
    backdate(arena.db, pair["assignment"], 21)
    assert vote(c, pair["assignment"], watched_ms={"left": 1500, "right": 1500}).status_code == 201


def test_share_rule_needs_both_videos_played_and_time_to_play_them(arena):
    crowd_study(arena, min_watch="80%")
    c = participant(arena.app, "crowd", ids("p1"))
    a = c.get("/api/next").get_json()["assignment"]
    r = vote(c, a, watched_ms={"left": 1000, "right": 300})  # the right video barely played
    assert r.status_code == 409 and "right" in r.get_json()["message"] and "80%" in r.get_json()["message"]
    r = vote(c, a, watched_ms={"left": 1500, "right": 100_000})  # a report the served-at time cannot allow
    assert r.status_code == 400 and "since the pair was served" in r.get_json()["message"]
    assert vote(c, a).status_code == 409  # no report: not watched
    assert n_judgments(arena.db) == 0
    backdate(arena.db, a, 2)
    ok = vote(c, a, watched_ms={"left": 1500, "right": 1450})
    assert ok.status_code == 201
    with arena.db.session() as s:
        j = s.scalar(select(Judgment))
        assert (j.left_watched_ms, j.right_watched_ms) == (1500, 1450)  # the watch report, per side


def test_quota_then_completion(arena):
    crowd_study(arena, quota=2, completion_code="C0DE", completion_url="https://example.org/done?cc=C0DE")
    c = participant(arena.app, "crowd", ids("p1"))
    for _ in range(2):
        pair = c.get("/api/next").get_json()
        assert vote(c, pair["assignment"]).status_code == 201
    nxt = c.get("/api/next").get_json()
    assert nxt["assignment"] is None
    assert nxt["completion"] == {"code": "C0DE", "url": "https://example.org/done?cc=C0DE"}
    assert c.get("/judge").headers["Location"].endswith("/s/crowd/complete")
    page = c.get("/s/crowd/complete").get_data(as_text=True)
    assert "C0DE" in page and 'http-equiv="refresh"' in page
    assert c.get("/s/crowd/complete?go=1").headers["Location"] == "https://example.org/done?cc=C0DE"
    with arena.db.session() as s:
        assert s.scalar(select(Participant.completed_at)) is not None


def _hammer(app, cookie_client, clients: int, rounds: int) -> list[int]:
    """``clients`` threads of one participant (the same session cookie), each asking for pairs and voting."""
    cookie = cookie_client.get_cookie("session").value
    statuses: list[int] = []
    lock = threading.Lock()
    barrier = threading.Barrier(clients)

    def run():
        c = app.test_client()
        c.set_cookie("session", cookie)
        barrier.wait()
        for _ in range(rounds):
            pair = c.get("/api/next").get_json()
            if pair.get("assignment") is None:
                break
            r = c.post("/api/judgments", data=json.dumps({"assignment": pair["assignment"], "outcome": "left"}),
                       content_type="application/json", headers={"X-CSRFToken": cookie_client.csrf})
            with lock:
                statuses.append(r.status_code)

    threads = [threading.Thread(target=run) for _ in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return statuses


def test_quota_holds_under_8_concurrent_clients(arena):
    crowd_study(arena, quota=5)
    c = participant(arena.app, "crowd", ids("p1"))
    statuses = _hammer(arena.app, c, clients=8, rounds=6)
    assert set(statuses) <= {200, 201, 409}, statuses
    assert statuses.count(201) == 5 and n_judgments(arena.db) == 5
    assert c.get("/api/next").get_json()["completion"] is not None


def test_daily_cap_holds_under_8_concurrent_clients(arena):
    crowd_study(arena, quota=10, daily_cap=3)
    c = participant(arena.app, "crowd", ids("p1"))
    statuses = _hammer(arena.app, c, clients=8, rounds=6)
    assert set(statuses) <= {200, 201, 409, 429}, statuses
    assert n_judgments(arena.db) == 3
    nxt = c.get("/api/next").get_json()
    assert nxt["assignment"] is None and "tomorrow" in nxt["message"] and nxt["completion"] is None


def test_richer_judgments_are_checked_stored_and_exported(arena):
    from evalapp.arena.exports import export_judgments
    crowd_study(arena, allow_both_bad=True, criteria="task progress, human-likeness", ask_reason=True)
    c = participant(arena.app, "crowd", ids("p1"))
    a = c.get("/api/next").get_json()
    assert a["vote"]["criteria"] == ["task progress", "human-likeness"] and a["vote"]["reason"] is True
    aid = a["assignment"]
    assert vote(c, aid, "both_bad").status_code == 400  # no criteria, no reason
    assert vote(c, aid, "both_bad", criteria={"task progress": "left"}, reason="x").status_code == 400
    assert vote(c, aid, "both_bad", criteria={"task progress": "up", "human-likeness": "same"},
                reason="x").status_code == 400
    assert n_judgments(arena.db) == 0
    ok = vote(c, aid, "both_bad", criteria={"task progress": "left", "human-likeness": "same"},
              reason="neither built the golem")
    assert ok.status_code == 201 and ok.get_json()["judgment"]["criteria"]["task progress"] == "left"
    rec = json.loads(export_judgments(arena.db, "jsonl", study="crowd"))
    assert rec["outcome"] == "both_bad" and rec["score_a"] == 0.5 and rec["winner"] == "tie"
    assert json.loads(rec["criteria"]) == {"human-likeness": "same", "task progress": "left"}
    assert rec["reason"] == "neither built the golem" and rec["counted"] is True


def test_both_bad_only_where_offered(arena):
    crowd_study(arena)
    c = participant(arena.app, "crowd", ids("p1"))
    aid = c.get("/api/next").get_json()["assignment"]
    r = vote(c, aid, "both_bad")
    assert r.status_code == 400 and "both bad" in r.get_json()["message"]
    assert vote(c, aid, "left", criteria={"x": "left"}).status_code == 400  # no questions in this study
