"""Judgments as data for ratings, exports and plots: rows in judging order, de-blinded.

Why here: only ``evalapp.store`` talks SQL, and ``evalapp.ratings`` takes arrays. This module is the
adapter: one explicit ``select()`` joins each judgment to its assignment, the two videos, their
agents, the task and the annotator, in the order the judgments were stored (``judgment.id``:
with ``BEGIN IMMEDIATE`` writes, id order is commit order, which is what online Elo needs).

Sides and a/b: the annotator saw *left* and *right* (randomised when served). For the ratings, a
is the agent whose name sorts first in the pair and b the other (``left`` records whether a was
shown on the left, so the position effect can be measured); score 1 = a won, 0 = b won, 0.5 = tie.
"""
from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from datetime import datetime, timezone
from typing import Optional

import numpy as np
from sqlalchemy import Select, select
from sqlalchemy.orm import aliased

from ..tasks import suggest
from .db import Database
from .models import Agent, Annotator, Assignment, Judgment, Study, Task, Video

OUTCOMES = ("left", "right", "tie")


class LeaderboardError(ValueError):
    """A filter that matches nothing known (unknown study or group); the message says what exists."""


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
    outcome: str  # left | right | tie
    left_level: Optional[int]
    right_level: Optional[int]
    left_watched_ms: Optional[int]
    right_watched_ms: Optional[int]
    annotator: str
    annotator_excluded: bool
    repeat_of: Optional[int]  # assignment id this pair repeats (agreement checks)
    served_at: Optional[datetime]
    judged_at: Optional[datetime]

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
        if self.outcome == "tie":
            return 0.5
        left_won = self.outcome == "left"
        return 1.0 if left_won == self.a_on_left else 0.0

    @property
    def outcome_ab(self) -> str:
        return {1.0: "a", 0.0: "b", 0.5: "tie"}[self.score_a]

    @property
    def winner(self) -> str:
        return "tie" if self.outcome == "tie" else (self.agent_left if self.outcome == "left" else self.agent_right)


@dataclass(frozen=True)
class JudgmentArrays:
    """The arrays ``evalapp.ratings`` takes. n judgments, K agents."""

    agent_names: list[str]  # K names, sorted; index = agent index in a, b
    a: np.ndarray  # int64[n]
    b: np.ndarray  # int64[n]
    score: np.ndarray  # float64[n]: 1 = a won, 0 = b won, 0.5 tie
    left: np.ndarray  # bool[n]: a was shown on the left
    groups: list[str]  # n task-group names
    judgment_ids: np.ndarray  # int64[n], increasing (judging order)


def _study_id(db: Database, study: Optional[str]) -> Optional[int]:
    if study is None:
        return None
    with db.session() as s:
        sid = s.scalar(select(Study.id).where(Study.name == study))
        if sid is None:
            names = list(s.scalars(select(Study.name)))
            close = suggest(study, names)
            hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else f"; studies: {', '.join(names) or 'none'}"
            raise LeaderboardError(f"unknown study {study!r}{hint}")
    return sid


def _check_group(db: Database, group: Optional[str]) -> None:
    if group is None:
        return
    with db.session() as s:
        groups = sorted(set(s.scalars(select(Task.group))))
    if group not in groups:
        close = suggest(group, groups)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise LeaderboardError(f"unknown task group {group!r}{hint} (groups: {', '.join(groups)})")


