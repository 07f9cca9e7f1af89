"""The leaderboard dict and its five formats."""
import csv
import io
import json

import numpy as np
import pytest

from evalapp.ratings.elo import online_elo
from evalapp.ratings.leaderboard import FORMATS, build_leaderboard, format_leaderboard
from evalapp.ratings.trueskill_rating import trueskill_ratings

NAMES = ["GROOT", "VPT(bc)", "HUMAN", "STEVE-1(text)"]
TRUTH = np.array([1650.0, 1500.0, 1900.0, 1560.0])


def judgments(n, seed=0, tie_rate=0.1):
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 4, n)
    b = (a + rng.integers(1, 4, n)) % 4
    p = 1 / (1 + 10 ** ((TRUTH[b] - TRUTH[a]) / 400))
    s = (rng.random(n) < p).astype(float)
    s[rng.random(n) < tie_rate] = 0.5
    return a, b, s


def test_fields_sorting_counts_and_exact_anchor():
    a, b, s = judgments(800)
    board = build_leaderboard(NAMES, a, b, s, bootstrap=200, groups=["craft" if x % 2 else "build" for x in range(800)])
    assert board["anchor"] == {"agent": "VPT(bc)", "rating": 1500.0, "requested": "VPT(bc)", "note": None}
    rows = {r["name"]: r for r in board["agents"]}
    assert rows["VPT(bc)"]["elo"] == 1500.0 and rows["VPT(bc)"]["bt"] == 1500.0
    elos = [r["elo"] for r in board["agents"]]
    assert elos == sorted(elos, reverse=True) and board["agents"][0]["name"] == "HUMAN"
    raw = online_elo(a, b, s, 4)
    assert abs(rows["GROOT"]["elo"] - (raw[0] - raw[1] + 1500)) < 0.01
    mu, sig = trueskill_ratings(a, b, s, 4)
    assert abs(rows["HUMAN"]["trueskill_mu"] - mu[2]) < 1e-3 and abs(rows["HUMAN"]["trueskill_sigma"] - sig[2]) < 1e-3
    for k, name in enumerate(NAMES):
        r = rows[name]
        games = int(np.sum(a == k) + np.sum(b == k))
        wins = int(np.sum((a == k) & (s == 1)) + np.sum((b == k) & (s == 0)))
        ties = int(np.sum(((a == k) | (b == k)) & (s == 0.5)))
        assert (r["games"], r["wins"], r["ties"], r["losses"]) == (games, wins, ties, games - wins - ties)
        assert abs(r["win_rate"] - (wins + 0.5 * ties) / games) < 1e-4
        assert r["bt_ci_low"] <= r["bt"] <= r["bt_ci_high"] and 1 <= r["rank_low"] <= r["rank_high"] <= 4
        assert set(r) == {"name", "elo", "trueskill_mu", "trueskill_sigma", "games", "wins", "losses", "ties",
                          "win_rate", "bt", "bt_ci_low", "bt_ci_high", "rank_low", "rank_high"}
    assert set(board["groups"]) == {"craft", "build"} and len(board["groups"]["craft"]) == 4
    m = board["win_rate_matrix"]
    assert m["agents"] == NAMES and m["overall"][0][0] is None and set(m["by_group"]) == {"craft", "build"}
    assert abs(m["overall"][2][1] + m["overall"][1][2] - 1.0) < 1e-3
    assert board["position_effect"] is None
    json.dumps(board, allow_nan=False)  # JSON-ready


def test_missing_anchor_is_named_and_replaced():
    board = build_leaderboard(["zeta", "beta", "alpha"], [0, 1], [1, 0], [1.0, 0.5], bootstrap=20)
    # "alpha" never played: the first by name among agents with judgments is "beta"
    assert board["anchor"]["agent"] == "beta"
    assert "VPT(bc)" in board["anchor"]["note"] and "beta" in board["anchor"]["note"]
    rows = {r["name"]: r for r in board["agents"]}
    assert rows["beta"]["elo"] == 1500.0 and rows["alpha"]["bt"] is None and rows["alpha"]["games"] == 0


def test_settled_only_when_adjacent_intervals_are_disjoint():
    a, b, s = judgments(20000, seed=1, tie_rate=0.0)
    assert build_leaderboard(NAMES, a, b, s, bootstrap=200)["settled"] is True
    a, b, s = judgments(30, seed=1)
    assert build_leaderboard(NAMES, a, b, s, bootstrap=200)["settled"] is False


def test_position_effect_reported_with_sides():
    a, b, s = judgments(2000, seed=2)
    board = build_leaderboard(NAMES, a, b, s, bootstrap=100, left=np.arange(2000) % 2 == 0)
    pe = board["position_effect"]
    assert pe["ci_low"] < pe["elo"] < pe["ci_high"] and pe["ci_low"] < 0 < pe["ci_high"]  # no bias was planted


def test_same_seed_same_board():
    a, b, s = judgments(300, seed=3)
    one = build_leaderboard(NAMES, a, b, s, bootstrap=100, rng=np.random.default_rng(9))
    two = build_leaderboard(NAMES, a, b, s, bootstrap=100, rng=np.random.default_rng(9))
    assert one == two


@pytest.mark.parametrize("fmt", FORMATS)
def test_formats(fmt):
    a, b, s = judgments(400, seed=4)
    board = build_leaderboard(NAMES, a, b, s, bootstrap=50)
    out = format_leaderboard(board, fmt)
    if fmt == "json":
        assert json.loads(out) == json.loads(json.dumps(board))
    elif fmt == "csv":
        rows = list(csv.DictReader(io.StringIO(out)))
        assert [r["name"] for r in rows] == [r["name"] for r in board["agents"]]
        assert float(rows[0]["elo"]) == board["agents"][0]["elo"] and "bt_ci_low" in rows[0]
    elif fmt == "markdown":
        lines = out.splitlines()
        assert lines[0].startswith("| Agent |") and lines[1].startswith("|---|") and len([ln for ln in lines if ln.startswith("| ")]) == 5
    elif fmt == "latex":
        assert out.startswith("\\begin{tabular}") and "\\end{tabular}" in out and "STEVE-1(text)" in out
    else:
        assert "HUMAN" in out.splitlines()[2] and "Anchor: VPT(bc) = 1500" in out
    with pytest.raises(ValueError):
        format_leaderboard(board, "xml")


def test_latex_escapes_names():
    board = build_leaderboard(["a_b & c", "x%"], [0], [1], [1.0], bootstrap=0, anchor="x%")
    out = format_leaderboard(board, "latex")
    assert "a\\_b \\& c" in out and "x\\%" in out


def test_empty_study_and_no_agents():
    board = build_leaderboard(["B", "A"], [], [], [], bootstrap=100)
    assert board["anchor"]["agent"] == "A" and "no agent has judgments yet" in board["anchor"]["note"]
    assert all(r["games"] == 0 and r["win_rate"] is None for r in board["agents"]) and board["settled"] is False
    assert "Agent" in format_leaderboard(board, "table")
    empty = build_leaderboard([], [], [], [])
    assert empty["agents"] == [] and json.loads(format_leaderboard(empty, "json"))["anchor"]["note"] == "no agents"
