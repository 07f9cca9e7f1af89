"""The leaderboard of stored judgments, on hand-made outcomes."""
from __future__ import annotations

import pytest

from evalapp.arena.leaderboards import LeaderboardError, leaderboard
from evalapp.errors import NotFound
from evalapp.store.annotators import set_excluded

ORDER = ("GROOT", "VPT(bc)", "STEVE-1")  # the truth of the hand-made votes: the earlier in ORDER always wins


def stronger_wins(left, right):
    return "left" if ORDER.index(left) < ORDER.index(right) else "right"


def test_a_fresh_instance_has_an_empty_board_with_a_note(domain):
    board = leaderboard(domain.db, bootstrap=0)
    assert board["agents"] == [] and "no agents yet" in board["anchor"]["note"]


def test_the_board_orders_the_agents_as_the_votes_did_and_counts_them(pool):
    votes = pool.judge(pool.annotator("a"), 12, stronger_wins)
    board = leaderboard(pool.db, bootstrap=0)
    rows = {r["name"]: r for r in board["agents"]}
    assert [r["name"] for r in sorted(board["agents"], key=lambda r: -r["elo"])] == list(ORDER)
    assert rows["VPT(bc)"]["elo"] == pytest.approx(1500.0) and board["anchor"]["agent"] == "VPT(bc)"
    wins = {a: sum(1 for lv, rv, o in votes if pool.agent_of[lv if o == "left" else rv] == a) for a in ORDER}
    for a in ORDER:
        assert rows[a]["wins"] == wins[a] and rows[a]["wins"] + rows[a]["losses"] == rows[a]["games"]
    assert sum(r["games"] for r in rows.values()) == 2 * 12 and rows["GROOT"]["losses"] == 0


def test_an_excluded_annotators_votes_count_only_when_asked(pool):
    pool.judge(pool.annotator("good"), 6, stronger_wins)
    bad = pool.annotator("bad")
    pool.judge(bad, 6, lambda left, right: "right" if stronger_wins(left, right) == "left" else "left")
    set_excluded(pool.db, bad, True)
    counted = sum(r["games"] for r in leaderboard(pool.db, bootstrap=0)["agents"]) // 2
    everyone = leaderboard(pool.db, bootstrap=0, include_excluded=True)
    assert counted == 6 and sum(r["games"] for r in everyone["agents"]) // 2 == 12
    assert everyone["filters"]["include_excluded"] is True


def test_an_unknown_study_or_group_is_not_found_with_a_suggestion(pool):
    with pytest.raises(LeaderboardError, match="unknown study 'defualt'.*'default'") as e:
        leaderboard(pool.db, study="defualt", bootstrap=0)
    assert isinstance(e.value, NotFound) and not isinstance(e.value, ValueError)
    with pytest.raises(LeaderboardError, match="unknown task group 'bulid'.*did you mean 'build'"):
        leaderboard(pool.db, group="bulid", bootstrap=0)
