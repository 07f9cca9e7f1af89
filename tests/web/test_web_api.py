"""The judging API as an annotator's browser or script uses it: pairs, judgments, errors."""
from __future__ import annotations

import json

import pytest
from sqlalchemy import func, select

from evalapp.store.models import Assignment, Judgment, Video
from tests.helpers.arena import bearer, signed_in


def n_judgments(arena) -> int:
    with arena.db.session() as s:
        return s.scalar(select(func.count(Judgment.id)))


def post(c, body, **kw):
    headers = kw.pop("headers", {})
    if getattr(c, "csrf", None):
        headers.setdefault("X-CSRFToken", c.csrf)
    data = body if isinstance(body, (bytes, str)) else json.dumps(body)
    return c.post("/api/judgments", data=data, content_type="application/json", headers=headers, **kw)


def test_next_then_judge_then_repeat_is_idempotent(arena):
    _, token = arena.annotator("ann")
    c = signed_in(arena.app, token)
    r = c.get("/api/next")
    assert r.status_code == 200
    pair = r.get_json()
    assert set(pair) >= {"assignment", "task", "left", "right", "study", "done"}
    assert set(pair["task"]) == {"id", "title", "description", "rubric"}
    assert pair["task"]["id"] in ("collect_wood", "build_snow_golems") and len(pair["task"]["rubric"]) >= 2
    assert pair["left"]["url"].startswith("/v/") and pair["left"]["url"] != pair["right"]["url"]
    assert pair["study"] == {"allow_ties": False, "ask_levels": False} and pair["done"] == 0

    body = {"assignment": pair["assignment"], "outcome": "right", "watched_ms": {"left": 1500, "right": 1400}}
    first = post(c, body)
    assert first.status_code == 201, first.get_json()
    j = first.get_json()["judgment"]
    assert j["outcome"] == "right" and j["watched_ms"] == {"left": 1500, "right": 1400}
    assert first.get_json()["done"] == 1

    again = post(c, dict(body, outcome="left"))  # a double click, or a retry after a lost answer
    assert again.status_code == 200
    assert again.get_json()["judgment"] == j  # the first answer stands
    assert n_judgments(arena) == 1

    nxt = c.get("/api/next").get_json()
    assert nxt["assignment"] != pair["assignment"] and nxt["done"] == 1


def test_unanswered_pair_is_reserved_not_replaced(arena):
    _, token = arena.annotator("ann")
    c = signed_in(arena.app, token)
    a = c.get("/api/next").get_json()
    b = c.get("/api/next").get_json()  # a reload
    assert a == b
    with arena.db.session() as s:
        assert s.scalar(select(func.count(Assignment.id))) == 1


def test_never_the_same_two_videos_twice_and_sides_are_random(arena):
    _, token = arena.annotator("ann")
    c = signed_in(arena.app, token)
    seen, left_agents, tasks = set(), set(), set()
    while True:
        pair = c.get("/api/next").get_json()
        if pair["assignment"] is None:
            assert "no more pairs" in pair["message"].lower()
            break
        assert post(c, {"assignment": pair["assignment"], "outcome": "left"}).status_code == 201
        with arena.db.session() as s:
            a = s.get(Assignment, pair["assignment"])
            lv, rv = s.get(Video, a.left_video_id), s.get(Video, a.right_video_id)
            assert lv.agent_id != rv.agent_id and lv.task_id == rv.task_id == a.task_id
            key = frozenset((lv.id, rv.id))
            assert key not in seen, "the same two videos were served twice"
            seen.add(key)
            left_agents.add(lv.agent_id)
            tasks.add(a.task_id)
    # 2 tasks x 3 agent pairs x 2 x 2 videos: every pair exactly once, then nothing.
    assert len(seen) == 24
    assert len(left_agents) == 3 and tasks == {"collect_wood", "build_snow_golems"}
    # another annotator still gets pairs
    _, t2 = arena.annotator("other")
    assert signed_in(arena.app, t2).get("/api/next").get_json()["assignment"] is not None


def test_expired_assignment_is_refused_and_a_fresh_pair_follows(arena):
    _, token = arena.annotator("ann")
    arena.app.config["ASSIGNMENT_TTL_S"] = -1  # served already expired
    h = bearer(token)
    c = arena.app.test_client()
    old = c.get("/api/next", headers=h).get_json()
    r = c.post("/api/judgments", json={"assignment": old["assignment"], "outcome": "left"}, headers=h)
    assert r.status_code == 410 and "expired" in r.get_json()["message"]
    arena.app.config["ASSIGNMENT_TTL_S"] = 1800
    new = c.get("/api/next", headers=h).get_json()
    assert new["assignment"] != old["assignment"]
    assert c.post("/api/judgments", json={"assignment": new["assignment"], "outcome": "left"}, headers=h).status_code == 201
    assert n_judgments(arena) == 1


