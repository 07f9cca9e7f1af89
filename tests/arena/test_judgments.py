"""What a valid judgment is, recording it once, taking it back."""
from __future__ import annotations

import pytest

from evalapp.arena import judgments, serving, studies
from evalapp.errors import Forbidden, Gone, NotFound


@pytest.fixture
def served(pool):
    ann = pool.annotator("a")
    return pool, ann, serving.next_assignment(pool.db, ann)


def test_a_judgment_is_stored_once_and_counted(served):
    pool, ann, p = served
    view, created = judgments.submit_judgment(pool.db, ann, p.assignment_id, "left", watched_ms={"left": 1500})
    assert created and view["outcome"] == "left" and view["done"] == 1
    again, created = judgments.submit_judgment(pool.db, ann, p.assignment_id, "right")
    assert not created and again["outcome"] == "left" and again["done"] == 1


def test_a_forced_choice_study_refuses_a_tie_and_a_study_with_ties_takes_one(served):
    pool, ann, p = served
    with pytest.raises(judgments.InvalidJudgment, match="forced choice"):
        judgments.submit_judgment(pool.db, ann, p.assignment_id, "tie")
    studies.update_study(pool.db, "default", allow_ties=True)
    assert judgments.submit_judgment(pool.db, ann, p.assignment_id, "tie")[0]["outcome"] == "tie"


def test_values_the_study_or_rubric_does_not_allow(served):
    pool, ann, p = served
    with pytest.raises(judgments.InvalidJudgment, match="outcome must be one of"):
        judgments.submit_judgment(pool.db, ann, p.assignment_id, "up")
    top = len(p.task["rubric"])
    with pytest.raises(judgments.InvalidJudgment, match=f"levels.left must be between 0 and {top - 1}"):
        judgments.submit_judgment(pool.db, ann, p.assignment_id, "left", levels={"left": top})
    with pytest.raises(judgments.InvalidJudgment, match="watched_ms.right must be a number"):
        judgments.submit_judgment(pool.db, ann, p.assignment_id, "left", watched_ms={"right": "long"})


def test_someone_elses_or_no_assignment(served):
    pool, ann, p = served
    other = pool.annotator("b")
    with pytest.raises(judgments.NotYours) as e:
        judgments.submit_judgment(pool.db, other, p.assignment_id, "left")
    assert isinstance(e.value, Forbidden)
    with pytest.raises(judgments.NoAssignment) as e:
        judgments.submit_judgment(pool.db, ann, p.assignment_id + 1000, "left")
    assert isinstance(e.value, NotFound)


def test_an_expired_assignment_is_gone(pool):
    ann = pool.annotator("a")
    p = serving.next_assignment(pool.db, ann, ttl_s=-1)
    with pytest.raises(judgments.Expired) as e:
        judgments.submit_judgment(pool.db, ann, p.assignment_id, "left")
    assert isinstance(e.value, Gone) and e.value.status == 410


def test_a_vote_undone_leaves_the_pair_open_for_the_next_one(served):
    pool, ann, p = served
    with pytest.raises(judgments.TooLateToUndo, match="no vote to undo"):
        judgments.undo_judgment(pool.db, ann, p.assignment_id)
    judgments.submit_judgment(pool.db, ann, p.assignment_id, "left")
    assert judgments.undo_judgment(pool.db, ann, p.assignment_id) == {"assignment": p.assignment_id, "undone": True,
                                                                      "done": 0}
    assert serving.next_assignment(pool.db, ann).assignment_id == p.assignment_id
    view, created = judgments.submit_judgment(pool.db, ann, p.assignment_id, "right")
    assert created and view["outcome"] == "right" and view["done"] == 1


def test_a_closed_study_takes_no_more_votes(served):
    pool, ann, p = served
    studies.update_study(pool.db, "default", active=False)
    with pytest.raises(studies.StudyClosed, match="was closed"):
        judgments.submit_judgment(pool.db, ann, p.assignment_id, "left")
