"""Blinded pair serving and judgment recording: the service functions behind /judge and the JSON API.

Why it looks like this:

* **Pluggable pair choice.** A *scheduler* is a plain function ``(PairContext) -> PairChoice | None``.
  ``uniform`` is the paper's rule (a task, two different agents with videos for it, one random video
  of each). Studies name their scheduler; names other than the built-in ones are looked up in
  ``evalapp.ratings.scheduling`` (issue 6: balanced / active) via :func:`get_scheduler`.
* **Cheap /api/next.** The judgeable videos of a study (task -> agent -> video ids) are cached in
  memory and rebuilt only when the video table changes (its row count / max id) or the study's
  definition changes; what is left per request are a few indexed lookups on the annotator's own rows.
* **Never the same pair twice.** Every pair ever served to an annotator (answered, pending or
  expired, in either order) is excluded; an unanswered, unexpired assignment is re-served instead
  of a new one being made, so reloading the page does not burn pairs.
* **Race-safe judgments.** The judgment is written in one ``BEGIN IMMEDIATE`` transaction that
  re-reads the assignment; the unique constraint on ``judgment.assignment_id`` backs it up on
  databases without SQLite's write lock. A second POST for the same assignment returns the first
  judgment and stores nothing.
* **Blinding.** Nothing returned for annotators (:class:`ServedPair`, :func:`judgment_view`) carries
  an agent name or id; videos are addressed by the assignment's per-side random tokens.
"""
from __future__ import annotations

import functools
import random
import secrets
import threading
from dataclasses import dataclass, field
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any, Callable, Optional

from sqlalchemy import and_, bindparam, func, or_, select
from sqlalchemy.exc import IntegrityError

from .db import Database
from .models import Agent, Annotator, Assignment, GoldPair, Judgment, Study, Task, Video, utcnow

__all__ = [
    "JudgingError", "NotFound", "NotYours", "Expired", "InvalidJudgment", "NoStudy",
    "PairChoice", "PairContext", "Scheduler", "SCHEDULERS", "register_scheduler", "get_scheduler", "RatingsScheduler",
    "uniform_scheduler", "current_study", "ensure_default_study", "ServedPair", "next_assignment",
    "submit_judgment", "judgment_view", "count_judgments", "VideoFile", "video_for_token",
    "video_path", "catalog_overview", "judgment_stamp", "DEFAULT_STUDY", "warm_up",
]

DEFAULT_STUDY = "default"
OUTCOMES = ("left", "right", "tie")
MAX_WATCHED_MS = 24 * 3600 * 1000  # a day; anything above is a client bug, not a viewing time


# --------------------------------------------------------------------------- errors

class JudgingError(Exception):
    """A request an annotator made that cannot be honoured; ``status`` is the HTTP status to answer."""

    status = 400

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


class NotFound(JudgingError):
    status = 404


class NotYours(JudgingError):
    status = 403


class Expired(JudgingError):
    status = 410


class InvalidJudgment(JudgingError):
    status = 400


class NoStudy(JudgingError):
    status = 404


# --------------------------------------------------------------------------- schedulers

@dataclass(frozen=True)
class PairChoice:
    """What a scheduler decides: a task and two videos, already placed on their sides."""

    task_id: str
    left_video_id: int
    right_video_id: int


@dataclass
class PairContext:
    """Everything a scheduler may look at, with no database handle in it (schedulers stay pure).

    ``videos``: task id -> agent id -> tuple of video ids (only the study's agents and tasks, only
    tasks where at least two agents have videos). ``seen``: the unordered video pairs already served
    to this annotator. ``pair_counts`` (filled lazily by :func:`next_assignment` when a scheduler sets
    ``needs_counts``): (task id, agent a, agent b) with a < b -> judgments stored so far in the study.
    ``same_seed``: (task id, agent a, agent b) with a < b -> the video pairs (of a, of b) recorded with
    the same world seed (``Video.seed``); :meth:`pick_videos` prefers them.

    Sides: whatever a scheduler returns, :func:`next_assignment` counterbalances left/right per agent
    pair (the agent of the two that has been on the left less often goes left), so schedulers only
    choose *which* two videos.
    """

    study_id: int
    annotator_id: int
    videos: dict[str, dict[int, tuple[int, ...]]]
    seen: set[frozenset]
    rng: random.Random
    agent_names: dict[int, str] = field(default_factory=dict)
    pair_counts: Optional[dict[tuple[str, int, int], int]] = None
    # For schedulers with ``needs_history``: ``memory`` is a dict kept per study in this process
    # (the scheduler's own state lives there), ``new_judgments`` the study's judgments stored since
    # the last call, as (judgment id, task id, left agent id, right agent id, outcome), in order.
    memory: Optional[dict[str, Any]] = None
    new_judgments: list[tuple[int, str, int, int, str]] = field(default_factory=list)
    # ``load_history(after_id)`` -> those rows, read on demand: a scheduler calls it under its own lock,
    # so that a cold start (100k stored judgments) is read once, not by every concurrent request.
    load_history: Optional[Callable[[int], list[tuple[int, str, int, int, str]]]] = None
    same_seed: dict[tuple[str, int, int], tuple[tuple[int, int], ...]] = field(default_factory=dict)

    def is_seen(self, a: int, b: int) -> bool:
        return frozenset((a, b)) in self.seen

    def place(self, task_id: str, a: int, b: int) -> PairChoice:
        """Randomise left/right (``next_assignment`` then counterbalances per agent pair)."""
        if self.rng.random() < 0.5:
            a, b = b, a
        return PairChoice(task_id, a, b)

    def pick_videos(self, task_id: str, agent_a: int, agent_b: int,
                    seeded_only: bool = False) -> Optional[tuple[int, int]]:
        """An unseen pair (video of agent_a, video of agent_b) for the task, or None if none is left.

        Same-seed pairs first (both agents started in the same world: the comparison is about the
        agents, not the luck of the map), at random among them; then any unseen pair, at random.
        """
        lo, hi = (agent_a, agent_b) if agent_a < agent_b else (agent_b, agent_a)
        seeded = [p for p in self.same_seed.get((task_id, lo, hi), ()) if not self.is_seen(*p)]
        if seeded:
            va, vb = self.rng.choice(seeded)
            return (va, vb) if lo == agent_a else (vb, va)
        if seeded_only:
            return None
        by_agent = self.videos[task_id]
        xs, ys = by_agent[agent_a], by_agent[agent_b]
        for _ in range(8):
            va, vb = self.rng.choice(xs), self.rng.choice(ys)
            if not self.is_seen(va, vb):
                return va, vb
        rest = [(va, vb) for va in xs for vb in ys if not self.is_seen(va, vb)]
        return self.rng.choice(rest) if rest else None


