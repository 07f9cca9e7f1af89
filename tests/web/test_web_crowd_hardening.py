"""Crowd links under attack: a participant whose annotator name an admin already took, studies that close for
every pending pair, the cap on places, the per-address rate limit, and completion only for earned votes."""
from __future__ import annotations

from sqlalchemy import select

from evalapp.store.annotators import create_annotator
from evalapp.store.models import Annotator, Participant
from tests.helpers.crowd import crowd_study, ids, participant, vote


def test_a_taken_annotator_name_neither_locks_the_participant_out_nor_opens_the_named_one(arena):
    st = crowd_study(arena)
    named, _ = create_annotator(arena.db, f"p1@s{st['id']}")
    create_annotator(arena.db, f"p1@s{st['id']}.2")
    c = participant(arena.app, "crowd", ids("p1"))  # 200, not 500
    pair = c.get("/api/next").get_json()
    assert vote(c, pair["assignment"]).status_code == 201
    with arena.db.session() as s:
        a = s.scalar(select(Annotator).join(Participant, Participant.annotator_id == Annotator.id))
        assert a.name == f"p1@s{st['id']}.3" and a.id != named.id
    again = participant(arena.app, "crowd", ids("p1"))
    assert again.get("/api/next").get_json()["progress"]["done"] == 1


def test_an_unexpected_error_page_names_the_status(app):
    @app.get("/boom-for-test")
    def boom():
        raise RuntimeError("planted")

    r = app.test_client().get("/boom-for-test", headers={"Accept": "text/html"})
    page = r.get_data(as_text=True)
    assert r.status_code == 500 and "<h1>Internal Server Error</h1>" in page and "property object" not in page


def _set(arena, name, **fields):
    from evalapp.arena.studies import update_study
    update_study(arena.db, name, **fields)


def test_closing_a_study_refuses_its_pending_pairs_and_serves_nothing_more(arena):
    from evalapp import create_app
    from evalapp.arena.studies import update_study

    crowd_study(arena)
    other = create_app(dict(arena.app.config))  # a second server process: its own database engine and caches
    c = participant(arena.app, "crowd", ids("p1"))
    pending = c.get("/api/next").get_json()["assignment"]
    other_pair = participant(other, "crowd", ids("p2"))
    other_pending = other_pair.get("/api/next").get_json()["assignment"]
    update_study(other.extensions["evalapp.db"], "crowd", active=False)  # closed through the other one
    r = vote(c, pending)
    assert r.status_code == 410 and "closed" in r.get_json()["message"]
    assert vote(other_pair, other_pending).status_code == 410
    r = c.get("/api/next")
    assert r.status_code == 410 and "closed" in r.get_json()["message"]
    _set(arena, "crowd", active=True)
    assert vote(c, c.get("/api/next").get_json()["assignment"]).status_code == 201
    other.extensions["evalapp.db"].dispose()


def test_making_a_crowd_study_private_closes_it_for_its_participants(arena):
    crowd_study(arena)
    c = participant(arena.app, "crowd", ids("p1"))
    pending = c.get("/api/next").get_json()["assignment"]
    _set(arena, "crowd", public=False)
    assert vote(c, pending).status_code == 410
    assert c.get("/api/next").status_code == 410
    assert c.get("/judge").status_code == 410


class Http:
    """Real HTTP requests to the app served by waitress: one cookie jar per client (a browser)."""

    def __init__(self, base: str) -> None:
        self.base = base

    def open(self, pid: str, forwarded: str | None = None, study: str = "crowd"):
        import http.cookiejar
        import urllib.error
        import urllib.parse
        import urllib.request

        opener = urllib.request.build_opener(urllib.request.HTTPCookieProcessor(http.cookiejar.CookieJar()))
        req = urllib.request.Request(f"{self.base}/s/{study}?{urllib.parse.urlencode(ids(pid))}")
        if forwarded is not None:
            req.add_header("X-Forwarded-For", forwarded)
        try:
            with opener.open(req, timeout=30) as r:
                return r.status, r.read().decode(), dict(r.headers)
        except urllib.error.HTTPError as e:
            return e.code, e.read().decode(), dict(e.headers)


def n_participants(arena) -> int:
    from sqlalchemy import func
    with arena.db.session() as s:
        return s.scalar(select(func.count(Participant.id)))


def test_places_cap_participants_also_when_they_come_at_once(arena):
    import concurrent.futures

    from tests.helpers.browser import serving

    crowd_study(arena, places=3, return_url="https://app.prolific.com/submissions/complete?cc=NOCODE")
    arena.app.config["CROWD_NEW_PER_ADDRESS"] = 0  # no per-address limit here
    with serving(arena.app, threads=8) as base:
        h = Http(base)
        with concurrent.futures.ThreadPoolExecutor(8) as pool:
            got = list(pool.map(lambda i: h.open(f"p{i}")[0], range(8)))
        assert sorted(got) == [200] * 3 + [409] * 5 and n_participants(arena) == 3
        status, page, _ = h.open("late")
        assert status == 409 and "This study is full" in page and "all its 3 places are taken" in page
        assert 'href="https://app.prolific.com/submissions/complete?cc=NOCODE"' in page
        admitted = [f"p{i}" for i, s in enumerate(got) if s == 200]
        assert h.open(admitted[0])[0] == 200  # a participant let in comes back
    assert n_participants(arena) == 3


