"""The leaderboard dict and its five formats: anchored intervals, Elo over orders, "too few judgments" below the
minimums."""
import csv
import io
import json

import numpy as np
import pytest

from evalapp.ratings.elo import online_elo
from evalapp.ratings.leaderboard import FORMATS, build_leaderboard, format_leaderboard
from evalapp.ratings.minimums import MIN_AGENT_JUDGMENTS, MIN_POSITION_JUDGMENTS, MIN_WIN_RATE_GAMES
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
        assert r["elo_low"] <= r["elo_median"] <= r["elo_high"] and r["too_few"] == {}
        assert set(r) == {"name", "elo", "elo_median", "elo_low", "elo_high", "trueskill_mu", "trueskill_sigma",
                          "glicko2", "glicko2_rd", "glicko2_volatility",
                          "games", "wins", "losses", "ties", "win_rate", "bt", "bt_ci_low", "bt_ci_high", "rank_low",
                          "rank_high", "holds_unless", "provisional", "too_few"}
    # the anchor's intervals are its value, exactly: every bootstrap round and every order is anchored
    v = rows["VPT(bc)"]
    assert v["bt_ci_low"] == v["bt_ci_high"] == v["elo_median"] == v["elo_low"] == v["elo_high"] == 1500.0
    assert board["notes"]["intervals"] == ("Intervals: 95% bootstrap (200 rounds), each round anchored at VPT(bc) = "
                                           "1500 (intervals of the gap to the anchor); rank intervals from the same "
                                           "rounds")
    assert "100 random orders of the same judgments, each anchored at VPT(bc) = 1500" in board["notes"]["elo_orders"]
    assert board["elo_orders"] == 100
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


def test_elo_over_orders_can_be_left_out():
    a, b, s = judgments(200, seed=5)
    board = build_leaderboard(NAMES, a, b, s, bootstrap=0, elo_orders=0)
    assert all(r["elo_median"] is None and r["elo_low"] is None for r in board["agents"])
    assert "not computed" in board["notes"]["elo_orders"] and "0 bootstrap rounds" in board["notes"]["intervals"]


def test_three_judgments_say_too_few_instead_of_numbers():
    # the case of issue 14: three judgments gave "Position effect (left advantage): 1034.7 Elo [413.4, 1065.2]"
    a, b, s = [0, 1, 2], [1, 2, 3], [1.0, 0.0, 1.0]
    board = build_leaderboard(NAMES, a, b, s, bootstrap=100, left=[True, False, True])
    assert board["position_effect"] == {"elo": None, "ci_low": None, "ci_high": None, "judgments": 3,
                                        "too_few": "too few judgments (n = 3)"}
    rows = {r["name"]: r for r in board["agents"]}
    g = rows["VPT(bc)"]  # the anchor: 2 judgments; its BT is its value by definition
    assert g["bt"] == 1500.0 and g["bt_ci_low"] is None and g["win_rate"] is None and g["rank_low"] is None
    assert g["too_few"] == {"intervals": "too few judgments (n = 2)", "win_rate": "too few judgments (n = 2)"}
    h = rows["HUMAN"]
    assert h["bt"] is None and h["elo_low"] is None and h["elo_median"] is not None and h["elo"] is not None
    assert h["too_few"]["bt"] == "too few judgments (n = 2)"
    assert board["settled"] is False
    m = board["win_rate_matrix"]
    assert m["min_games"] == MIN_WIN_RATE_GAMES and all(v is None for row in m["overall"] for v in row)
    assert m["games"][0][1] == 1
    table = format_leaderboard(board, "table")
    assert "Position effect (left advantage): too few judgments (n = 3)" in table and "1034" not in table
    assert "too few judgments (n = 2)" in table.splitlines()[2]
    rec = {r["name"]: r for r in csv.DictReader(io.StringIO(format_leaderboard(board, "csv")))}
    assert rec["HUMAN"]["bt"] == rec["HUMAN"]["bt_ci_low"] == rec["HUMAN"]["win_rate"] == ""
    assert rec["HUMAN"]["note"] == "too few judgments (n = 2): BT, intervals, win rate withheld"
    assert rec["VPT(bc)"]["bt"] == "1500.0" and rec["VPT(bc)"]["rank_low"] == ""
    assert rec["VPT(bc)"]["note"].startswith("too few judgments (n = 2): intervals")
    assert rec["HUMAN"]["games"] == "2" and float(rec["HUMAN"]["elo"]) > 1500
    for fmt in ("markdown", "latex"):
        out = format_leaderboard(board, fmt)
        assert "too few judgments (n = 2)" in out and "too few judgments (n = 3)" in out
        assert "each round anchored at VPT(bc) = 1500" in out and "random orders" in out
    assert json.loads(format_leaderboard(board, "json"))["position_effect"]["too_few"] == "too few judgments (n = 3)"