Scheduler = Callable[[PairContext], Optional[PairChoice]]


def _unseen_pairs(ctx: PairContext, task_id: str) -> list[tuple[int, int]]:
    by_agent = ctx.videos[task_id]
    agents = sorted(by_agent)
    out = []
    for i, a in enumerate(agents):
        for b in agents[i + 1:]:
            for va in by_agent[a]:
                for vb in by_agent[b]:
                    if frozenset((va, vb)) not in ctx.seen:
                        out.append((va, vb))
    return out


def uniform_scheduler(ctx: PairContext) -> Optional[PairChoice]:
    """The paper's rule: a uniformly random task, two different agents, one random video of each
    (a same-seed pair of theirs when one is left).

    Rejection sampling keeps the paper's distribution over tasks and agent pairs while few pairs are
    seen; when it keeps hitting exhausted agent pairs (an annotator near the end of the pool) it falls
    back to enumerating the unseen pairs of tasks in random order, so "nothing left" is exact.
    """
    rng = ctx.rng
    tasks = sorted(ctx.videos)
    if not tasks:
        return None
    if ctx.same_seed:  # same-seed pairs first: the same draw restricted to them, then all that are left
        for _ in range(32):
            t = rng.choice(tasks)
            a, b = rng.sample(sorted(ctx.videos[t]), 2)
            got = ctx.pick_videos(t, a, b, seeded_only=True)
            if got is not None:
                return ctx.place(t, *got)
        rest = [(t, p) for (t, _a, _b), ps in ctx.same_seed.items() for p in ps if not ctx.is_seen(*p)]
        if rest:
            t, p = rng.choice(rest)
            return ctx.place(t, *p)
    for _ in range(32):
        t = rng.choice(tasks)
        a, b = rng.sample(sorted(ctx.videos[t]), 2)
        got = ctx.pick_videos(t, a, b)
        if got is not None:
            return ctx.place(t, *got)
    rng.shuffle(tasks)
    for t in tasks:
        pairs = _unseen_pairs(ctx, t)
        if pairs:
            owner = {v: a for a, vs in ctx.videos[t].items() for v in vs}
            va, vb = rng.choice(pairs)
            got = ctx.pick_videos(t, owner[va], owner[vb]) or (va, vb)  # same seed first within the agent pair
            return ctx.place(t, *got)
    return None