def test_new_participants_are_limited_per_address_and_forwarded_only_from_trusted_proxies(arena):
    from tests.helpers.browser import serving

    crowd_study(arena)
    arena.app.config.update(CROWD_NEW_PER_ADDRESS=3, CROWD_NEW_WINDOW_S=600, TRUSTED_PROXIES="")
    with serving(arena.app, clear_untrusted_proxy_headers=False) as base:  # the header reaches the app: its call
        h = Http(base)
        assert [h.open(f"a{i}", forwarded=f"9.9.9.{i}")[0] for i in range(3)] == [200] * 3
        status, page, headers = h.open("a3", forwarded="9.9.9.3")  # the header is anyone's: not believed
        assert status == 429 and "too many new participants" in page and int(headers["Retry-After"]) > 500
        assert h.open("a0")[0] == 200  # coming back is not a new participant

        arena.app.config["TRUSTED_PROXIES"] = "127.0.0.1, ::1"  # now the proxy (loopback here) is trusted
        assert [h.open(f"b{i}", forwarded="203.0.113.7")[0] for i in range(3)] == [200] * 3
        assert h.open("b3", forwarded="203.0.113.7")[0] == 429
        assert h.open("b4", forwarded="1.2.3.4, 203.0.113.7")[0] == 429  # a client's own entry on the left
        assert h.open("c0", forwarded="203.0.113.8")[0] == 200  # another client behind the same proxy
        assert h.open("c1")[0] == 429  # no header from the trusted proxy: its own address, already at the limit
    assert n_participants(arena) == 7


def test_the_completion_code_is_only_for_votes_that_met_the_watch_rule(arena):
    from evalapp.arena.payments import payment_records
    from tests.helpers.crowd import backdate

    crowd_study(arena, quota=2, completion_code="CODE9")
    lazy = participant(arena.app, "crowd", ids("lazy"))
    first = lazy.get("/api/next").get_json()
    assert all(lazy.get(first[side]["url"]).status_code == 200 for side in ("left", "right"))
    assert vote(lazy, first["assignment"]).status_code == 201  # at once: there is no rule yet
    _set(arena, "crowd", min_watch="30")
    careful = participant(arena.app, "crowd", ids("careful"))
    for c in (lazy, careful):
        for _ in range(2 if c is careful else 1):
            pair = c.get("/api/next").get_json()
            assert all(c.get(pair[side]["url"]).status_code == 200 for side in ("left", "right"))  # watched
            backdate(arena.db, pair["assignment"], 31)
            assert vote(c, pair["assignment"]).status_code == 201
    got = lazy.get("/api/next").get_json()
    assert got["completion"] is None and "1 of 2 pairs short of the watch rule" in got["message"]
    page = lazy.get("/s/crowd/complete").get_data(as_text=True)
    assert "CODE9" not in page and "No completion code" in page
    assert careful.get("/api/next").get_json()["completion"]["code"] == "CODE9"
    rows = {r["participant_id"]: r for r in payment_records(arena.db, "crowd")}
    assert rows["careful"]["watch_rule"] == "met" and rows["careful"]["completion_code"] == "CODE9"
    assert rows["lazy"]["completion_code"] == "" and rows["lazy"]["watch_rule"].startswith("1 of 2 pairs short")
    assert "s left" in rows["lazy"]["watch_rule"]


def test_a_script_that_reports_watching_videos_it_never_loaded_gets_no_code(arena):
    from evalapp.arena.payments import payment_records
    from tests.helpers.crowd import backdate

    crowd_study(arena, quota=2, min_watch="80%", completion_code="CODE9")
    bot, person = participant(arena.app, "crowd", ids("bot")), participant(arena.app, "crowd", ids("person"))
    for c in (bot, person):
        for _ in range(2):
            pair = c.get("/api/next").get_json()
            if c is person:  # a browser asks for both videos; the script only reports having watched them
                assert all(c.get(pair[side]["url"], headers={"Range": "bytes=0-99"}).status_code == 206
                           for side in ("left", "right"))
            backdate(arena.db, pair["assignment"], 30)
            assert vote(c, pair["assignment"], watched_ms={"left": 60_000, "right": 60_000}).status_code == 201
    got = bot.get("/api/next").get_json()
    assert got["completion"] is None and "the left and right video never loaded" in got["message"]
    assert person.get("/api/next").get_json()["completion"]["code"] == "CODE9"
    rows = {r["participant_id"]: r for r in payment_records(arena.db, "crowd")}
    assert rows["bot"]["watch_rule"].startswith("2 of 2 pairs short") and rows["bot"]["completion_code"] == ""
    assert rows["person"]["watch_rule"] == "met"
