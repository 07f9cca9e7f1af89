"""Sessions end when access ends: after a new link, disable or remove (from the CLI, which opens the database on its
own as another process would, or from the admin page), the annotator's old cookie and old token get 401 on the very
next request; judgments stay. Also /logout's Bearer rule and `evalapp up`'s admin link."""
from __future__ import annotations

import pytest
from click.testing import CliRunner
from sqlalchemy import func, select

from evalapp.cli import main
from evalapp.store.annotators import list_annotators
from evalapp.store.models import Annotator, Judgment
from tests.helpers.arena import CSRF_META, bearer, signed_in


@pytest.fixture
def cli(arena, monkeypatch):
    """`evalapp ...` on the arena's instance folder, through its own Database (not the app's)."""
    monkeypatch.setenv("EVALAPP_INSTANCE", arena.app.config["INSTANCE"])
    monkeypatch.setenv("EVALAPP_DATABASE_URL", arena.app.config["DATABASE_URL"])  # SQLite file or PostgreSQL

    def run(*args: str, ok: bool = True) -> str:
        res = CliRunner().invoke(main, list(args), catch_exceptions=False)
        assert "Traceback" not in res.output
        assert (res.exit_code == 0) is ok, res.output
        return res.output
    return run


def _link_token(output: str) -> str:
    return [w for w in output.split() if "/login/" in w][-1].rsplit("/", 1)[1]


def _judge_once(client, headers: dict) -> int:
    pair = client.get("/api/next", headers=headers).get_json()
    r = client.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "left"}, headers=headers)
    assert r.status_code == 201, r.get_json()
    return r.get_json()["judgment"]["id"]


def _admin(arena):
    _, token = arena.annotator("boss", is_admin=True)
    return signed_in(arena.app, token)


def _web(arena, admin, action: str, annotator_id: int):
    page = admin.get("/admin/annotators").get_data(as_text=True)
    return admin.post(f"/admin/annotators/{annotator_id}/{action}",
                      data={"csrf_token": CSRF_META.search(page).group(1)})


def _alice(arena):
    """alice signed in twice (two browsers) and by token, with one judgment made through each."""
    aid, token = arena.annotator("alice")
    browsers = [signed_in(arena.app, token), signed_in(arena.app, token)]
    script = arena.app.test_client()
    made = [_judge_once(b, {"X-CSRFToken": b.csrf}) for b in browsers] + [_judge_once(script, bearer(token))]
    return aid, token, browsers, script, made


def _assert_ended(arena, token, browsers, script) -> None:
    first, second = browsers
    # the next request of each, GET or a CSRF-carrying POST, is a 401 (the POST passes CSRF, then fails auth)
    assert first.get("/api/next").status_code == 401
    r = second.post("/api/judgments", json={"assignment": 1, "outcome": "left"}, headers={"X-CSRFToken": second.csrf})
    assert r.status_code == 401, r.get_json()
    assert first.get("/judge").status_code == 401
    r = script.get("/api/next", headers=bearer(token))
    assert r.status_code == 401 and "Bearer" in r.get_json()["message"]
    assert script.post("/api/judgments", json={"assignment": 1, "outcome": "left"},
                       headers=bearer(token)).status_code == 401
    assert arena.app.test_client().get(f"/login/{token}").status_code == 404  # the old link signs nobody in


def _judgments_of(arena, aid: int) -> list[int]:
    with arena.db.session() as s:
        return sorted(s.scalars(select(Judgment.id).where(Judgment.annotator_id == aid)))


@pytest.mark.parametrize("action", ["link", "disable", "remove"])
def test_cli_action_ends_the_old_cookie_and_token_at_once(arena, cli, action):
    aid, token, browsers, script, made = _alice(arena)
    out = cli("annotator", action, "alice")
    _assert_ended(arena, token, browsers, script)
    assert _judgments_of(arena, aid) == sorted(made)  # judgments stay, whatever ended the access
    if action == "link":  # the new link works at once
        fresh = signed_in(arena.app, _link_token(out))
        assert fresh.get("/api/next").status_code == 200
    access = {a["name"]: a["access"] for a in list_annotators(arena.db)}
    assert access["alice"] == {"link": "active", "disable": "disabled", "remove": "removed"}[action]


@pytest.mark.parametrize("action", ["link", "disable", "remove"])
def test_admin_page_action_ends_the_old_cookie_and_token_at_once(arena, action):
    admin = _admin(arena)
    aid, token, browsers, script, made = _alice(arena)
    assert admin.post(f"/admin/annotators/{aid}/{action}").status_code == 400  # no CSRF token: nothing changes
    assert browsers[0].get("/api/next").status_code == 200
    r = _web(arena, admin, action, aid)
    assert r.status_code == 200
    page = r.get_data(as_text=True)
    assert "judgments kept" in page
    _assert_ended(arena, token, browsers, script)
    assert _judgments_of(arena, aid) == sorted(made)
    if action == "link":
        new = page.split('id="new-link">', 1)[1].split("<", 1)[0].rsplit("/", 1)[1]
        assert signed_in(arena.app, new).get("/api/next").status_code == 200
    assert admin.get("/admin/annotators").status_code == 200  # the admin's own session is untouched