class RatingsScheduler:
    """Adapts an agent-level scheduler of ``evalapp.ratings.scheduling`` (balanced, active) to videos.

    Keeps a ``SchedulerState`` per study in ``ctx.memory`` (its ``LiveRatings`` follow each judgment
    incrementally: Elo/counts O(1), BT refitted warm every few judgments), fed with the judgments stored
    since the last call (by any process: they are read from the database by id; excluded annotators'
    judgments are left out), rebuilt when the study's judgeable videos change.

    **Queue.** The rating scheduler is asked for ``QUEUE_SIZE`` (task, agent, agent) picks at a time;
    requests pop from that queue, so the expensive choice (the active rule's covariance updates) runs
    once per ``QUEUE_SIZE`` pairs, not per request. The queue is refilled when empty or when
    ``QUEUE_SIZE // 2`` judgments arrived since it was filled (it must follow the ratings). An entry
    whose videos this annotator has all seen is skipped (left for others); with none usable the uniform
    rule serves.
    """

    needs_history = True
    QUEUE_SIZE = 8

    def __init__(self, name: str, choose: Callable) -> None:
        self.name, self.choose = name, choose

    def _rebuild(self, ctx: PairContext, mem: dict[str, Any]) -> None:
        import numpy as np

        from evalapp.ratings.scheduling import SchedulerState

        tasks = sorted(ctx.videos)
        agents = sorted({a for by_agent in ctx.videos.values() for a in by_agent})
        has_video = np.zeros((len(tasks), len(agents)), dtype=bool)
        for ti, t in enumerate(tasks):
            for a in ctx.videos[t]:
                has_video[ti, agents.index(a)] = True
        mem.update(key=tuple((t, tuple(sorted(ctx.videos[t]))) for t in tasks), tasks=tasks, agents=agents,
                   t_index={t: i for i, t in enumerate(tasks)}, a_index={a: i for i, a in enumerate(agents)},
                   state=SchedulerState(has_video), queue=[], filled_at=0)
        self._replay(mem, mem.setdefault("history", []))

    @staticmethod
    def _replay(mem: dict[str, Any], rows: list[tuple]) -> None:
        """Feed many stored judgments at once: the same end state as ``_record`` per row (counts, points,
        games, online Elo in order), in array operations (100k judgments: milliseconds, not seconds)."""
        import numpy as np

        from evalapp.ratings.elo import online_elo

        t_index, a_index = mem["t_index"], mem["a_index"]
        keep = [(t_index[t], a_index[l], a_index[r], {"left": 1.0, "right": 0.0}.get(o, 0.5))
                for _jid, t, l, r, o in rows if t in t_index and l in a_index and r in a_index and l != r]
        if not keep:
            return
        arr = np.asarray(keep, dtype=np.float64)
        t, i, j, score = arr[:, 0].astype(np.int64), arr[:, 1].astype(np.int64), arr[:, 2].astype(np.int64), arr[:, 3]
        st = mem["state"]
        np.add.at(st.pair_task, (i, j, t), 1)
        np.add.at(st.pair_task, (j, i, t), 1)
        np.add.at(st.pair_left, (i, j), 1)
        live = st.live
        if live.n == 0 and np.all(live.elo == live.elo[0]):  # fresh: Elo in order in one compiled pass
            live.elo = online_elo(i, j, score, live.n_agents, k=live.k, init=float(live.elo[0]))
        else:  # on top of an existing state: the same update, in order, on plain floats
            elo = live.elo.tolist()
            for x, y, sc in zip(i.tolist(), j.tolist(), score.tolist()):
                d = live.k * (sc - 1.0 / (1.0 + 10.0 ** ((elo[y] - elo[x]) / 400.0)))
                elo[x] += d
                elo[y] -= d
            live.elo = np.asarray(elo)
        np.add.at(live.points, (i, j), score)
        np.add.at(live.points, (j, i), 1.0 - score)
        np.add.at(live.games, (i, j), 1.0)
        np.add.at(live.games, (j, i), 1.0)
        live.left_games += len(keep)
        live.left_wins += float(score.sum())  # left agent is "a" here (a_left=True in record)
        live.n += len(keep)

    @staticmethod
    def _record(mem: dict[str, Any], row: tuple) -> None:
        _jid, task, left, right, outcome = row
        t, i, j = mem["t_index"].get(task), mem["a_index"].get(left), mem["a_index"].get(right)
        if t is None or i is None or j is None or i == j:
            return
        mem["state"].record(t, i, j, {"left": 1.0, "right": 0.0}.get(outcome, 0.5))

    def __call__(self, ctx: PairContext) -> Optional[PairChoice]:
        import numpy as np

        mem = ctx.memory if ctx.memory is not None else {}
        lock = mem.setdefault("lock", threading.Lock())
        with lock:
            if not self._feed(ctx, mem):
                return None
            queue = mem["queue"]
            history = mem["history"]
            if not queue or len(history) - mem["filled_at"] >= max(1, self.QUEUE_SIZE // 2):
                picks = self.choose(mem["state"], self.QUEUE_SIZE, np.random.default_rng(ctx.rng.getrandbits(64)))
                queue[:] = [(mem["tasks"][t], mem["agents"][i], mem["agents"][j]) for t, i, j in picks]
                mem["filled_at"] = len(history)
                mem["fills"] = mem.get("fills", 0) + 1
            for k, (task, left, right) in enumerate(queue):
                got = ctx.pick_videos(task, left, right)
                if got is not None:
                    del queue[k]
                    return PairChoice(task, *got)
        return uniform_scheduler(ctx)

    def warm(self, ctx: PairContext) -> None:
        """Build the study's state now (server start), so that the first requests do not wait for it."""
        mem = ctx.memory if ctx.memory is not None else {}
        with mem.setdefault("lock", threading.Lock()):
            self._feed(ctx, mem)

    def _feed(self, ctx: PairContext, mem: dict[str, Any]) -> bool:
        """Bring ``mem``'s state up to date with the stored judgments (under ``mem['lock']``); False if no videos."""
        history = mem.setdefault("history", [])
        last = history[-1][0] if history else 0
        rows = ctx.load_history(last) if ctx.load_history is not None else ctx.new_judgments
        fresh = [r for r in rows if r[0] > last]
        history.extend(fresh)
        if not ctx.videos:
            return False
        key = tuple((t, tuple(sorted(ctx.videos[t]))) for t in sorted(ctx.videos))
        if mem.get("key") != key:
            self._rebuild(ctx, mem)
        elif len(fresh) > 64:
            self._replay(mem, fresh)
        else:
            for row in fresh:
                self._record(mem, row)
        return True


SCHEDULERS: dict[str, Scheduler] = {"uniform": uniform_scheduler}
_scheduler_lock = threading.Lock()


def register_scheduler(name: str, scheduler: Scheduler) -> None:
    """Make ``scheduler`` available to studies whose ``scheduler`` column is ``name``."""
    with _scheduler_lock:
        SCHEDULERS[name] = scheduler


def get_scheduler(name: Optional[str]) -> Scheduler:
    """The scheduler called ``name``: built-in, registered, or ``evalapp.ratings.scheduling.scheduler(name)``.

    An unknown name falls back to ``uniform`` (a study must never stop serving because of a typo);
    the admin overview shows which scheduler is really in use.
    """
    name = name or "uniform"
    if name in SCHEDULERS:
        return SCHEDULERS[name]
    try:
        from evalapp.ratings import scheduling  # issue 6: balanced / active
    except ImportError:
        return uniform_scheduler
    if name not in getattr(scheduling, "SCHEDULERS", {}):
        return uniform_scheduler
    found = RatingsScheduler(name, scheduling.get_scheduler(name))
    register_scheduler(name, found)
    return found


# --------------------------------------------------------------------------- studies

def ensure_default_study(db: Database) -> Study:
    """The study called ``default`` (all agents, all tasks, forced choice), created if missing."""
    with db.session() as s:
        study = s.scalar(select(Study).where(Study.name == DEFAULT_STUDY))
        if study is not None:
            return study
    try:
        with db.write() as s:
            study = s.scalar(select(Study).where(Study.name == DEFAULT_STUDY))
            if study is None:
                study = Study(name=DEFAULT_STUDY, agents=None, tasks=None, allow_ties=False, ask_levels=False,
                              scheduler="uniform", active=True)
                s.add(study)
                s.flush()
            return study
    except IntegrityError:  # created concurrently
        with db.session() as s:
            return s.scalar(select(Study).where(Study.name == DEFAULT_STUDY))


def _find_study(conn, name: Optional[str]):
    """``name``'s study, else the first active one (a row with Study's columns); None when no study exists."""
    if name:
        study = conn.execute(_Q_STUDY_BY_NAME, {"name": name}).first()
        if study is None:
            raise NoStudy(f"there is no study called {name!r}")
        if not study.active:
            raise NoStudy(f"the study {name!r} is closed")
        return study
    study = conn.execute(_Q_FIRST_ACTIVE).first()
    if study is None and conn.scalar(select(func.count(Study.id))):
        raise NoStudy("no study is open for judging")
    return study


def current_study(db: Database, name: Optional[str] = None) -> Study:
    """The study to judge in: ``name`` if given, else the first active one (``default`` if there is none)."""
    with db.engine.connect() as conn:
        study = _find_study(conn, name)
    return study if study is not None else ensure_default_study(db)


# --------------------------------------------------------------------------- prepared statements
# The hot path (/api/next, /api/judgments) runs these statements, built once with bind parameters:
# building a SQLAlchemy expression per request costs more than SQLite takes to answer it.

# The hot path reads through a plain Core connection (no ORM identity map, no object loading);
# ``Database.write()`` queues this process's writers in Python before ``BEGIN IMMEDIATE``.
_STUDY_COLS = tuple(Study.__table__.c)
_Q_STUDY_BY_NAME = select(*_STUDY_COLS).where(Study.name == bindparam("name"))
_Q_FIRST_ACTIVE = select(*_STUDY_COLS).where(Study.active.is_(True)).order_by(Study.id).limit(1)
_Q_TASKS = select(Task.id, Task.group, Task.title, Task.description, Task.rubric)
_Q_STAMP = select(select(func.count(Video.id)).scalar_subquery(), select(func.max(Video.id)).scalar_subquery(),
                 select(func.count(Task.id)).scalar_subquery(), select(func.max(Task.updated_at)).scalar_subquery())
# the same stamp and the annotator's done count in one round trip
_Q_STAMP_DONE = select(*_Q_STAMP.selected_columns,
                       select(func.count(Judgment.id)).where(Judgment.annotator_id == bindparam("annotator"))
                       .scalar_subquery())
_LV, _RV = Video.__table__.alias("lv"), Video.__table__.alias("rv")
# ``study_id + 0``: walk the judgment primary key from ``after`` instead of the whole study's index.
_Q_HISTORY = (
    select(Judgment.id, Assignment.task_id, _LV.c.agent_id, _RV.c.agent_id, Judgment.outcome)
    .join(Assignment, Assignment.id == Judgment.assignment_id)
    .join(_LV, _LV.c.id == Assignment.left_video_id).join(_RV, _RV.c.id == Assignment.right_video_id)
    .join(Annotator, Annotator.id == Judgment.annotator_id)
    .where(Judgment.id > bindparam("after"), Judgment.study_id + 0 == bindparam("study"),
           Annotator.excluded.is_(False))
    .order_by(Judgment.id)
)
# counterbalancing: how often each agent was on the left against each other agent, per study
_Q_LEFT_COUNTS = (
    select(_LV.c.agent_id, _RV.c.agent_id, func.count(Assignment.id))
    .join(_LV, _LV.c.id == Assignment.left_video_id).join(_RV, _RV.c.id == Assignment.right_video_id)
    .where(Assignment.study_id == bindparam("study")).group_by(_LV.c.agent_id, _RV.c.agent_id)
)
# repeats: judged, non-repeat assignments of the study from a random judgment id on (primary-key walk).
# ``repeat_of_id + 0``: with a plain ``repeat_of_id IS NULL`` SQLite drove the join from that index (every
# non-repeat assignment of every study) and sorted: 71 ms at 100k judgments instead of a 16-row walk
_Q_REPEAT_FROM = (
    select(Assignment.id, Assignment.task_id, Assignment.left_video_id, Assignment.right_video_id,
           Assignment.annotator_id)
    .join(Judgment, Judgment.assignment_id == Assignment.id)
    .where(Judgment.id >= bindparam("from_id"), Judgment.study_id + 0 == bindparam("study"),
           (Assignment.repeat_of_id + 0).is_(None))
    .order_by(Judgment.id).limit(16)
)
# two scalar subqueries: SQLite's min/max optimisation (one index probe each) needs one aggregate per SELECT;
# min and max in one SELECT scan the study's whole index
_Q_JUDGMENT_ID_RANGE = select(
    select(func.min(Judgment.id)).where(Judgment.study_id == bindparam("study")).scalar_subquery(),
    select(func.max(Judgment.id)).where(Judgment.study_id == bindparam("study")).scalar_subquery())
_Q_REPEATED_BY = select(Assignment.id).where(
    Assignment.annotator_id == bindparam("annotator"), Assignment.repeat_of_id == bindparam("original")).limit(1)
_Q_GOLD = select(GoldPair.video_a_id, GoldPair.video_b_id)
_INSERT_ASSIGNMENT = Assignment.__table__.insert()
_INSERT_JUDGMENT = Judgment.__table__.insert()
_Q_DONE = select(func.count(Judgment.id)).where(Judgment.annotator_id == bindparam("annotator"))
_PENDING_COLS = (Assignment.id, Assignment.task_id, Assignment.left_token, Assignment.right_token,
                 Assignment.expires_at)
# Walks the annotator's assignments newest first (``ix_assignment_annotator_id`` holds the rowid, so
# this is an index walk that stops at the first hit). ``study_id + 0`` keeps SQLite from choosing
# ``ix_assignment_study_id`` instead, which would scan the whole study.
_Q_PENDING = (
    select(*_PENDING_COLS)
    .outerjoin(Judgment, Judgment.assignment_id == Assignment.id)
    .where(Assignment.annotator_id == bindparam("annotator"), Assignment.study_id + 0 == bindparam("study"),
           Judgment.id.is_(None), Assignment.expires_at > bindparam("now", type_=Assignment.expires_at.type))
    .order_by(Assignment.id.desc()).limit(1)
)
# "Seen" is per study: a new study (another question, another protocol) may show an annotator a pair they
# judged in an earlier one. Both walk ``ix_assignment_annotator_id`` (``study_id + 0``, as above).
_Q_SEEN = select(Assignment.left_video_id, Assignment.right_video_id).where(
    Assignment.annotator_id == bindparam("annotator"), Assignment.study_id + 0 == bindparam("study"))
_Q_CLASH = select(Assignment.id).where(
    Assignment.annotator_id == bindparam("annotator"), Assignment.study_id + 0 == bindparam("study"),
    or_(and_(Assignment.left_video_id == bindparam("a"), Assignment.right_video_id == bindparam("b")),
        and_(Assignment.left_video_id == bindparam("b"), Assignment.right_video_id == bindparam("a")))).limit(1)
_JUDGMENT_COLS = (Judgment.id, Judgment.assignment_id, Judgment.outcome, Judgment.left_level, Judgment.right_level,
                  Judgment.left_watched_ms, Judgment.right_watched_ms, Judgment.created_at)
_Q_JUDGMENT = select(*_JUDGMENT_COLS).where(Judgment.assignment_id == bindparam("assignment"))
_Q_SUBMIT = (
    select(Assignment.annotator_id, Assignment.study_id, Assignment.expires_at, Study.allow_ties,
           Study.ask_levels, Task.rubric, *_JUDGMENT_COLS)
    .join(Study, Study.id == Assignment.study_id).join(Task, Task.id == Assignment.task_id)
    .outerjoin(Judgment, Judgment.assignment_id == Assignment.id)
    .where(Assignment.id == bindparam("assignment"))
)
_Q_BY_TOKEN = select(Assignment.annotator_id, Assignment.left_token, Assignment.left_video_id,
                     Assignment.right_video_id, Assignment.created_at).where(
    or_(Assignment.left_token == bindparam("token"), Assignment.right_token == bindparam("token")))
_Q_VIDEO_FILE = select(Video.sha256, Video.path).where(Video.id == bindparam("video"))


# --------------------------------------------------------------------------- candidate cache

@dataclass
class _Candidates:
    key: tuple
    videos: dict[str, dict[int, tuple[int, ...]]]
    agent_names: dict[int, str]
    tasks: dict[str, dict[str, Any]]
    agent_of: dict[int, int] = field(default_factory=dict)  # video id -> agent id
    task_of: dict[int, str] = field(default_factory=dict)  # video id -> task id
    same_seed: dict[tuple[str, int, int], tuple[tuple[int, int], ...]] = field(default_factory=dict)


@dataclass
class _State:
    """What this process remembers about one database (attached to its :class:`Database` object).

    ``candidates``: study id -> the judgeable videos. ``seen``: (annotator id, study id) -> the pairs served to
    them in that study, loaded with one query over the annotator's rows on first use and extended as pairs are
    served. ``seen`` is only a hint for the scheduler: the write transaction re-checks the chosen
    pair against the database, so pairs served by another process are caught there (and added).
    """

    candidates: dict[int, "_Candidates"] = field(default_factory=dict)
    seen: dict[tuple[int, int], set[frozenset]] = field(default_factory=dict)  # (annotator, study) -> pairs
    # video token -> (annotator id, VideoFile): a token never changes meaning once issued, and a
    # browser streaming a video sends many Range requests for it.
    tokens: dict[str, tuple[int, "VideoFile"]] = field(default_factory=dict)
    scheduler_memory: dict[int, dict[str, Any]] = field(default_factory=dict)  # study id -> scheduler's own
    # study id -> (left agent, right agent) -> pairs served with that agent on the left (counterbalancing);
    # loaded from the study's assignments on first use, then kept up to date by this process.
    left_counts: dict[int, dict[tuple[int, int], int]] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)
    load_lock: threading.Lock = field(default_factory=threading.Lock)  # one cold-start load at a time