def test_minimums_at_their_boundaries():
    rng = np.random.default_rng(11)

    def board_of(n_sided, games_x, pair_games):
        # GROOT (0) vs VPT(bc) (1): pair_games; HUMAN (2) plays games_x against STEVE-1(text) (3); the rest fill up
        a = [0] * pair_games + [2] * games_x
        b = [1] * pair_games + [3] * games_x
        s = list((rng.random(pair_games + games_x) < 0.5).astype(float))
        left = [True] * n_sided
        pad = max(0, n_sided - len(a))
        a, b, s = a + [0] * pad, b + [3] * pad, s + [1.0] * pad
        return build_leaderboard(NAMES, a, b, s, bootstrap=50, left=(left + [False] * len(a))[:len(a)])

    lo = board_of(MIN_POSITION_JUDGMENTS - 1, MIN_AGENT_JUDGMENTS - 1, MIN_WIN_RATE_GAMES - 1)
    assert lo["position_effect"]["too_few"] == f"too few judgments (n = {MIN_POSITION_JUDGMENTS - 1})"
    rows = {r["name"]: r for r in lo["agents"]}
    assert rows["HUMAN"]["bt_ci_low"] is None and rows["HUMAN"]["win_rate"] is not None  # 9 games: a rate, no interval
    assert lo["win_rate_matrix"]["overall"][0][1] is None  # GROOT vs VPT(bc): 4 games
    # the anchor VPT(bc) needs enough judgments too, or every BT interval (of the gap to it) is withheld
    hi = board_of(MIN_POSITION_JUDGMENTS, MIN_AGENT_JUDGMENTS, max(MIN_WIN_RATE_GAMES, MIN_AGENT_JUDGMENTS))
    assert hi["position_effect"]["too_few"] is None and hi["position_effect"]["elo"] is not None
    assert hi["position_effect"]["judgments"] == MIN_POSITION_JUDGMENTS
    rows = {r["name"]: r for r in hi["agents"]}
    assert rows["HUMAN"]["bt_ci_low"] is not None and rows["HUMAN"]["rank_low"] is not None
    assert rows["HUMAN"]["too_few"] == {}
    assert hi["win_rate_matrix"]["overall"][0][1] is not None


def test_no_interval_when_the_anchor_itself_has_too_few_judgments():
    """GROOT and HUMAN have 12 judgments each against each other, the anchor VPT(bc) only 3: every BT interval is of
    the gap to the anchor, so none is shown (it would read "BT 238.8 [-1226.2, 1485.0]"), and the row says why."""
    names = ["GROOT", "HUMAN", "VPT(bc)"]
    a = [0] * 12 + [2, 0, 1]
    b = [1] * 12 + [0, 2, 2]
    s = [1.0, 0.0, 1.0, 1.0] * 3 + [0.0, 1.0, 0.0]
    board = build_leaderboard(names, a, b, s, bootstrap=100, anchor="VPT(bc)")
    rows = {r["name"]: r for r in board["agents"]}
    for name in ("GROOT", "HUMAN"):
        r = rows[name]
        assert r["games"] >= 10 and r["bt"] is not None  # enough judgments of its own: the rating is shown
        assert r["bt_ci_low"] is None and r["bt_ci_high"] is None and r["rank_low"] is None
        assert r["too_few"]["intervals"] == "the anchor VPT(bc) has too few judgments (n = 3)"
    text = format_leaderboard(board, "csv")
    assert "the anchor VPT(bc) has too few judgments (n = 3): intervals withheld" in text
    # with enough judgments of the anchor the intervals are back
    a2, b2, s2 = a + [2] * 10, b + [0] * 10, s + [1.0, 0.0] * 5
    rows = {r["name"]: r for r in build_leaderboard(names, a2, b2, s2, bootstrap=100, anchor="VPT(bc)")["agents"]}
    assert rows["GROOT"]["bt_ci_low"] is not None and "intervals" not in rows["GROOT"]["too_few"]
