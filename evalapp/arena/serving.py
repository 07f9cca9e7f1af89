"""Blinded pair serving: which pair an annotator judges next (the service behind ``/api/next``).

* **Never the same pair twice.** Every pair ever served to an annotator in a study (answered, pending or expired,
  in either order) is excluded; an unanswered, unexpired assignment is re-served instead of a new one being made,
  so reloading the page does not burn pairs.
* **Gold and repeats.** With the study's ``gold_fraction`` chance a gold pair (admin-marked answer), with its
  ``repeat_fraction`` chance a pair judged before served again with sides swapped, else the study's scheduler's
  pair, counterbalanced left/right per agent pair. All three look the same to the annotator.
* **Blinding.** A :class:`ServedPair` carries no agent name or id; videos are addressed by the assignment's
  per-side random tokens.
* **Several processes.** Every process may serve any request of any annotator (``evalapp serve --processes N``).
  What decides a pair is read from the database or re-checked in the write transaction, which every process's
  writers of a study take in turn (SQLite: ``BEGIN IMMEDIATE``; PostgreSQL: the study's advisory lock): the seen
  pairs are caught up with the annotator's newest assignments on each request, the left/right counts with the
  study's newest assignments inside the write transaction, a clash, a pending pair and a repeat are re-checked
  there. What each process keeps is listed in docs/deploy.md.
* **Cost.** One read connection of a few indexed queries (the judgeable videos, the annotator's seen pairs and the
  left/right counts are cached per process and caught up incrementally, :mod:`evalapp.arena.cache`); a new pair
  adds one short write transaction (catch up the counts, re-check, insert). The scheduler runs outside the lock.
"""
from __future__ import annotations

import functools
import random
import secrets
from dataclasses import dataclass
from datetime import datetime, timedelta
from typing import Any, Optional

from ..clock import as_utc, utcnow
from ..store import judging as sql
from ..store import studies as study_rows
from ..store.db import Database
from ..store.studies import StudyRow
from .cache import LeftCounts, SeenPairs, ServingCache, serving_cache
from .candidates import Candidates, candidates, serving_report
from .lengths import served_frames
from .pairs import HistoryScheduler, PairChoice, PairContext, Scheduler
from .schedulers import get_scheduler
from .studies import NoStudy, StudyClosed

__all__ = ["ServedPair", "next_assignment", "warm_up", "count_judgments", "judging_status",
           "why_nothing"]

count_judgments = sql.count_judgments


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


def find_study(db: Database, conn: Any, name: Optional[str]) -> StudyRow:
    """``name``'s study, else the first active one (``default``, created, when no study exists at all)."""
    if name:
        study = study_rows.study_by_name(conn, name)
        if study is None:
            raise NoStudy(f"there is no study called {name!r}")
        if not study.active:
            raise StudyClosed(f"the study {name!r} is closed")
        return study
    study = study_rows.first_active_study(conn)
    if study is not None:
        return study
    if study_rows.count_studies(conn):
        raise NoStudy("no study is open for judging")
    return study_rows.ensure_default_study(db)


def _served(row: sql.PendingRow, tasks: dict[str, dict[str, Any]], study: StudyRow, done: int) -> ServedPair:
    return ServedPair(row.id, tasks[row.task_id], row.left_token, row.right_token, bool(study.allow_ties),
                      bool(study.ask_levels), study.name, as_utc(row.expires_at), done)


def _seen_pairs(cache: ServingCache, conn: Any, annotator_id: int, study_id: int) -> set[frozenset]:
    """A copy of the pairs served to the annotator in the study, brought up to date with what any process served
    them since this one last looked (one index walk over their newest assignments)."""
    key = (annotator_id, study_id)
    got = cache.seen.get(key)
    after = got.upto if got is not None else 0
    rows = sql.seen_pairs(conn, annotator_id, study_id, after)
    with cache.lock:
        got = cache.seen.setdefault(key, SeenPairs)
        for aid, a, b in rows:
            got.pairs.add(frozenset((a, b)))
            got.upto = max(got.upto, aid)
        return set(got.pairs)