def test_foreign_and_unknown_assignments(arena):
    _, ta = arena.annotator("a")
    _, tb = arena.annotator("b")
    c = arena.app.test_client()
    pa = c.get("/api/next", headers=bearer(ta)).get_json()
    r = c.post("/api/judgments", json={"assignment": pa["assignment"], "outcome": "left"}, headers=bearer(tb))
    assert r.status_code == 403 and "another annotator" in r.get_json()["message"]
    r = c.post("/api/judgments", json={"assignment": 999999, "outcome": "left"}, headers=bearer(tb))
    assert r.status_code == 404 and "no assignment" in r.get_json()["message"]
    assert n_judgments(arena) == 0


def test_csrf_required_for_cookie_sessions_but_not_for_bearer(arena):
    _, token = arena.annotator("ann")
    c = signed_in(arena.app, token)
    pair = c.get("/api/next").get_json()
    body = {"assignment": pair["assignment"], "outcome": "left"}
    missing = c.post("/api/judgments", json=body)
    assert missing.status_code == 400 and "CSRF" in missing.get_json()["message"]
    wrong = c.post("/api/judgments", json=body, headers={"X-CSRFToken": "forged"})
    assert wrong.status_code == 400 and "CSRF" in wrong.get_json()["message"]
    assert n_judgments(arena) == 0
    # A Bearer request authenticates by its header only: no cookie is used, so nothing to forge.
    fresh = arena.app.test_client()
    assert fresh.post("/api/judgments", json=body, headers=bearer(token)).status_code == 201
    # ... and a bad Bearer header never falls back to the cookie.
    r = c.get("/api/next", headers={"Authorization": "Bearer nope"})
    assert r.status_code == 401 and "Bearer" in r.get_json()["message"]
    # sign-out is a POST too
    assert c.post("/logout").status_code == 400
    assert c.post("/logout", data={"csrf_token": c.csrf}).status_code == 200
    assert c.get("/api/next").status_code == 401


def test_not_signed_in_and_not_admin(arena):
    _, token = arena.annotator("ann")
    anon = arena.app.test_client()
    r = anon.get("/api/next")
    assert r.status_code == 401 and "sign-in link" in r.get_json()["message"]
    assert anon.get("/judge").status_code == 401
    assert anon.get("/login/not-a-token").status_code == 404
    for url in ("/admin", "/leaderboard", "/leaderboard.csv", "/admin/export/judgments.csv"):
        assert anon.get(url).status_code == 401
        assert anon.get(url, headers=bearer(token)).status_code == 403


MALFORMED = [
    b"", b"   ", b"{", b"not json", b"null", b"[]", b'"left"', b"42", b"{}", b"\xff\xfe\x00",
    b'{"assignment": 1}', b'{"outcome": "left"}',
    b'{"assignment": "1", "outcome": "left"}', b'{"assignment": 1.5, "outcome": "left"}',
    b'{"assignment": true, "outcome": "left"}', b'{"assignment": null, "outcome": "left"}',
    b'{"assignment": -3, "outcome": "left"}', b'{"assignment": 0, "outcome": "left"}',
    b'{"assignment": 99999999999999999999999999, "outcome": "left"}',
    b'{"assignment": 1e400, "outcome": "left"}', b'{"assignment": NaN, "outcome": "left"}',
    b'{"assignment": 1, "outcome": "LEFT"}', b'{"assignment": 1, "outcome": "both"}',
    b'{"assignment": 1, "outcome": ["left"]}', b'{"assignment": 1, "outcome": null}',
    b'{"assignment": 1, "outcome": "left", "agent": "GROOT"}',
    b'{"assignment": 1, "outcome": "left", "levels": 3}', b'{"assignment": 1, "outcome": "left", "levels": [1, 2]}',
    b'{"assignment": 1, "outcome": "left", "levels": {"left": "2", "right": 1}}',
    b'{"assignment": 1, "outcome": "left", "levels": {"left": 99, "right": 0}}',
    b'{"assignment": 1, "outcome": "left", "levels": {"left": -1, "right": 0}}',
    b'{"assignment": 1, "outcome": "left", "levels": {"left": true, "right": 0}}',
    b'{"assignment": 1, "outcome": "left", "levels": {"middle": 0}}',
    b'{"assignment": 1, "outcome": "left", "watched_ms": {"left": -5}}',
    b'{"assignment": 1, "outcome": "left", "watched_ms": {"left": "long"}}',
    b'{"assignment": 1, "outcome": "left", "watched_ms": {"left": 1e300}}',
    b'{"assignment": 1, "outcome": "left", "watched_ms": "1000"}',
    b'{"assignment": 1, "outcome": "tie"}',  # this study is forced choice
    b"[" * 100000 + b"]" * 100000,
    ("{\"assignment\": 1, \"outcome\": \"left\", \"x\": \"" + "a" * 50000 + "\"}").encode(),
]


