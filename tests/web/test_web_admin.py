"""Admin pages: overview, annotators, the leaderboard with plots and downloads, the de-blinded export."""
from __future__ import annotations

import csv
import io
import json
import re

from tests.helpers.arena import AGENTS, judge_some, signed_in


def test_admin_home_lists_agents_tasks_annotators_and_adds_one(arena):
    _, token = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, token)
    html = c.get("/admin").get_data(as_text=True)
    for name in AGENTS:
        assert name in html
    assert "Collect wood" in html and "boss" in html
    # the form is CSRF-protected
    assert c.post("/admin/annotators", data={"name": "carol"}).status_code == 400
    r = c.post("/admin/annotators", data={"name": "carol", "csrf_token": c.csrf})
    assert r.status_code == 201
    link = re.search(r'id="new-link">([^<]+)<', r.get_data(as_text=True)).group(1)
    assert "/login/" in link
    carol = arena.app.test_client()
    assert carol.get(link.replace("http://localhost", "")).status_code == 302
    assert carol.get("/api/next").status_code == 200
    # a duplicate name is refused with a message, not a 500
    r = c.post("/admin/annotators", data={"name": "carol", "csrf_token": c.csrf})
    assert r.status_code == 400 and "already exists" in r.get_data(as_text=True)


def test_leaderboard_page_plots_downloads_and_export(arena):
    judge_some(arena, 12)
    _, token = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, token)
    html = c.get("/leaderboard").get_data(as_text=True)
    assert "12 judgments" in html
    for name in AGENTS:
        assert name in html
    assert "VPT(bc)</strong> = 1500" in html
    assert "Win rate matrix" in html and "Group: collect" in html and "Group: build" in html

    for plot in ("ratings", "winrate", "history"):
        r = c.get(f"/leaderboard/plots/{plot}.png")
        assert r.status_code == 200 and r.mimetype == "image/png" and r.data[:8] == b"\x89PNG\r\n\x1a\n", plot
    assert c.get("/leaderboard/plots/nope.png").status_code == 404

    r = c.get("/leaderboard.json")
    assert r.status_code == 200 and "attachment" in r.headers["Content-Disposition"]
    board = json.loads(r.data)
    assert board["anchor"]["agent"] == "VPT(bc)" and board["anchor"]["rating"] == 1500
    rows = {a["name"]: a for a in board["agents"]}
    assert rows["VPT(bc)"]["elo"] == 1500
    assert sum(a["games"] for a in board["agents"]) == 24
    # the name sorting first always won and the last always lost, whatever pairs were drawn: GROOT is undefeated
    # and above the anchor, VPT(bc) never won, and the board lists agents by rating. (That GROOT *leads* is not
    # implied: with few GROOT games, STEVE-1's many wins over VPT(bc) can out-score it under online Elo.)
    assert rows["GROOT"]["losses"] == 0 and rows["GROOT"]["wins"] > 0 and rows["GROOT"]["elo"] > 1500
    assert rows["VPT(bc)"]["wins"] == 0
    elos = [a["elo"] for a in board["agents"]]
    assert elos == sorted(elos, reverse=True)
    csv_rows = list(csv.DictReader(io.StringIO(c.get("/leaderboard.csv").get_data(as_text=True))))
    assert {r["name"] for r in csv_rows} == set(AGENTS)
    assert c.get("/leaderboard.markdown").get_data(as_text=True).startswith("| Agent")
    assert "\\begin{tabular}" in c.get("/leaderboard.latex").get_data(as_text=True)
    assert c.get("/leaderboard.xml").status_code == 404
    assert c.get("/leaderboard?study=nope").status_code == 404
    assert c.get("/leaderboard.json?group=build").status_code == 200

    r = c.get("/admin/export/judgments.csv")
    assert r.status_code == 200 and 'filename="judgments.csv"' in r.headers["Content-Disposition"]
    exported = list(csv.DictReader(io.StringIO(r.get_data(as_text=True))))
    assert len(exported) == 12
    assert [int(e["judgment_id"]) for e in exported] == sorted(int(e["judgment_id"]) for e in exported)
    assert all(e["agent_left"] in AGENTS and e["agent_right"] in AGENTS for e in exported)
    lines = c.get("/admin/export/judgments.jsonl").get_data(as_text=True).splitlines()
    assert len(lines) == 12 and json.loads(lines[0])["annotator"] == "judge"
    assert c.get("/admin/export/judgments.xlsx").status_code == 404