def test_enable_gives_a_new_link_and_the_old_credentials_stay_dead(arena, cli):
    aid, token, browsers, script, _ = _alice(arena)
    cli("annotator", "disable", "alice")
    out = cli("annotator", "link", "alice", ok=False)
    assert "disabled" in out and "annotator enable alice" in out
    new = _link_token(cli("annotator", "enable", "alice"))
    _assert_ended(arena, token, browsers, script)
    assert arena.app.test_client().get("/api/next", headers=bearer(new)).status_code == 200
    assert signed_in(arena.app, new).get("/api/next").status_code == 200


def test_removed_is_for_good_and_keeps_judgments_listed(arena, cli):
    admin = _admin(arena)
    aid, _, _, _, made = _alice(arena)
    assert _web(arena, admin, "remove", aid).status_code == 200
    for args in (("enable", "alice"), ("link", "alice"), ("disable", "alice")):
        assert "removed" in cli("annotator", *args, ok=False)
    assert "removed" in cli("annotator", "add", "alice", ok=False)  # the name stays with the judgments
    page = admin.get("/admin/annotators").get_data(as_text=True)
    quality, access = page.split('id="access"', 1)
    assert f"<td>{len(made)}</td>" in quality.split('data-annotator="alice"', 1)[1].split("</tr>", 1)[0]
    assert 'data-access="removed"' in access.split('data-annotator="alice"', 1)[1].split("</tr>", 1)[0]
    assert '"alice"' in cli("annotator", "list", "--format", "json")
    export = admin.get("/admin/export/judgments.csv").get_data(as_text=True)
    assert export.count(",alice,") == len(made)
    with arena.db.session() as s:
        assert s.scalar(select(func.count()).select_from(Annotator).where(Annotator.name == "alice")) == 1


def test_admin_cannot_end_their_own_session_from_the_page(arena):
    admin = _admin(arena)
    boss = next(a["id"] for a in list_annotators(arena.db) if a["name"] == "boss")
    for action in ("link", "disable", "remove"):
        r = _web(arena, admin, action, boss)
        assert r.status_code == 400 and "your own account" in r.get_data(as_text=True)
    assert admin.get("/admin").status_code == 200
    assert _web(arena, admin, "disable", 10**12).status_code == 404  # no such annotator


def test_a_cookie_without_a_generation_is_refused(arena):
    """A cookie made before credential generations (an upgraded instance) names only the annotator: refused."""
    aid, token = arena.annotator("carol")
    c = signed_in(arena.app, token)
    with c.session_transaction() as sess:
        del sess["credential_generation"]
    assert c.get("/api/next").status_code == 401
    with c.session_transaction() as sess:
        assert "annotator_id" not in sess  # forgotten, not kept around
        sess["annotator_id"], sess["credential_generation"] = aid, True  # a bool is not a generation
    assert c.get("/api/next").status_code == 401


def test_logout_with_a_bearer_header_leaves_the_cookie_session_alone(arena):
    _, token = arena.annotator("dave")
    c = signed_in(arena.app, token)
    r = c.post("/logout", headers=bearer(token))  # no CSRF token: the cookie is not what this request uses
    assert r.status_code == 400 and "not a session" in r.get_data(as_text=True)
    assert c.get("/api/next").status_code == 200
    assert c.post("/logout", headers=bearer("not-a-token")).status_code == 401
    assert c.get("/api/next").status_code == 200
    assert c.post("/logout").status_code == 400  # the cookie way needs the CSRF token
    assert c.get("/api/next").status_code == 200
    assert c.post("/logout", headers={"X-CSRFToken": c.csrf}).status_code == 200
    assert c.get("/api/next").status_code == 401


def test_up_rotates_the_admin_link_and_ends_the_old_admin_sessions(arena, cli):
    first = _link_token(cli("up", "--no-serve"))  # the arena has videos: no demo is filmed
    admin = signed_in(arena.app, first)
    assert admin.get("/admin").status_code == 200
    out = cli("up", "--no-serve")
    assert "previous start's link and its sessions no longer work" in out
    assert admin.get("/admin").status_code == 401
    assert arena.app.test_client().get("/admin", headers=bearer(first)).status_code == 401
    assert signed_in(arena.app, _link_token(out)).get("/admin").status_code == 200
    cli("annotator", "disable", "admin")
    assert "disabled" in cli("up", "--no-serve", ok=False)  # never silently revived


@pytest.mark.parametrize("header", ["Bearer", "Bearer ", "bearer    "])
def test_logout_with_an_empty_bearer_header_is_401(arena, header):
    r = arena.app.test_client().post("/logout", headers={"Authorization": header})
    assert r.status_code == 401 and "Bearer" in r.get_data(as_text=True)