_state_lock = threading.Lock()


def _state(db: Database) -> _State:
    st = getattr(db, "_judging_state", None)
    if st is None:
        with _state_lock:
            st = getattr(db, "_judging_state", None)
            if st is None:
                st = _State()
                db._judging_state = st
    return st


def _seen_pairs(db: Database, conn, annotator_id: int, study_id: int) -> set[frozenset]:
    """A copy of the pairs served to the annotator in the study (loaded from the database on first use)."""
    state = _state(db)
    key = (annotator_id, study_id)
    with state.lock:
        pairs = state.seen.get(key)
        if pairs is not None:
            return set(pairs)
    loaded = {frozenset(p) for p in conn.execute(_Q_SEEN, {"annotator": annotator_id, "study": study_id})}
    with state.lock:
        if len(state.seen) > 100_000:
            state.seen.clear()
        pairs = state.seen.setdefault(key, loaded)
        pairs |= loaded
        return set(pairs)


def _remember_seen(db: Database, annotator_id: int, study_id: int, a: int, b: int) -> None:
    state = _state(db)
    with state.lock:
        pairs = state.seen.get((annotator_id, study_id))
        if pairs is not None:
            pairs.add(frozenset((a, b)))


def _study_key(study: Study) -> tuple:
    return (tuple(study.agents) if study.agents is not None else None,
            tuple(study.tasks) if study.tasks is not None else None)