@pytest.mark.parametrize("via", ["bearer", "cookie"])
def test_malformed_bodies_get_400_with_a_message_never_500(arena, via):
    _, token = arena.annotator("ann")
    if via == "cookie":
        c = signed_in(arena.app, token)
        headers = {"X-CSRFToken": c.csrf}
    else:
        c = arena.app.test_client()
        headers = bearer(token)
    pair = c.get("/api/next", headers=headers).get_json()
    assert pair["assignment"] == 1
    for raw in MALFORMED:
        r = c.post("/api/judgments", data=raw, content_type="application/json", headers=headers)
        assert r.status_code in (400, 413), (raw[:80], r.status_code, r.data[:200])
        body = r.get_json()
        assert isinstance(body, dict) and body.get("message"), raw[:80]
    # the same with the wrong content type, and other methods
    assert c.post("/api/judgments", data="outcome=left", content_type="application/x-www-form-urlencoded",
                  headers=headers).status_code == 400
    r = c.put("/api/judgments", json={}, headers=headers)
    assert r.status_code == 405 and r.get_json()["message"]
    assert c.get("/api/next?study=" + "x" * 500, headers=headers).status_code == 400
    r = c.get("/api/next?study=nope", headers=headers)
    assert r.status_code == 404 and "no study" in r.get_json()["message"]
    assert n_judgments(arena) == 0
    # the valid body still works afterwards
    assert c.post("/api/judgments", json={"assignment": 1, "outcome": "left"}, headers=headers).status_code == 201


def test_random_json_fuzz_never_500(arena):
    import random
    rng = random.Random(7)
    _, token = arena.annotator("ann")
    c = arena.app.test_client()
    h = bearer(token)
    pair = c.get("/api/next", headers=h).get_json()
    atoms = [None, True, False, 0, -1, 1, pair["assignment"], 2**63, 1.5, float("1e20"), "", "left", "right",
             "tie", "x" * 300, [], {}, [1, 2]]
    keys = ["assignment", "outcome", "levels", "watched_ms", "left", "right", "extra"]

    def value(depth=0):
        if depth < 2 and rng.random() < 0.3:
            return {rng.choice(keys): value(depth + 1) for _ in range(rng.randint(0, 3))}
        return rng.choice(atoms)

    statuses = set()
    for _ in range(300):
        body = {rng.choice(keys): value() for _ in range(rng.randint(0, 4))}
        r = c.post("/api/judgments", data=json.dumps(body), content_type="application/json", headers=h)
        assert r.status_code < 500, (body, r.data[:200])
        assert r.get_json()["message" if r.status_code >= 400 else "judgment"]
        statuses.add(r.status_code)
    assert 400 in statuses


def test_ties_and_rubric_levels_when_the_study_asks(arena):
    arena.set_study(allow_ties=True, ask_levels=True)
    _, token = arena.annotator("ann")
    c = signed_in(arena.app, token)
    pair = c.get("/api/next").get_json()
    assert pair["study"] == {"allow_ties": True, "ask_levels": True}
    top = len(pair["task"]["rubric"]) - 1
    r = post(c, {"assignment": pair["assignment"], "outcome": "tie"})
    assert r.status_code == 400 and "levels" in r.get_json()["message"]
    r = post(c, {"assignment": pair["assignment"], "outcome": "tie", "levels": {"left": top + 1, "right": 0}})
    assert r.status_code == 400 and f"between 0 and {top}" in r.get_json()["message"]
    r = post(c, {"assignment": pair["assignment"], "outcome": "tie", "levels": {"left": top, "right": 0}})
    assert r.status_code == 201
    assert r.get_json()["judgment"]["levels"] == {"left": top, "right": 0}
    with arena.db.session() as s:
        j = s.scalar(select(Judgment))
        assert (j.outcome, j.left_level, j.right_level) == ("tie", top, 0)


def test_page_shows_task_controls_and_shortcuts(arena):
    _, token = arena.annotator("ann")
    c = signed_in(arena.app, token)
    html = c.get("/judge").get_data(as_text=True)
    for text in ("Left better", "Right better", "Tie", 'id="seek"', 'data-rate="4"', "Space", "&larr;", "&rarr;",
                 'name="csrf-token"', "judge.js", 'id="done">0<'):
        assert text in html, text
    r = c.get("/login/" + token)
    cookie = r.headers["Set-Cookie"]
    assert "HttpOnly" in cookie and "SameSite=Lax" in cookie


def test_any_evalapp_error_is_answered_with_its_status_and_message(app):
    """One handler for every EvalappError, whichever package raises it: JSON for the API, HTML for pages."""
    from evalapp.errors import EvalappError, Gone

    class Teapot(EvalappError):
        status = 418

    def raise_gone():
        raise Gone("that pair is long gone")

    def raise_teapot():
        raise Teapot("short and stout")

    app.add_url_rule("/api/test-gone", view_func=raise_gone)
    app.add_url_rule("/test-teapot", view_func=raise_teapot)
    c = app.test_client()
    r = c.get("/api/test-gone")
    assert r.status_code == 410 and r.get_json() == {"error": 410, "message": "that pair is long gone"}
    r = c.get("/test-teapot")
    assert r.status_code == 418 and r.mimetype == "text/html" and "short and stout" in r.get_data(as_text=True)
