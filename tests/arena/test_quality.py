"""Annotator quality and gold pairs, on hand-made votes."""
from __future__ import annotations

import pytest

from evalapp.arena.quality import GoldPairError, add_gold_pair, annotator_quality, set_quality_fractions
from evalapp.arena.studies import StudyError
from evalapp.errors import InvalidInput


def test_a_gold_pair_is_two_videos_of_one_task_stored_once(pool):
    a, b = pool.videos[("GROOT", "collect_wood")][0], pool.videos[("VPT(bc)", "collect_wood")][0]
    other = pool.videos[("GROOT", "build_snow_golems")][0]
    with pytest.raises(GoldPairError, match="expected must be one of a, b, tie") as e:
        add_gold_pair(pool.db, a, b, "left")
    assert isinstance(e.value, InvalidInput)
    with pytest.raises(GoldPairError, match="two different videos"):
        add_gold_pair(pool.db, a, a, "a")
    with pytest.raises(GoldPairError, match="must show the same task"):
        add_gold_pair(pool.db, a, other, "a")
    with pytest.raises(GoldPairError, match="there is no video 99999"):
        add_gold_pair(pool.db, a, 99999, "a")
    got = add_gold_pair(pool.db, a, b, "a")
    assert got["task"] == "collect_wood" and got["expected"] == "a"
    with pytest.raises(GoldPairError, match=f"already gold pair {got['id']}"):
        add_gold_pair(pool.db, b, a, "b")


def test_position_bias_and_gold_accuracy_by_hand(pool):
    ann = pool.annotator("lefty")
    votes = pool.judge(ann, 6, lambda left, right: "left")
    (l1, r1, _), (l2, r2, _) = votes[:2]
    add_gold_pair(pool.db, l1, r1, "a")  # the left video is a: lefty was right
    add_gold_pair(pool.db, r2, l2, "a")  # the right video is a: lefty was wrong
    q = {row["name"]: row for row in annotator_quality(pool.db)["annotators"]}["lefty"]
    assert q["judgments"] == 6 and q["left"] == q["decided"] == 6 and q["left_share"] == 1.0
    assert q["gold"] == 2 and q["gold_correct"] == 1 and q["gold_accuracy"] == 0.5


def test_repeat_and_gold_shares_together_are_at_most_one(pool):
    assert set_quality_fractions(pool.db, "default", repeat_fraction="0.25", gold_fraction=0.5) == {
        "study": "default", "repeat_fraction": 0.25, "gold_fraction": 0.5}
    with pytest.raises(StudyError, match="at most 1"):
        set_quality_fractions(pool.db, "default", repeat_fraction=0.6)