def _candidates(db: Database, s, study, stamp: Optional[tuple] = None) -> _Candidates:
    """The study's judgeable videos, rebuilt only when the video table or the study changed."""
    key = (*(stamp if stamp is not None else s.execute(_Q_STAMP).one()), _study_key(study))
    state = _state(db)
    cached = state.candidates.get(study.id)
    if cached is not None and cached.key == key:
        return cached
    q = select(Video.id, Video.agent_id, Video.task_id, Agent.name, Video.seed).join(Agent, Agent.id == Video.agent_id)
    if study.agents is not None:
        q = q.where(Agent.name.in_(list(study.agents)))
    if study.tasks is not None:
        q = q.where(Video.task_id.in_(list(study.tasks)))
    by_task: dict[str, dict[int, list[int]]] = {}
    names: dict[int, str] = {}
    agent_of: dict[int, int] = {}
    task_of: dict[int, str] = {}
    seeded: dict[tuple[str, int, int], list[int]] = {}  # (task, seed, agent) -> videos
    for vid, aid, tid, aname, seed in s.execute(q.order_by(Video.id)):
        by_task.setdefault(tid, {}).setdefault(aid, []).append(vid)
        names[aid] = aname
        agent_of[vid], task_of[vid] = aid, tid
        if seed is not None:
            seeded.setdefault((tid, seed, aid), []).append(vid)
    videos = {t: {a: tuple(v) for a, v in ag.items()} for t, ag in by_task.items() if len(ag) >= 2}
    same_seed: dict[tuple[str, int, int], list[tuple[int, int]]] = {}
    by_seed: dict[tuple[str, int], list[int]] = {}
    for (tid, seed, aid) in seeded:
        by_seed.setdefault((tid, seed), []).append(aid)
    for (tid, seed), agents in by_seed.items():
        if tid not in videos:
            continue
        agents.sort()
        for i, a in enumerate(agents):
            for b in agents[i + 1:]:
                same_seed.setdefault((tid, a, b), []).extend(
                    (va, vb) for va in seeded[(tid, seed, a)] for vb in seeded[(tid, seed, b)])
    tasks = {tid: {"id": tid, "group": grp, "title": title, "description": desc, "rubric": list(rubric or [])}
             for tid, grp, title, desc, rubric in s.execute(_Q_TASKS)}
    fresh = _Candidates(key, videos, names, tasks, agent_of, task_of,
                        {k: tuple(v) for k, v in same_seed.items()})
    with state.lock:
        state.candidates[study.id] = fresh
    return fresh


# --------------------------------------------------------------------------- serving pairs

@dataclass(frozen=True)
class ServedPair:
    """One blinded pair as an annotator may see it: no agent, no video id, only opaque tokens."""

    assignment_id: int
    task: dict[str, Any]
    left_token: str
    right_token: str
    allow_ties: bool
    ask_levels: bool
    study: str
    expires_at: datetime
    done: int


def _aware(dt: Optional[datetime]) -> Optional[datetime]:
    """SQLite returns naive datetimes; everything stored here is UTC."""
    if dt is not None and dt.tzinfo is None:
        return dt.replace(tzinfo=timezone.utc)
    return dt


def _task_dict(task: Task) -> dict[str, Any]:
    return {"id": task.id, "group": task.group, "title": task.title, "description": task.description,
            "rubric": list(task.rubric or [])}


def count_judgments(db: Database, annotator_id: int) -> int:
    """How many judgments this annotator has made (all studies)."""
    with db.engine.connect() as s:
        return int(s.scalar(_Q_DONE, {"annotator": annotator_id}) or 0)


def _pending(s, annotator_id: int, study_id: int, now: datetime):
    """The annotator's newest unanswered, unexpired assignment in the study (a row of ``_PENDING_COLS``)."""
    return s.execute(_Q_PENDING, {"annotator": annotator_id, "study": study_id, "now": now}).first()