def _remember_seen(cache: ServingCache, annotator_id: int, study_id: int, a: int, b: int) -> None:
    got = cache.seen.get((annotator_id, study_id))
    if got is not None:
        with cache.lock:
            got.pairs.add(frozenset((a, b)))


def _left_counts(cache: ServingCache, conn: Any, study_id: int) -> LeftCounts:
    """The study's (left agent, right agent) -> served count, brought up to date with the assignments any process
    stored since this one last looked. Called inside the write transaction (whose lock, SQLite's or the study's
    PostgreSQL advisory lock, every process takes), the counts are then exact when sides are chosen."""
    got = cache.left_counts.get(study_id)
    if got is None:
        with cache.load_lock:  # concurrent first requests: one reads the study, the others wait for it
            got = cache.left_counts.get(study_id)
            if got is None:
                counts, upto = sql.left_counts(conn, study_id)
                got = cache.left_counts.setdefault(study_id, lambda: LeftCounts(counts, upto))
    with got.lock:
        for aid, left, right in sql.left_since(conn, study_id, got.upto):
            got.counts[(left, right)] = got.counts.get((left, right), 0) + 1
            got.upto = aid
    return got


def _counterbalanced(counts: dict[tuple[int, int], int], agent_of: dict[int, int], rng: random.Random,
                     a: int, b: int) -> tuple[int, int]:
    """(left, right) for videos a, b: the agent shown on the left less often against the other goes left
    (a coin decides a tie), so every agent pair alternates sides instead of drifting by chance."""
    x, y = agent_of.get(a), agent_of.get(b)
    nx, ny = counts.get((x, y), 0), counts.get((y, x), 0)
    if nx > ny or (nx == ny and rng.random() < 0.5):
        return b, a
    return a, b


def _pick_repeat(conn: Any, study_id: int, annotator_id: int, cands: Candidates, seen: set[frozenset],
                 rng: random.Random) -> Optional[tuple[int, PairChoice]]:
    """A judged pair of the study to serve again with sides swapped: ``(original assignment id, choice)``.

    Any annotator's judgment may be repeated (intra- and inter-rater agreement), but never one this
    annotator already repeated, and a pair of someone else's only if this annotator has not seen it.
    Picks from a random judgment id on (a primary-key walk), so the cost does not grow with the study.
    """
    lo, hi = sql.judgment_id_range(conn, study_id)
    if lo is None:
        return None
    for _ in range(3):
        rows = sql.judged_from(conn, study_id, rng.randint(lo, hi))
        rng.shuffle(rows)
        for orig, task, lv, rv, owner in rows:
            if lv not in cands.agent_of or rv not in cands.agent_of:
                continue
            if owner != annotator_id and frozenset((lv, rv)) in seen:
                continue
            if sql.already_repeated(conn, annotator_id, orig):
                continue
            return orig, PairChoice(task, rv, lv)  # sides swapped
    return None


def _pick_gold(conn: Any, cands: Candidates, seen: set[frozenset], rng: random.Random) -> Optional[PairChoice]:
    """An admin-marked gold pair of this study's videos that the annotator has not seen."""
    pairs = [(a, b) for a, b in sql.gold_video_pairs(conn)
             if a in cands.agent_of and b in cands.agent_of and cands.task_of[a] == cands.task_of[b]
             and frozenset((a, b)) not in seen]
    if not pairs:
        return None
    a, b = rng.choice(pairs)
    return PairChoice(cands.task_of[a], a, b)