def test_excluding_an_annotator_leaves_their_judgments_out_of_the_leaderboard(arena):
    judge_some(arena, 6)
    admin_id, token = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, token)
    assert json.loads(c.get("/leaderboard.json").data)["judgments"] == 6
    from sqlalchemy import select
    from evalapp.store.models import Annotator
    with arena.db.session() as s:
        judge_id = s.scalar(select(Annotator.id).where(Annotator.name == "judge"))
    assert c.post(f"/admin/annotators/{judge_id}/exclude", data={"excluded": "1"}).status_code == 400  # CSRF
    r = c.post(f"/admin/annotators/{judge_id}/exclude", data={"excluded": "1", "csrf_token": c.csrf})
    assert r.status_code == 302
    assert json.loads(c.get("/leaderboard.json").data)["judgments"] == 0
    assert "include again" in c.get("/admin").get_data(as_text=True)
    assert len(c.get("/admin/export/judgments.jsonl").get_data(as_text=True).splitlines()) == 6  # kept
    c.post(f"/admin/annotators/{judge_id}/exclude", data={"excluded": "0", "csrf_token": c.csrf})
    assert json.loads(c.get("/leaderboard.json").data)["judgments"] == 6
    assert c.post("/admin/annotators/9999/exclude", data={"excluded": "1", "csrf_token": c.csrf}).status_code == 404
    assert c.post(f"/admin/annotators/{judge_id}/exclude", data={"excluded": "x", "csrf_token": c.csrf}).status_code == 400


def test_every_admin_list_of_annotators_and_gold_pairs_is_paginated(arena):
    from itertools import combinations

    from sqlalchemy import insert

    from evalapp.store.annotators import hash_token
    from evalapp.store.models import Annotator, GoldPair
    from tests.helpers.arena import bearer

    _, token = arena.annotator("boss", is_admin=True)
    arena.app.config["ANNOTATORS_PER_PAGE"] = 40
    with arena.db.write() as s:
        s.execute(insert(Annotator), [{"name": f"ann{i:03d}", "token_hash": hash_token(f"t{i}")} for i in range(249)])
        ids = sorted(v for vs in arena.videos.values() for v in vs)
        s.execute(insert(GoldPair), [{"video_a_id": a, "video_b_id": b, "expected": "a"}
                                     for a, b in list(combinations(ids, 2))[:60]])
    c = arena.app.test_client()
    h = bearer(token)
    home = c.get("/admin", headers=h).get_data(as_text=True)
    assert home.count("/exclude") == 40 and "page 1 of 7 (250 in all)" in home and "ann038" in home
    last = c.get("/admin?page=7", headers=h).get_data(as_text=True)
    assert last.count("/exclude") == 10 and "ann248" in last and "ann038" not in last
    page = c.get("/admin/annotators?page=2", headers=h).get_data(as_text=True)
    assert 'data-annotator="ann039"' in page and 'data-annotator="ann038"' not in page
    assert page.count('data-annotator="ann050"') == 2  # the quality table and the access table, same page
    assert "page 2 of 7 (250 in all)" in page and "page 1 of 2 (60 in all)" in page  # gold pairs: their own pager
    assert "page 2 of 2 (60 in all)" in c.get("/admin/annotators?gold_page=2", headers=h).get_data(as_text=True)
    assert c.get("/admin?page=x", headers=h).status_code == 400
    assert c.get("/admin?page=99", headers=h).status_code == 200  # past the end: an empty page


def test_quality_figures_may_lag_judgments_by_their_max_age_but_never_access(arena):
    from tests.helpers.arena import bearer

    _, token = arena.annotator("boss", is_admin=True)
    ann_id, ann = arena.annotator("ann")
    arena.app.config["QUALITY_MAX_AGE_S"] = 3600
    c, h = arena.app.test_client(), bearer(token)
    assert c.get("/admin/annotators", headers=h).status_code == 200
    pair = c.get("/api/next", headers=bearer(ann)).get_json()
    assert c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "left"},
                  headers=bearer(ann)).status_code == 201
    def judged(page: str) -> int:  # the judgments cell of ann's row in the quality table
        return int(re.search(r'data-annotator="ann"><td>ann</td>\s*<td>(\d+)</td>', page).group(1))

    assert judged(c.get("/admin/annotators", headers=h).get_data(as_text=True)) == 0  # within the age: as it was
    c.post(f"/admin/annotators/{ann_id}/disable", headers=h)
    access = c.get("/admin/annotators", headers=h).get_data(as_text=True).split('id="access"')[1]
    assert 'data-access="disabled"' in access  # access is read fresh
    arena.app.config["QUALITY_MAX_AGE_S"] = 0
    assert judged(c.get("/admin/annotators", headers=h).get_data(as_text=True)) == 1