def _served(row, tasks: dict[str, dict[str, Any]], study: Study, done: int) -> ServedPair:
    aid, task_id, left_token, right_token, expires_at = row
    return ServedPair(aid, tasks[task_id], left_token, right_token, bool(study.allow_ties),
                      bool(study.ask_levels), study.name, _aware(expires_at), done)


def _pair_counts(s, study_id: int) -> dict[tuple[str, int, int], int]:
    lv, rv = Video.__table__.alias("lv"), Video.__table__.alias("rv")
    rows = s.execute(
        select(Assignment.task_id, lv.c.agent_id, rv.c.agent_id, func.count(Judgment.id))
        .join(Judgment, Judgment.assignment_id == Assignment.id)
        .join(lv, lv.c.id == Assignment.left_video_id).join(rv, rv.c.id == Assignment.right_video_id)
        .where(Assignment.study_id == study_id)
        .group_by(Assignment.task_id, lv.c.agent_id, rv.c.agent_id)
    ).all()
    out: dict[tuple[str, int, int], int] = {}
    for t, a, b, n in rows:
        k = (t, min(a, b), max(a, b))
        out[k] = out.get(k, 0) + int(n)
    return out


def _load_history(db: Database, study_id: int, after: int) -> list[tuple[int, str, int, int, str]]:
    """The study's judgments with id > ``after`` (excluded annotators left out), for a scheduler's state."""
    with db.engine.connect() as conn:
        return [tuple(r) for r in conn.execute(_Q_HISTORY, {"after": after, "study": study_id})]


def _left_counts(db: Database, conn, study_id: int) -> dict[tuple[int, int], int]:
    """The study's (left agent, right agent) -> served count, loaded once per process, then kept here."""
    state = _state(db)
    with state.lock:
        got = state.left_counts.get(study_id)
    if got is not None:
        return got
    with state.load_lock:  # concurrent first requests: one reads the study, the others wait for it
        with state.lock:
            got = state.left_counts.get(study_id)
        if got is not None:
            return got
        loaded = {(l, r): int(n) for l, r, n in conn.execute(_Q_LEFT_COUNTS, {"study": study_id})}
        with state.lock:
            return state.left_counts.setdefault(study_id, loaded)


def _counterbalanced(counts: dict[tuple[int, int], int], agent_of: dict[int, int], rng: random.Random,
                     a: int, b: int) -> tuple[int, int]:
    """(left, right) for videos a, b: the agent shown on the left less often against the other goes left
    (a coin decides a tie), so every agent pair alternates sides instead of drifting by chance."""
    x, y = agent_of.get(a), agent_of.get(b)
    nx, ny = counts.get((x, y), 0), counts.get((y, x), 0)
    if nx > ny or (nx == ny and rng.random() < 0.5):
        return b, a
    return a, b


def _pick_repeat(conn, study_id: int, annotator_id: int, cands: "_Candidates", seen: set[frozenset],
                 rng: random.Random) -> Optional[tuple[int, PairChoice]]:
    """A judged pair of the study to serve again with sides swapped: ``(original assignment id, choice)``.

    Any annotator's judgment may be repeated (intra- and inter-rater agreement), but never one this
    annotator already repeated, and a pair of someone else's only if this annotator has not seen it.
    Picks from a random judgment id on (a primary-key walk), so the cost does not grow with the study.
    """
    lo, hi = conn.execute(_Q_JUDGMENT_ID_RANGE, {"study": study_id}).one()
    if lo is None:
        return None
    for _ in range(3):
        rows = list(conn.execute(_Q_REPEAT_FROM, {"from_id": rng.randint(lo, hi), "study": study_id}))
        rng.shuffle(rows)
        for orig, task, lv, rv, owner in rows:
            if lv not in cands.agent_of or rv not in cands.agent_of:
                continue
            if owner != annotator_id and frozenset((lv, rv)) in seen:
                continue
            if conn.execute(_Q_REPEATED_BY, {"annotator": annotator_id, "original": orig}).first() is not None:
                continue
            return orig, PairChoice(task, rv, lv)  # sides swapped
    return None


def _pick_gold(conn, cands: "_Candidates", seen: set[frozenset], rng: random.Random) -> Optional[PairChoice]:
    """An admin-marked gold pair of this study's videos that the annotator has not seen."""
    pairs = [(a, b) for a, b in conn.execute(_Q_GOLD)
             if a in cands.agent_of and b in cands.agent_of and cands.task_of[a] == cands.task_of[b]
             and frozenset((a, b)) not in seen]
    if not pairs:
        return None
    a, b = rng.choice(pairs)
    return PairChoice(cands.task_of[a], a, b)