def judgments_query(study_id: Optional[int] = None, group: Optional[str] = None,
                    include_excluded: bool = False) -> Select:
    """The one select(): judgments with assignment, study, task, both videos and agents, annotator, by id."""
    lv, rv = aliased(Video), aliased(Video)
    la, ra = aliased(Agent), aliased(Agent)
    q = (select(Judgment.id, Judgment.assignment_id, Study.name, Task.id, Task.group, la.name, ra.name,
                lv.id, rv.id, lv.path, rv.path, Judgment.outcome, Judgment.left_level, Judgment.right_level,
                Judgment.left_watched_ms, Judgment.right_watched_ms, Annotator.name, Annotator.excluded,
                Assignment.repeat_of_id, Assignment.created_at, Judgment.created_at)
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


def _utc(t: Optional[datetime]) -> Optional[datetime]:
    if t is None:
        return None
    return t.replace(tzinfo=timezone.utc) if t.tzinfo is None else t.astimezone(timezone.utc)


def judgment_rows(db: Database, study: Optional[str] = None, group: Optional[str] = None,
                  include_excluded: bool = False) -> list[JudgmentRow]:
    """De-blinded judgments in judging order. Raises :class:`LeaderboardError` for an unknown study/group."""
    sid = _study_id(db, study)
    _check_group(db, group)
    with db.session() as s:
        rows = s.execute(judgments_query(sid, group, include_excluded)).all()
    return [JudgmentRow(*r[:19], served_at=_utc(r[19]), judged_at=_utc(r[20])) for r in rows]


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


def to_arrays(rows: list[JudgmentRow], agents: Optional[list[str]] = None) -> JudgmentArrays:
    """Rows -> rating arrays. Pairs of one agent with itself carry no information and are left out."""
    rows = [r for r in rows if r.agent_left != r.agent_right]
    names = sorted(set(agents or []) | {r.agent_left for r in rows} | {r.agent_right for r in rows})
    index = {n: i for i, n in enumerate(names)}
    n = len(rows)
    return JudgmentArrays(
        agent_names=names,
        a=np.fromiter((index[r.agent_a] for r in rows), dtype=np.int64, count=n),
        b=np.fromiter((index[r.agent_b] for r in rows), dtype=np.int64, count=n),
        score=np.fromiter((r.score_a for r in rows), dtype=np.float64, count=n),
        left=np.fromiter((r.a_on_left for r in rows), dtype=bool, count=n),
        groups=[r.group for r in rows],
        judgment_ids=np.fromiter((r.id for r in rows), dtype=np.int64, count=n),
    )


def leaderboard_arrays(db: Database, study: Optional[str] = None, group: Optional[str] = None,
                       include_excluded: bool = False) -> JudgmentArrays:
    """The arrays for one leaderboard (study and/or task group), agents = competitors + those judged."""
    rows = judgment_rows(db, study, group, include_excluded)
    return to_arrays(rows, competitors(db, study, group))


def leaderboard(db: Database, study: Optional[str] = None, group: Optional[str] = None,
                anchor: Optional[str] = "VPT(bc)", bootstrap: int = 1000, include_excluded: bool = False,
                anchor_value: float = 1500.0, elo_k: float = 8.0, seed: int = 0) -> dict:
    """The leaderboard dict of :func:`evalapp.ratings.leaderboard.build_leaderboard`, plus the filters used.

    JSON: ``{"anchor": {"agent", "rating", "requested", "note"}, "agents": [{"name", "elo", "trueskill_mu",
    "trueskill_sigma", "games", "wins", "losses", "ties", "win_rate", "bt", ...}], "groups": {...},
    "win_rate_matrix": {...}, "filters": {"study", "group", "include_excluded"}}``. Seeded: same data, same output.
    """
    from ..ratings.leaderboard import build_leaderboard

    arr = leaderboard_arrays(db, study, group, include_excluded)
    if not arr.agent_names:  # a fresh instance: nothing to rate yet, same shape as a real board
        return empty_leaderboard(anchor, anchor_value, bootstrap, study, group, include_excluded)
    board = build_leaderboard(arr.agent_names, arr.a, arr.b, arr.score, anchor=anchor, groups=arr.groups,
                              bootstrap=bootstrap, rng=np.random.default_rng(seed), anchor_value=anchor_value,
                              left=arr.left, elo_k=elo_k)
    board["filters"] = {"study": study, "group": group, "include_excluded": include_excluded}
    return board


def empty_leaderboard(anchor: Optional[str], anchor_value: float, bootstrap: int, study: Optional[str] = None,
                      group: Optional[str] = None, include_excluded: bool = False) -> dict:
    """The leaderboard of an instance without agents (no videos, no judgments)."""
    return {"anchor": {"agent": None, "rating": float(anchor_value), "requested": anchor,
                       "note": "no agents yet: import videos (`evalapp import`) or run `evalapp demo`"},
            "agents": [], "groups": {},
            "win_rate_matrix": {"agents": [], "overall": [], "predicted": [], "games": [], "by_group": {}},
            "position_effect": None, "settled": False, "judgments": 0, "bootstrap": int(bootstrap),
            "filters": {"study": study, "group": group, "include_excluded": include_excluded}}


def elo_over_time(db: Database, study: Optional[str] = None, group: Optional[str] = None,
                  anchor: Optional[str] = "VPT(bc)", anchor_value: float = 1500.0, elo_k: float = 8.0,
                  include_excluded: bool = False) -> tuple[list[str], np.ndarray, Optional[str]]:
    """(agent names, Elo after each judgment (n, K) with the anchor held at ``anchor_value``, anchor used)."""
    from ..ratings.elo import elo_history
    from ..ratings.leaderboard import choose_anchor

    arr = leaderboard_arrays(db, study, group, include_excluded)
    K = len(arr.agent_names)
    if K == 0 or arr.a.shape[0] == 0:
        return arr.agent_names, np.zeros((0, K)), None
    hist = elo_history(arr.a, arr.b, arr.score, K, k=elo_k)  # (n, K)
    games = np.bincount(arr.a, minlength=K) + np.bincount(arr.b, minlength=K)
    idx, _ = choose_anchor(arr.agent_names, games, anchor)
    if idx is not None:
        hist = hist - hist[:, idx:idx + 1] + anchor_value
    return arr.agent_names, hist, arr.agent_names[idx] if idx is not None else None


# ---------------------------------------------------------------------------------------------- export

EXPORT_COLUMNS = ["judgment_id", "assignment_id", "study", "task", "task_group", "agent_left", "agent_right",
                  "video_left_id", "video_right_id", "video_left_file", "video_right_file", "outcome", "winner",
                  "agent_a", "agent_b", "outcome_ab", "score_a", "left_level", "right_level", "left_watched_ms",
                  "right_watched_ms", "annotator", "annotator_excluded", "repeat_of_assignment", "served_at",
                  "judged_at"]


def export_record(r: JudgmentRow) -> dict:
    """One export row (JSON-ready) in :data:`EXPORT_COLUMNS` order."""
    return {
        "judgment_id": r.id, "assignment_id": r.assignment_id, "study": r.study, "task": r.task, "task_group": r.group,
        "agent_left": r.agent_left, "agent_right": r.agent_right, "video_left_id": r.video_left_id,
        "video_right_id": r.video_right_id, "video_left_file": r.video_left_file, "video_right_file": r.video_right_file,
        "outcome": r.outcome, "winner": r.winner, "agent_a": r.agent_a, "agent_b": r.agent_b,
        "outcome_ab": r.outcome_ab, "score_a": r.score_a, "left_level": r.left_level, "right_level": r.right_level,
        "left_watched_ms": r.left_watched_ms, "right_watched_ms": r.right_watched_ms, "annotator": r.annotator,
        "annotator_excluded": r.annotator_excluded, "repeat_of_assignment": r.repeat_of,
        "served_at": r.served_at.isoformat() if r.served_at else None,
        "judged_at": r.judged_at.isoformat() if r.judged_at else None,
    }


def export_judgments(db: Database, fmt: str = "csv", study: Optional[str] = None, group: Optional[str] = None,
                     include_excluded: bool = True) -> str:
    """Every judgment, de-blinded, in judging order, as CSV (with a header) or JSON Lines.

    Excluded annotators' judgments are included (with ``annotator_excluded``) unless
    ``include_excluded=False``: an export is the raw record, the leaderboard is the filtered view.
    """
    if fmt not in ("csv", "jsonl"):
        raise ValueError(f"unknown export format {fmt!r}; choose csv or jsonl")
    records = [export_record(r) for r in judgment_rows(db, study, group, include_excluded)]
    if fmt == "jsonl":
        return "".join(json.dumps(rec, ensure_ascii=False) + "\n" for rec in records)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=EXPORT_COLUMNS, lineterminator="\n")
    w.writeheader()
    for rec in records:
        w.writerow({k: "" if v is None else v for k, v in rec.items()})
    return buf.getvalue()