def _special(conn: Any, st: StudyRow, annotator_id: int, cands: Candidates, seen: set[frozenset],
             rng: random.Random) -> Optional[tuple[Optional[int], PairChoice]]:
    """A gold pair or a repeat, as the study's fractions draw: ``(repeat of, choice)``, or None for a normal pair."""
    gold_fraction = float(st.gold_fraction or 0.0)
    roll = rng.random()
    if roll < gold_fraction:
        gold = _pick_gold(conn, cands, seen, rng)
        return (None, gold) if gold is not None else None
    if roll < gold_fraction + float(st.repeat_fraction or 0.0):
        return _pick_repeat(conn, st.id, annotator_id, cands, seen, rng)
    return None


def _context(db: Database, cache: ServingCache, st: StudyRow, annotator_id: int, cands: Candidates,
             seen: set[frozenset], rng: random.Random, scheduler: Scheduler) -> PairContext:
    ctx = PairContext(st.id, annotator_id, cands.videos, seen, rng, dict(cands.agent_names),
                      same_seed=cands.same_seed)
    if isinstance(scheduler, HistoryScheduler):
        ctx.memory = cache.schedulers.setdefault(st.id, scheduler.new_memory)
        ctx.load_history = functools.partial(sql.history, db, st.id)
    return ctx


@dataclass
class _Request:
    """One ``/api/next`` after its read phase: what the write phase needs."""

    db: Database
    cache: ServingCache
    study: StudyRow
    annotator_id: int
    cands: Candidates
    ctx: PairContext
    now: datetime
    ttl_s: float
    done: int


def _pair_frames(cands: Candidates, task_id: str, a: int, b: int) -> Optional[int]:
    """The length both videos are served at under the task's length rule (None: each as stored)."""
    fa, fb = cands.frames_of.get(a), cands.frames_of.get(b)
    if fa is None or fb is None:  # a gold pair's video outside the study's current videos
        return None
    return served_frames(cands.rules.get(task_id, "pad"), fa, fb)


def _store_pair(req: _Request, repeat_of: Optional[int], choice: PairChoice) -> Optional[ServedPair]:
    """Write the chosen pair as a new assignment (or re-serve a pending one); None: it clashed, choose again."""
    st, annotator_id, ctx = req.study, req.annotator_id, req.ctx
    left_token, right_token = secrets.token_urlsafe(24), secrets.token_urlsafe(24)
    a, b = choice.left_video_id, choice.right_video_id
    # Every process's writers of the study queue here, one at a time: SQLite's BEGIN IMMEDIATE, or on PostgreSQL the
    # study's lock alone. What this transaction reads and writes is the study's (its annotator's pending and seen
    # pairs, its repeats, its left/right counts and its new assignment, whose ids then follow commit order within
    # the study, as the counts' catch-up needs), so the global write lock would only queue it behind other
    # studies' writes and every judgment: with it, 4 processes made no more judgments/s than one on PostgreSQL.
    with sql.writer(req.db, serial=False) as conn:
        sql.lock_study(conn, st.id)
        pending = sql.pending(conn, annotator_id, st.id, req.now)  # a concurrent request of the same annotator
        if pending is not None:
            return _served(pending, req.cands.tasks, st, req.done)
        if repeat_of is not None:  # deliberately swapped: no counterbalancing
            if sql.already_repeated(conn, annotator_id, repeat_of):
                return None  # repeated meanwhile by a concurrent request: serve a normal pair
        else:
            if sql.clash(conn, annotator_id, st.id, a, b):
                ctx.seen.add(frozenset((a, b)))
                _remember_seen(req.cache, annotator_id, st.id, a, b)
                return None
            counts = _left_counts(req.cache, conn, st.id)
            a, b = _counterbalanced(counts.counts, req.cands.agent_of, ctx.rng, a, b)
        expires = req.now + timedelta(seconds=req.ttl_s)
        new_id = sql.insert_assignment(
            conn, study_id=st.id, annotator_id=annotator_id, task_id=choice.task_id, repeat_of_id=repeat_of,
            left_video_id=a, right_video_id=b, left_token=left_token, right_token=right_token,
            created_at=req.now, expires_at=expires, frames=_pair_frames(req.cands, choice.task_id, a, b))
    _remember_seen(req.cache, annotator_id, st.id, a, b)
    return _served(sql.PendingRow(new_id, choice.task_id, left_token, right_token, expires), req.cands.tasks, st,
                   req.done)