def next_assignment(db: Database, annotator_id: int, *, ttl_s: float = 1800, study: Optional[str] = None,
                    rng: Optional[random.Random] = None) -> Optional[ServedPair]:
    """The pair this annotator should judge next, or None when none is left for them.

    Re-serves the annotator's unanswered, unexpired assignment if there is one. Otherwise, with the
    study's ``gold_fraction`` chance a gold pair (admin-marked answer), with its ``repeat_fraction``
    chance a pair judged before served again with sides swapped (``repeat_of_id``), else the study's
    scheduler's pair never served to this annotator, counterbalanced left/right per agent pair. All
    three look the same to the annotator. Raises :class:`NoStudy` when no study is open.

    Cost: one read transaction of a few indexed queries; a new pair adds one short ``BEGIN
    IMMEDIATE`` transaction (re-check, insert). The scheduler runs outside the write lock.
    """
    rng = rng or random.Random(secrets.randbits(64))
    now = utcnow()
    special: Optional[tuple[Optional[int], PairChoice]] = None  # (repeat of, choice) for gold / repeats
    with db.engine.connect() as s:
        st = _find_study(s, study)
        if st is None:
            st = ensure_default_study(db)
        *stamp, done = s.execute(_Q_STAMP_DONE, {"annotator": annotator_id}).one()
        cands = _candidates(db, s, st, tuple(stamp))
        done = int(done or 0)
        pending = _pending(s, annotator_id, st.id, now)
        if pending is not None and pending[1] in cands.tasks:
            return _served(pending, cands.tasks, st, done)
        seen = _seen_pairs(db, s, annotator_id, st.id)
        counts = _left_counts(db, s, st.id)
        gold_fraction = float(getattr(st, "gold_fraction", 0.0) or 0.0)
        repeat_fraction = float(st.repeat_fraction or 0.0)
        roll = rng.random()
        if roll < gold_fraction:
            gold = _pick_gold(s, cands, seen, rng)
            special = (None, gold) if gold is not None else None
        elif roll < gold_fraction + repeat_fraction:
            special = _pick_repeat(s, st.id, annotator_id, cands, seen, rng)
        scheduler = get_scheduler(st.scheduler)
        ctx = PairContext(st.id, annotator_id, cands.videos, seen, rng, dict(cands.agent_names),
                          same_seed=cands.same_seed)
        if getattr(scheduler, "needs_counts", False):
            ctx.pair_counts = _pair_counts(s, st.id)
        if getattr(scheduler, "needs_history", False):
            state = _state(db)
            with state.lock:
                ctx.memory = state.scheduler_memory.setdefault(st.id, {})
            ctx.load_history = functools.partial(_load_history, db, st.id)
    for _attempt in range(3):
        repeat_of, choice = special if special is not None else (None, scheduler(ctx))
        if choice is None:
            return None
        left_token, right_token = secrets.token_urlsafe(24), secrets.token_urlsafe(24)
        with db.write() as session:  # this process's writers queue here (Database.write), one at a time
            s = session.connection()
            pending = _pending(s, annotator_id, st.id, now)  # a concurrent request of the same annotator
            if pending is not None:
                return _served(pending, cands.tasks, st, done)
            if repeat_of is not None:
                a, b = choice.left_video_id, choice.right_video_id  # deliberately swapped: no counterbalancing
                if s.execute(_Q_REPEATED_BY, {"annotator": annotator_id, "original": repeat_of}).first() is not None:
                    special = None  # repeated meanwhile by a concurrent request: serve a normal pair
                    continue
            else:
                a, b = choice.left_video_id, choice.right_video_id
                clash = s.scalar(_Q_CLASH, {"annotator": annotator_id, "study": st.id, "a": a, "b": b})
                if clash is not None:
                    ctx.seen.add(frozenset((a, b)))
                    _remember_seen(db, annotator_id, st.id, a, b)
                    special = None
                    continue
                a, b = _counterbalanced(counts, cands.agent_of, rng, a, b)
            expires = now + timedelta(seconds=ttl_s)
            new_id = s.execute(_INSERT_ASSIGNMENT, dict(
                study_id=st.id, annotator_id=annotator_id, task_id=choice.task_id, repeat_of_id=repeat_of,
                left_video_id=a, right_video_id=b, left_token=left_token, right_token=right_token,
                created_at=now, expires_at=expires,
            )).inserted_primary_key[0]
            key = (cands.agent_of.get(a), cands.agent_of.get(b))
            counts[key] = counts.get(key, 0) + 1  # under the process's write lock
        _remember_seen(db, annotator_id, st.id, a, b)
        return _served((new_id, choice.task_id, left_token, right_token, expires), cands.tasks, st, done)
    return None


def warm_up(db: Database) -> list[str]:
    """Load what the first ``/api/next`` of each open study would (judgeable videos, left/right counts,
    a ``balanced``/``active`` study's state replayed from all its judgments). Call once at server start:
    otherwise the first requests after a restart queue behind that work. Returns the studies warmed."""
    warmed = []
    with db.engine.connect() as s:
        studies = list(s.execute(select(*_STUDY_COLS).where(Study.active.is_(True)).order_by(Study.id)))
        for st in studies:
            cands = _candidates(db, s, st)
            _left_counts(db, s, st.id)
            scheduler = get_scheduler(st.scheduler)
            if isinstance(scheduler, RatingsScheduler):
                state = _state(db)
                with state.lock:
                    memory = state.scheduler_memory.setdefault(st.id, {})
                ctx = PairContext(st.id, 0, cands.videos, set(), random.Random(0), dict(cands.agent_names),
                                  memory=memory, load_history=functools.partial(_load_history, db, st.id),
                                  same_seed=cands.same_seed)
                scheduler.warm(ctx)
            warmed.append(st.name)
    return warmed


# --------------------------------------------------------------------------- judgments

def _view(jid, assignment_id, outcome, left_level, right_level, left_ms, right_ms, created_at) -> dict[str, Any]:
    created = _aware(created_at)
    return {
        "id": jid, "assignment": assignment_id, "outcome": outcome,
        "levels": {"left": left_level, "right": right_level},
        "watched_ms": {"left": left_ms, "right": right_ms},
        "created_at": created.isoformat() if created else None,
    }


def judgment_view(j: Judgment) -> dict[str, Any]:
    """A stored judgment as its annotator may see it (no agents, no video ids)."""
    return _view(j.id, j.assignment_id, j.outcome, j.left_level, j.right_level, j.left_watched_ms,
                 j.right_watched_ms, j.created_at)


def _check_level(side: str, value: Any, n_levels: int) -> Optional[int]:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise InvalidJudgment(f"levels.{side} must be an integer rubric level, not {type(value).__name__}")
    if not 0 <= value < n_levels:
        raise InvalidJudgment(f"levels.{side} must be between 0 and {n_levels - 1} (this task's rubric has "
                              f"{n_levels} levels), got {value}")
    return value


def _check_watched(side: str, value: Any) -> Optional[int]:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != value:
        raise InvalidJudgment(f"watched_ms.{side} must be a number of milliseconds")
    if not 0 <= value <= MAX_WATCHED_MS:
        raise InvalidJudgment(f"watched_ms.{side} must be between 0 and {MAX_WATCHED_MS}, got {value}")
    return int(value)


