"""Small samples on the leaderboard, through the real app and the real CLI on one temporary instance: after three
judgments the page, every download and `evalapp leaderboard` say "too few judgments (n = ...)" where a number would
speak too loudly (position effect, BT and its intervals, win rates), and give the numbers once there are enough.
Both also say in one line how the intervals were made (every bootstrap round anchored) and show the Elo over orders.
"""
from __future__ import annotations

import csv
import io
import json
import re

from click.testing import CliRunner

from evalapp.cli import main
from evalapp.ratings.minimums import MIN_POSITION_JUDGMENTS
from tests.helpers.arena import AGENTS, bearer, signed_in
from tests.helpers.rows import add_judgments

ANCHORED = "each round anchored at VPT(bc) = 1500 (intervals of the gap to the anchor)"


def judge(arena, n):
    """n judgments over the API by one annotator (left always wins)."""
    _, token = arena.annotator("judge")
    c = arena.app.test_client()
    for _ in range(n):
        pair = c.get("/api/next", headers=bearer(token)).get_json()
        r = c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "left"}, headers=bearer(token))
        assert r.status_code == 201


def cli(arena, monkeypatch, *args):
    monkeypatch.setenv("EVALAPP_DATABASE_URL", arena.app.config["DATABASE_URL"])  # SQLite file or PostgreSQL
    res = CliRunner().invoke(main, ["--instance", arena.app.config["INSTANCE"], "leaderboard", *args],
                             catch_exceptions=False)
    assert res.exit_code == 0 and "Traceback" not in res.output, res.output
    return res.output


def test_three_judgments_say_too_few_on_the_page_downloads_and_cli(arena, monkeypatch):
    judge(arena, 3)
    _, token = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, token)
    board = json.loads(c.get("/leaderboard.json").data)
    assert board["position_effect"]["too_few"] == "too few judgments (n = 3)"
    games = {r["name"]: r["games"] for r in board["agents"]}
    assert sum(games.values()) == 6

    html = c.get("/leaderboard").get_data(as_text=True)
    text = re.sub(r"<[^>]+>", "", html)  # what the reader sees
    assert "Position effect (left advantage): too few judgments (n = 3)" in text
    assert not re.search(r"Position effect \(left advantage\): -?\d", text)
    assert ANCHORED in text and "Elo over orders" in text and "100 random orders of the same judgments" in text
    overall = re.sub(r"<[^>]+>", "", html.split("<h2>Overall</h2>")[1].split("<tbody>")[1].split("</tbody>")[0])
    for name, n in games.items():  # every agent has fewer than 10 judgments: no BT interval, no win rate
        assert overall.count(f"too few judgments (n = {n})") >= 3, (name, n)
    assert "[" not in overall  # no interval anywhere in the rows

    rows = list(csv.DictReader(io.StringIO(c.get("/leaderboard.csv").get_data(as_text=True))))
    for r in rows:
        assert r["bt_ci_low"] == r["win_rate"] == f"too few judgments (n = {games[r['name']]})"
    for fmt in ("markdown", "latex"):
        text = c.get(f"/leaderboard.{fmt}").get_data(as_text=True)
        assert "Position effect (left advantage): too few judgments (n = 3)" in text and "random orders" in text
        assert "each round anchored at VPT" in text

    out = cli(arena, monkeypatch)
    assert "Position effect (left advantage): too few judgments (n = 3)" in out
    assert "Intervals: 95% bootstrap (1000 rounds), " + ANCHORED in out
    assert "Elo med" in out and "too few judgments (n = " in out.splitlines()[2]
    assert json.loads(cli(arena, monkeypatch, "--format", "json"))["position_effect"]["judgments"] == 3


def test_enough_judgments_give_numbers(arena, monkeypatch):
    # 36 judgments with both sides, as stored rows of the same instance: enough for every minimum
    seq = []
    for i in range(MIN_POSITION_JUDGMENTS + 6):
        left, right = (AGENTS[i % 3], AGENTS[(i + 1) % 3]) if i % 2 else (AGENTS[(i + 1) % 3], AGENTS[i % 3])
        seq.append((left, right, ("left", "right")[(i // 3) % 2], "collect_wood"))
    add_judgments(arena.db, seq)
    _, token = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, token)
    board = json.loads(c.get("/leaderboard.json").data)
    pe = board["position_effect"]
    assert pe["too_few"] is None and pe["judgments"] == len(seq) and pe["ci_low"] <= pe["elo"] <= pe["ci_high"]
    for r in board["agents"]:
        assert r["too_few"] == {} and r["bt_ci_low"] is not None and r["elo_low"] <= r["elo_median"] <= r["elo_high"]
    vpt = {r["name"]: r for r in board["agents"]}["VPT(bc)"]
    assert vpt["bt"] == vpt["bt_ci_low"] == vpt["bt_ci_high"] == 1500.0
    html = c.get("/leaderboard").get_data(as_text=True)
    text = re.sub(r"<[^>]+>", "", html)
    assert re.search(r"Position effect \(left advantage\): -?\d+\.\d Elo \[-?\d+\.\d, -?\d+\.\d\]", text)
    assert "too few judgments" not in html.split("<h2>Overall</h2>")[1].split("</table>")[0]
    out = cli(arena, monkeypatch, "--bootstrap", "200")
    assert re.search(r"Position effect \(left advantage\): -?[\d.]+ Elo \[", out)
    assert "Intervals: 95% bootstrap (200 rounds), " + ANCHORED in out
