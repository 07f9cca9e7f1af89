"""Judgments as rows for ratings, exports and plots: in judging order, de-blinded (``evalapp.arena.leaderboards``
turns them into the arrays ``evalapp.ratings`` takes).

One explicit ``select()`` joins each judgment to its assignment, the two videos, their agents, the task and the
annotator, in the order the judgments were stored (``judgment.id``: with ``BEGIN IMMEDIATE`` writes, id order is
commit order, which is what online Elo needs).

Sides and a/b: the annotator saw *left* and *right* (randomised when served). For the ratings, a
is the agent whose name sorts first in the pair and b the other (``left`` records whether a was
shown on the left, so the position effect can be measured); score 1 = a won, 0 = b won, 0.5 = tie.
"""
from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from typing import Optional

from sqlalchemy import Select, select
from sqlalchemy.orm import aliased

from ..clock import as_utc
from .db import Database
from .models import Agent, Annotator, Assignment, Judgment, Study, Task, Video


@dataclass(frozen=True)
class JudgmentRow:
    """One judgment, de-blinded (admin eyes only)."""

    id: int
    assignment_id: int
    study: str
    task: str
    group: str
    agent_left: str
    agent_right: str
    video_left_id: int
    video_right_id: int
    video_left_file: str
    video_right_file: str
    outcome: str  # left | right | tie | both_bad (rated as a tie)
    left_level: Optional[int]
    right_level: Optional[int]
    left_watched_ms: Optional[int]
    right_watched_ms: Optional[int]
    annotator: str
    annotator_excluded: bool
    repeat_of: Optional[int]  # assignment id this pair repeats (agreement checks)
    served_at: Optional[datetime]
    judged_at: Optional[datetime]
    criteria: Optional[dict] = None  # per-criterion answers: question -> left | right | same
    reason: Optional[str] = None
    served_frames: Optional[int] = None  # both videos served at this length (one padded or trimmed); None: as stored

    @property
    def agent_a(self) -> str:
        return min(self.agent_left, self.agent_right)

    @property
    def agent_b(self) -> str:
        return max(self.agent_left, self.agent_right)

    @property
    def a_on_left(self) -> bool:
        return self.agent_left <= self.agent_right

    @property
    def score_a(self) -> float:
        """1 = a won, 0 = b won, 0.5 = tie."""
        if self.outcome in ("tie", "both_bad"):
            return 0.5
        left_won = self.outcome == "left"
        return 1.0 if left_won == self.a_on_left else 0.0

    @property
    def outcome_ab(self) -> str:
        return {1.0: "a", 0.0: "b", 0.5: "tie"}[self.score_a]

    @property
    def winner(self) -> str:
        return "tie" if self.score_a == 0.5 else (self.agent_left if self.outcome == "left" else self.agent_right)


def judgments_query(study_id: Optional[int] = None, group: Optional[str] = None,
                    include_excluded: bool = False) -> Select:
    """The one select(): judgments with assignment, study, task, both videos and agents, annotator, by id."""
    lv, rv = aliased(Video), aliased(Video)
    la, ra = aliased(Agent), aliased(Agent)
    q = (select(Judgment.id, Judgment.assignment_id, Study.name, Task.id, Task.group, la.name, ra.name,
                lv.id, rv.id, lv.path, rv.path, Judgment.outcome, Judgment.left_level, Judgment.right_level,
                Judgment.left_watched_ms, Judgment.right_watched_ms, Annotator.name, Annotator.excluded,
                Assignment.repeat_of_id, Assignment.created_at, Judgment.created_at, Judgment.criteria,
                Judgment.reason, Assignment.frames)
         .join(Assignment, Judgment.assignment_id == Assignment.id)
         .join(Study, Judgment.study_id == Study.id)
         .join(Task, Assignment.task_id == Task.id)
         .join(lv, Assignment.left_video_id == lv.id).join(la, lv.agent_id == la.id)
         .join(rv, Assignment.right_video_id == rv.id).join(ra, rv.agent_id == ra.id)
         .join(Annotator, Judgment.annotator_id == Annotator.id)
         .order_by(Judgment.id))
    if study_id is not None:
        q = q.where(Judgment.study_id == study_id)
    if group is not None:
        q = q.where(Task.group == group)
    if not include_excluded:
        q = q.where(Annotator.excluded.is_(False))
    return q


def judgment_rows_of(db: Database, study_id: Optional[int] = None, group: Optional[str] = None,
                  include_excluded: bool = False) -> list[JudgmentRow]:
    """De-blinded judgments in judging order (of one study / task group, if given)."""
    with db.session() as s:
        rows = s.execute(judgments_query(study_id, group, include_excluded)).all()
    return [JudgmentRow(*r[:19], served_at=as_utc(r[19]), judged_at=as_utc(r[20]), criteria=r[21], reason=r[22],
                        served_frames=r[23])
            for r in rows]


def task_groups(db: Database) -> list[str]:
    """The task groups there are, sorted."""
    with db.session() as s:
        return sorted(set(s.scalars(select(Task.group))))


def competitors(db: Database, study: Optional[str] = None, group: Optional[str] = None) -> list[str]:
    """Agents that can appear on this leaderboard: those with videos for the study's tasks (in the group)."""
    with db.session() as s:
        q = select(Agent.name).join(Video, Video.agent_id == Agent.id).join(Task, Video.task_id == Task.id).distinct()
        if group is not None:
            q = q.where(Task.group == group)
        if study is not None:
            st = s.scalar(select(Study).where(Study.name == study))
            if st is not None and st.tasks is not None:
                q = q.where(Task.id.in_(list(st.tasks)))
            if st is not None and st.agents is not None:
                q = q.where(Agent.name.in_(list(st.agents)))
        return sorted(s.scalars(q))


def video_style_facts(db: Database) -> dict[int, tuple[str, int, Optional[int], Optional[int]]]:
    """{video id: (task id, frames, world seed, programmatic level)} of every video: what style control needs to
    know about the two videos of a judgment (their lengths, and how hard their world seeds were)."""
    with db.session() as s:
        rows = s.execute(select(Video.id, Video.task_id, Video.frames, Video.seed, Video.level)).all()
    return {r[0]: (r[1], int(r[2] or 0), r[3], r[4]) for r in rows}
