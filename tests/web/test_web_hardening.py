"""Hostile admin input (issue 15, items 3-5): no 500 on odd ids, non-ASCII digits or mathtext names; exports
that neutralise formulas, HTML and TeX in names; names that would break the app refused with a 400."""
from __future__ import annotations

import csv
import io

import pytest

from evalapp.store.models import Agent, Annotator, Study
from tests.helpers.arena import judge_some, signed_in, signed_in_admin
from tests.helpers.rows import rename

BIG = "9" * 25  # far beyond int64


def test_unknown_study_is_404_on_every_download(arena):
    c = signed_in_admin(arena)
    for url in ("/admin/export/judgments.csv?study=nope", "/admin/export/judgments.jsonl?study=nope",
                "/leaderboard.csv?study=nope", "/leaderboard/plots/ratings.png?study=nope"):
        r = c.get(url)
        assert r.status_code == 404 and "nope" in r.get_data(as_text=True), url


@pytest.mark.parametrize("raw", [BIG, "9223372036854775808", "٣", "²"])
def test_ids_beyond_int64_or_not_ascii_in_urls_are_404(arena, raw):
    c = signed_in_admin(arena)
    for url in (f"/admin/annotators/{raw}/exclude", f"/admin/jobs/{raw}/cancel"):
        assert c.post(url, data={"csrf_token": c.csrf, "excluded": "1"}).status_code == 404, url


@pytest.mark.parametrize("raw", ["²", "٣", "1²", BIG, "-1", " "])
def test_gold_pair_ids_take_only_ascii_digits(arena, raw):
    c = signed_in_admin(arena)
    r = c.post("/admin/gold", data={"csrf_token": c.csrf, "video_a": raw, "video_b": "1", "expected": "a"})
    assert r.status_code == 400 and "video_a" in r.get_data(as_text=True)


@pytest.mark.parametrize("field", ["episodes", "steps", "seed"])
def test_job_numbers_take_only_ascii_digits_and_start_nothing(arena, field):
    c = signed_in_admin(arena)
    form = {"csrf_token": c.csrf, "agents": "noop", "tasks": "collect_wood", "episodes": "1", "steps": "10",
            "seed": "0", field: "٣"}
    r = c.post("/admin/jobs", data=form, headers={"Accept": "application/json"})
    assert r.status_code == 400 and field in r.get_json()["error"] and "0-9" in r.get_json()["error"]
    assert c.get("/admin/jobs.json").get_json()["jobs"] == []


def test_a_mathtext_agent_name_does_not_break_the_plots(arena):
    judge_some(arena, 8)
    rename(arena.db, Agent, "GROOT", r"m$\bogus{$x")  # stored before names were checked
    c = signed_in_admin(arena)
    for name in ("ratings", "winrate", "history"):
        r = c.get(f"/leaderboard/plots/{name}.png")
        assert r.status_code == 200 and r.data[:8] == b"\x89PNG\r\n\x1a\n", name
    assert c.get("/leaderboard").status_code == 200


def test_exports_neutralise_formulas_html_and_tex_in_names(arena):
    judge_some(arena, 8)
    rename(arena.db, Agent, "GROOT", "=HYPERLINK(\"http://x\")")
    rename(arena.db, Agent, "STEVE-1", "<img src=x onerror=alert(1)>|@x")
    rename(arena.db, Annotator, "judge", "+cmd|' /C calc'!A0")
    c = signed_in_admin(arena)
    rows = list(csv.DictReader(io.StringIO(c.get("/admin/export/judgments.csv").get_data(as_text=True))))
    cells = {v for r in rows for v in r.values()}
    assert "'=HYPERLINK(\"http://x\")" in cells and "'+cmd|' /C calc'!A0" in {r["annotator"] for r in rows}
    assert not [v for v in cells if v[:1] in ("=", "+", "-", "@", "\t", "\r")]  # no numeric text column here
    board = list(csv.DictReader(io.StringIO(c.get("/leaderboard.csv").get_data(as_text=True))))
    assert {r["name"] for r in board} >= {"'=HYPERLINK(\"http://x\")", "VPT(bc)"}
    assert all(float(r["elo"]) for r in board)  # numbers stay numbers
    md = c.get("/leaderboard.markdown").get_data(as_text=True)
    assert "<img" not in md and "&lt;img src=x onerror=alert(1)&gt;\\|@x" in md
    tex = c.get("/leaderboard.latex").get_data(as_text=True)
    assert r"\textless{}img" in tex and "<img" not in tex


