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
    for r in rows:  # number columns hold numbers or nothing; the note says why
        assert r["bt_ci_low"] == r["win_rate"] == ""
        assert f"too few judgments (n = {games[r['name']]})" in r["note"] and "win rate withheld" in r["note"]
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


def test_the_csv_reads_into_numeric_columns_with_agents_below_the_minimums(empty_arena, monkeypatch):
    """`evalapp leaderboard --format csv` as a data scientist reads it: every number column is numeric in pandas
    (empty where a number was withheld), and the note column says why. HUMAN has 2 judgments, GROOT 12, the anchor
    14: below and above the minimums in one table."""
    import pandas as pd

    from evalapp.ratings.formats import COLUMNS

    judgments = [("GROOT", "VPT(bc)", "left" if i % 3 else "right", "collect_wood") for i in range(12)]
    judgments += [("HUMAN", "VPT(bc)", "left", "collect_wood"), ("VPT(bc)", "HUMAN", "right", "collect_wood")]
    add_judgments(empty_arena.db, judgments)
    out = cli(empty_arena, monkeypatch, "--format", "csv", "--bootstrap", "50", "--elo-orders", "10")
    frame = pd.read_csv(io.StringIO(out))
    assert list(frame.columns) == [k for k, _ in COLUMNS] + ["provisional", "note"]
    for key, _ in COLUMNS[1:]:
        assert pd.api.types.is_numeric_dtype(frame[key]), (key, frame[key].tolist())
    assert pd.api.types.is_bool_dtype(frame["provisional"])
    rows = frame.set_index("name")
    assert pd.isna(rows.loc["HUMAN", "bt_ci_low"]) and pd.isna(rows.loc["HUMAN", "win_rate"])
    assert rows.loc["HUMAN", "note"].startswith("too few judgments (n = 2)")
    assert rows.loc["GROOT", "bt_ci_low"] < rows.loc["GROOT", "bt"] < rows.loc["GROOT", "bt_ci_high"]
    assert pd.isna(rows.loc["GROOT", "note"])
    assert rows.loc["HUMAN", "provisional"]
    # the LaTeX table: the essential columns by default, a mark and a footnote for what was withheld
    tex = cli(empty_arena, monkeypatch, "--format", "latex", "--bootstrap", "50", "--elo-orders", "0")
    assert r"\begin{tabular}{lrrrrrr}" in tex and "HUMAN$^{1}$" in tex
    assert r"\footnotesize $^{1}$ too few judgments (n = 2)" in tex and "too few judgments (n = 2) &" not in tex
    wide = cli(empty_arena, monkeypatch, "--format", "latex", "--columns", "all", "--bootstrap", "0")
    assert r"\begin{tabular}{l" + "r" * (len(COLUMNS) - 1) + "}" in wide
    res = CliRunner().invoke(main, ["--instance", empty_arena.app.config["INSTANCE"], "leaderboard", "--columns",
                                    "bt_low"])
    assert res.exit_code == 1 and "'bt_low' is not a column" in res.output and "Did you mean 'bt_ci_low'?" in res.output