def submit_judgment(db: Database, annotator_id: int, assignment_id: int, outcome: str,
                    levels: Optional[dict[str, Any]] = None,
                    watched_ms: Optional[dict[str, Any]] = None) -> tuple[dict[str, Any], bool]:
    """Store the annotator's answer to ``assignment_id``; return ``(judgment_view, created)``.

    ``judgment_view`` includes ``done``, the annotator's number of judgments afterwards. The same
    assignment judged again returns the first judgment with ``created=False`` and stores nothing.
    Raises :class:`NotFound` (no such assignment), :class:`NotYours` (served to someone else),
    :class:`Expired` (past its expiry, unanswered), :class:`InvalidJudgment` (a value the study or
    the task's rubric does not allow).
    """
    if outcome not in OUTCOMES:
        raise InvalidJudgment(f"outcome must be one of {', '.join(OUTCOMES)}, got {outcome!r}")
    levels = levels or {}
    watched_ms = watched_ms or {}

    def done(s) -> int:
        return int(s.scalar(_Q_DONE, {"annotator": annotator_id}) or 0)

    try:
        with db.write() as session:
            s = session.connection()
            row = s.execute(_Q_SUBMIT, {"assignment": assignment_id}).first()
            if row is None:
                raise NotFound(f"there is no assignment {assignment_id}")
            owner, study_id, expires_at, allow_ties, ask_levels, rubric = row[:6]
            if owner != annotator_id:
                raise NotYours(f"assignment {assignment_id} was served to another annotator")
            if row[6] is not None:
                return dict(_view(*row[6:]), done=done(s)), False
            if _aware(expires_at) <= utcnow():
                raise Expired(f"assignment {assignment_id} expired at {_aware(expires_at).isoformat()}; "
                              "fetch a new pair from /api/next")
            if outcome == "tie" and not allow_ties:
                raise InvalidJudgment("this study is forced choice: the outcome must be left or right")
            n_levels = len(rubric or [])
            left_level = _check_level("left", levels.get("left"), n_levels)
            right_level = _check_level("right", levels.get("right"), n_levels)
            if ask_levels and (left_level is None or right_level is None):
                raise InvalidJudgment("this study asks for the rubric level each video reached: "
                                      "send levels.left and levels.right")
            values = dict(assignment_id=assignment_id, study_id=study_id, annotator_id=annotator_id, outcome=outcome,
                          left_level=left_level, right_level=right_level,
                          left_watched_ms=_check_watched("left", watched_ms.get("left")),
                          right_watched_ms=_check_watched("right", watched_ms.get("right")),
                          created_at=utcnow())
            jid = s.execute(_INSERT_JUDGMENT, values).inserted_primary_key[0]
            return dict(_view(jid, assignment_id, outcome, left_level, right_level, values["left_watched_ms"],
                              values["right_watched_ms"], values["created_at"]), done=done(s)), True
    except IntegrityError:  # lost a race on the unique assignment_id (databases without BEGIN IMMEDIATE)
        with db.engine.connect() as s:
            existing = s.execute(_Q_JUDGMENT, {"assignment": assignment_id}).first()
            if existing is None:
                raise
            return dict(_view(*existing), done=done(s)), False


# --------------------------------------------------------------------------- videos

@dataclass(frozen=True)
class VideoFile:
    """Where the bytes behind an opaque video token are, and what may be said about them.

    ``path`` is the stored file (``Video.path`` under the video store; older rows without it use the
    content-addressed ``<sha[:2]>/<sha>.mp4``). The file name is a content hash, never shown to anyone.
    """

    path: Path
    side: str
    served_at: datetime


def video_path(video_dir: str | Path, sha256: str) -> Path:
    """The content-addressed location of a stored video (``<store>/<sha[:2]>/<sha>.mp4``)."""
    return Path(video_dir) / sha256[:2] / f"{sha256}.mp4"


def video_for_token(db: Database, token: str, annotator_id: Optional[int], video_dir: str | Path) -> Optional[VideoFile]:
    """The file behind ``token`` if it was served to ``annotator_id``; None otherwise (the caller answers 404)."""
    if not token or annotator_id is None or len(token) > 64:
        return None
    state = _state(db)
    hit = state.tokens.get(token)
    if hit is not None:
        return hit[1] if hit[0] == annotator_id else None
    with db.engine.connect() as s:
        a = s.execute(_Q_BY_TOKEN, {"token": token}).first()
        if a is None or a.annotator_id != annotator_id:
            return None
        side = "left" if a.left_token == token else "right"
        vid = a.left_video_id if side == "left" else a.right_video_id
        row = s.execute(_Q_VIDEO_FILE, {"video": vid}).first()
    if row is None:
        return None
    sha, rel = row
    path = (Path(video_dir) / rel) if rel else video_path(video_dir, sha)
    vf = VideoFile(path, side, _aware(a.created_at))
    with state.lock:
        if len(state.tokens) > 200_000:
            state.tokens.clear()
        state.tokens[token] = (a.annotator_id, vf)
    return vf


# --------------------------------------------------------------------------- admin overview

def judgment_stamp(db: Database) -> tuple:
    """Changes whenever a judgment is stored or an annotator is (un)excluded: a cache key for leaderboards."""
    with db.engine.connect() as conn:
        return tuple(conn.execute(select(
            select(func.count(Judgment.id)).scalar_subquery(), select(func.max(Judgment.id)).scalar_subquery(),
            select(func.count(Annotator.id)).where(Annotator.excluded.is_(True)).scalar_subquery(),
            select(func.sum(Annotator.id)).where(Annotator.excluded.is_(True)).scalar_subquery())).one())


def catalog_overview(db: Database) -> dict[str, Any]:
    """Agents, tasks with video counts, studies and totals, for the admin home page."""
    with db.session() as s:
        agents = [
            {"id": i, "name": n, "kind": k, "videos": int(c)}
            for i, n, k, c in s.execute(
                select(Agent.id, Agent.name, Agent.kind, func.count(Video.id))
                .outerjoin(Video, Video.agent_id == Agent.id).group_by(Agent.id).order_by(Agent.name))
        ]
        per_task: dict[str, dict[str, int]] = {}
        for tid, aname, c in s.execute(
                select(Video.task_id, Agent.name, func.count(Video.id)).join(Agent, Agent.id == Video.agent_id)
                .group_by(Video.task_id, Agent.name)):
            per_task.setdefault(tid, {})[aname] = int(c)
        tasks = [
            {"id": t.id, "group": t.group, "title": t.title, "videos": sum(per_task.get(t.id, {}).values()),
             "by_agent": per_task.get(t.id, {}),
             "judgeable": sum(1 for c in per_task.get(t.id, {}).values() if c) >= 2}
            for t in s.scalars(select(Task).order_by(Task.group, Task.id))
        ]
        studies = [
            {"id": st.id, "name": st.name, "agents": st.agents, "tasks": st.tasks, "allow_ties": st.allow_ties,
             "ask_levels": st.ask_levels, "scheduler": st.scheduler, "repeat_fraction": st.repeat_fraction,
             "gold_fraction": st.gold_fraction,
             "scheduler_in_use": st.scheduler if get_scheduler(st.scheduler) is not uniform_scheduler else "uniform",
             "active": st.active}
            for st in s.scalars(select(Study).order_by(Study.id))
        ]
        totals = {
            "judgments": int(s.scalar(select(func.count(Judgment.id))) or 0),
            "assignments": int(s.scalar(select(func.count(Assignment.id))) or 0),
            "annotators": int(s.scalar(select(func.count(Annotator.id))) or 0),
            "videos": int(s.scalar(select(func.count(Video.id))) or 0),
        }
    return {"agents": agents, "tasks": tasks, "studies": studies, "totals": totals}