def next_assignment(db: Database, annotator_id: int, *, ttl_s: float = 1800, study: Optional[str] = None,
                    rng: Optional[random.Random] = None) -> Optional[ServedPair]:
    """The pair this annotator should judge next, or None when none is left for them (see the module doc).

    Re-serves the annotator's unanswered, unexpired assignment if there is one. Raises :class:`NoStudy` when no
    study is open.
    """
    rng = rng or random.Random(secrets.randbits(64))
    cache = serving_cache(db)
    now = utcnow()
    with sql.reader(db) as conn:
        st = find_study(db, conn, study)
        stamp, done = sql.video_stamp_and_done(conn, annotator_id, st.id)
        cands = candidates(cache, conn, st, stamp)
        pending = sql.pending(conn, annotator_id, st.id, now)
        if pending is not None and pending.task_id in cands.tasks:
            return _served(pending, cands.tasks, st, done)
        seen = _seen_pairs(cache, conn, annotator_id, st.id)
        special = _special(conn, st, annotator_id, cands, seen, rng)
        scheduler = get_scheduler(st.scheduler)
        ctx = _context(db, cache, st, annotator_id, cands, seen, rng, scheduler)
    req = _Request(db, cache, st, annotator_id, cands, ctx, now, ttl_s, done)
    for _attempt in range(3):
        repeat_of, choice = special if special is not None else (None, scheduler(ctx))
        if choice is None:
            return None
        served = _store_pair(req, repeat_of, choice)
        if served is not None:
            return served
        special = None
    return None


def _pairs_left(cands: Candidates, seen: set[frozenset]) -> bool:
    """Whether a pair of two agents' videos is left that the annotator was not served."""
    for per_agent in cands.videos.values():
        groups = list(per_agent.values())
        for i, a in enumerate(groups):
            for b in groups[i + 1:]:
                if any(frozenset((va, vb)) not in seen for va in a for vb in b):
                    return True
    return False


def judging_status(db: Database, annotator_id: int, study: Optional[str] = None) -> dict[str, Any]:
    """For the judging page: the study judged (``study``, else the first open one), the annotator's judgments in
    it, and ``next_study``: another open, private study that still has pairs for them (None if none)."""
    cache = serving_cache(db)
    with sql.reader(db) as conn:
        st = find_study(db, conn, study)
        out: dict[str, Any] = {"study": st.name, "done": sql.count_done(conn, annotator_id, st.id),
                               "next_study": None}
        for other in study_rows.active_studies(conn):
            if other.id == st.id or other.public:
                continue
            if _pairs_left(candidates(cache, conn, other), _seen_pairs(cache, conn, annotator_id, other.id)):
                out["next_study"] = other.name
                break
    return out


def why_nothing(db: Database, study: Optional[str] = None) -> str:
    """For an admin's empty judging page: why the study serves no pair, with numbers ("" where it can serve pairs,
    so the annotator has simply seen them all)."""
    with sql.reader(db) as conn:
        return serving_report(conn, find_study(db, conn, study))["message"]


def warm_up(db: Database) -> list[str]:
    """Load what the first ``/api/next`` of each open study would (judgeable videos, left/right counts,
    a ``balanced``/``active`` study's state replayed from all its judgments). Call once at server start:
    otherwise the first requests after a restart queue behind that work. Returns the studies warmed."""
    cache = serving_cache(db)
    warmed = []
    with sql.reader(db) as conn:
        for st in study_rows.active_studies(conn):
            cands = candidates(cache, conn, st)
            _left_counts(cache, conn, st.id)
            scheduler = get_scheduler(st.scheduler)
            if isinstance(scheduler, HistoryScheduler):
                scheduler.warm(_context(db, cache, st, 0, cands, set(), random.Random(0), scheduler))
            warmed.append(st.name)
    return warmed