def test_latex_anchor_comment_line_is_escaped(arena):
    judge_some(arena, 6)
    rename(arena.db, Agent, "VPT(bc)", "V%\n\\input{x}")
    arena.app.config["ANCHOR"] = "V%\n\\input{x}"
    tex = signed_in_admin(arena).get("/leaderboard.latex").get_data(as_text=True)
    anchor = [line for line in tex.splitlines() if line.startswith("% Anchor:")]
    assert anchor == [r"% Anchor: V\% \textbackslash{}input\{x\} = 1500"]
    assert not any(line.startswith("\\input") for line in tex.splitlines())


BAD_NAMES = ["a/b", "..", "a\\b", "nul\x00x", "two\nlines", "tab\tx", "rtl\u202eevil", "iso\u2066x"]


@pytest.mark.parametrize("bad", BAD_NAMES)
def test_bad_annotator_and_study_names_are_400_and_store_nothing(arena, bad):
    c = signed_in_admin(arena)
    r = c.post("/admin/annotators", data={"name": bad, "csrf_token": c.csrf})
    assert r.status_code == 400 and "annotator name cannot be" in r.get_data(as_text=True)
    r = c.post("/admin/studies", data={"name": bad, "csrf_token": c.csrf})
    assert r.status_code == 400 and "study name cannot be" in r.get_data(as_text=True)
    from sqlalchemy import select
    if "\x00" in bad and arena.db.is_postgres:  # PostgreSQL text holds no NUL at all (nor can a query name one)
        return
    with arena.db.session() as s:
        assert s.scalar(select(Annotator).where(Annotator.name == bad)) is None
        assert s.scalar(select(Study).where(Study.name == bad)) is None


def test_names_already_stored_keep_working(arena):
    """The rule is for new names: an agent stored with a bidi control before it is still rated and exported."""
    judge_some(arena, 4)
    rename(arena.db, Agent, "GROOT", "GR\u202eOOT")
    c = signed_in_admin(arena)
    assert c.get("/leaderboard").status_code == 200 and "GR\u202eOOT" in c.get("/leaderboard.csv").get_data(as_text=True)


def test_bodies_over_the_limit_are_413_before_anything_parses_them(arena):
    """MAX_CONTENT_LENGTH (1 MiB) on every route, signed in or not; the reference upload alone takes more, and
    only from an admin (its 2 MiB of junk reaches the handler, which says it is not a video)."""
    def big():
        return {"file": (io.BytesIO(b"\0" * (2 * 1024 * 1024)), "big.mp4")}

    admin = signed_in_admin(arena)
    _, token = arena.annotator("ann")
    ann, anon = signed_in(arena.app, token), arena.app.test_client()
    assert anon.post("/admin/annotators", data=b"a" * (2 * 1024 * 1024),
                     content_type="application/x-www-form-urlencoded").status_code == 413
    assert admin.post("/admin/annotators", data={"csrf_token": admin.csrf, "name": "x" * (2 * 1024 * 1024)}
                      ).status_code == 413
    for c in (anon, ann):
        r = c.post("/admin/references/collect_wood", data={**big(), "csrf_token": getattr(c, "csrf", "")},
                   content_type="multipart/form-data")
        assert r.status_code == 413
    r = admin.post("/admin/references/collect_wood", data={**big(), "csrf_token": admin.csrf},
                   content_type="multipart/form-data")
    assert r.status_code == 400 and "cannot decode" in r.get_data(as_text=True)
