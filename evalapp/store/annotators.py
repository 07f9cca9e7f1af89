"""Annotators and their sign-in tokens.

Why hashed: a sign-in link is a bearer credential. Only its SHA-256 is stored, so a copy of the
database does not let anyone sign in; a token of 32 random bytes needs no slow hash (there is
nothing to brute-force), and the unique index on ``token_hash`` makes a lookup one index probe.
"""
from __future__ import annotations

import hashlib
import secrets
from typing import Optional

from typing import Any

import numpy as np
from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import aliased

from .db import Database
from .models import Agent, Annotator, GoldPair, Judgment, Video

__all__ = ["AnnotatorExists", "hash_token", "create_annotator", "new_token", "find_by_token", "get_annotator",
           "list_annotators",
           "set_excluded", "GoldPairError", "add_gold_pair", "list_gold_pairs", "set_quality_fractions",
           "annotator_quality", "repeat_labels", "PAIR_LABELS"]


class AnnotatorExists(ValueError):
    """An annotator with this name is already registered."""


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def create_annotator(db: Database, name: str, is_admin: bool = False) -> tuple[Annotator, str]:
    """Register ``name``; return the row and the plain sign-in token (shown once, never stored)."""
    name = (name or "").strip()
    if not name:
        raise ValueError("an annotator needs a non-empty name")
    if len(name) > 120:
        raise ValueError("an annotator's name is at most 120 characters")
    token = secrets.token_urlsafe(32)
    try:
        with db.write() as s:
            if s.scalar(select(Annotator.id).where(Annotator.name == name)) is not None:
                raise AnnotatorExists(f"an annotator named {name!r} already exists")
            annotator = Annotator(name=name, token_hash=hash_token(token), is_admin=bool(is_admin))
            s.add(annotator)
            s.flush()
    except IntegrityError as e:  # a concurrent add of the same name (non-SQLite databases)
        raise AnnotatorExists(f"an annotator named {name!r} already exists") from e
    return annotator, token


def new_token(db: Database, name: str, admin_only: bool = False) -> tuple[Annotator, str]:
    """Give the annotator ``name`` a fresh sign-in token and return it (shown once); the old link stops working.
    For a lost link, and for `evalapp up`, which prints a working admin link on every start without adding an
    admin each time. LookupError if there is no such annotator (or, with ``admin_only``, it is not an admin)."""
    token = secrets.token_urlsafe(32)
    with db.write() as s:
        a = s.scalar(select(Annotator).where(Annotator.name == (name or "").strip()))
        if a is None:
            raise LookupError(f"there is no annotator named {name!r}")
        if admin_only and not a.is_admin:
            raise LookupError(f"the annotator {name!r} is not an admin")
        a.token_hash = hash_token(token)
        s.flush()
        return a, token


def find_by_token(db: Database, token: Optional[str]) -> Optional[Annotator]:
    """The annotator whose sign-in token is ``token``, or None (also for empty/absurd input)."""
    if not token or len(token) > 200:
        return None
    with db.session() as s:
        return s.scalar(select(Annotator).where(Annotator.token_hash == hash_token(token)))


def get_annotator(db: Database, annotator_id: int) -> Optional[Annotator]:
    with db.session() as s:
        return s.get(Annotator, annotator_id)


def list_annotators(db: Database) -> list[dict]:
    """Every annotator with the number of judgments made (for the admin pages)."""
    with db.session() as s:
        counts = dict(s.execute(select(Judgment.annotator_id, func.count()).group_by(Judgment.annotator_id)).all())
        rows = s.scalars(select(Annotator).order_by(Annotator.id)).all()
        return [
            {"id": a.id, "name": a.name, "is_admin": a.is_admin, "excluded": a.excluded,
             "created_at": a.created_at, "judgments": int(counts.get(a.id, 0))}
            for a in rows
        ]


def set_excluded(db: Database, annotator_id: int, excluded: bool) -> Annotator:
    """Leave this annotator's judgments out of the leaderboards (kept in the database) or take them back."""
    with db.write() as s:
        a = s.get(Annotator, annotator_id)
        if a is None:
            raise LookupError(f"there is no annotator {annotator_id}")
        a.excluded = bool(excluded)
        return a


# ---------------------------------------------------------------------------------------------- gold pairs

class GoldPairError(ValueError):
    """A gold pair the admin asked for that cannot be stored (unknown video, different tasks, duplicate...)."""


GOLD_EXPECTED = ("a", "b", "tie")


def add_gold_pair(db: Database, video_a_id: int, video_b_id: int, expected: str) -> dict:
    """Mark the pair (video a, video b) with its expected answer: "a" (a is better), "b" or "tie".

    Both videos must exist, differ, and show the same task (a pair is only ever served within a task).
    The pair is stored once whatever the order: (b, a) after (a, b) is a duplicate.
    """
    if expected not in GOLD_EXPECTED:
        raise GoldPairError(f"expected must be one of {', '.join(GOLD_EXPECTED)}, got {expected!r}")
    if video_a_id == video_b_id:
        raise GoldPairError("a gold pair needs two different videos")
    with db.write() as s:
        va, vb = s.get(Video, video_a_id), s.get(Video, video_b_id)
        for vid, v in ((video_a_id, va), (video_b_id, vb)):
            if v is None:
                raise GoldPairError(f"there is no video {vid}")
        if va.task_id != vb.task_id:
            raise GoldPairError(f"video {video_a_id} shows {va.task_id} and video {video_b_id} shows {vb.task_id}: "
                                "a gold pair must show the same task")
        dup = s.scalar(select(GoldPair.id).where(
            ((GoldPair.video_a_id == video_a_id) & (GoldPair.video_b_id == video_b_id))
            | ((GoldPair.video_a_id == video_b_id) & (GoldPair.video_b_id == video_a_id))))
        if dup is not None:
            raise GoldPairError(f"videos {video_a_id} and {video_b_id} are already gold pair {dup}")
        g = GoldPair(video_a_id=video_a_id, video_b_id=video_b_id, expected=expected)
        s.add(g)
        s.flush()
        return {"id": g.id, "video_a": video_a_id, "video_b": video_b_id, "expected": expected, "task": va.task_id}


def list_gold_pairs(db: Database) -> list[dict]:
    """Every gold pair, de-blinded (admin only): videos, their agents, the task and the expected answer."""
    va, vb = aliased(Video), aliased(Video)
    aa, ab = aliased(Agent), aliased(Agent)
    with db.session() as s:
        rows = s.execute(
            select(GoldPair.id, GoldPair.video_a_id, GoldPair.video_b_id, GoldPair.expected, va.task_id, aa.name,
                   ab.name).join(va, va.id == GoldPair.video_a_id).join(vb, vb.id == GoldPair.video_b_id)
            .join(aa, aa.id == va.agent_id).join(ab, ab.id == vb.agent_id).order_by(GoldPair.id)).all()
    return [{"id": i, "video_a": a, "video_b": b, "expected": e, "task": t, "agent_a": na, "agent_b": nb}
            for i, a, b, e, t, na, nb in rows]


def set_quality_fractions(db: Database, study: str, repeat_fraction: float | None = None,
                          gold_fraction: float | None = None) -> dict:
    """Set a study's share of repeated pairs and of gold pairs (each in [0, 1], together at most 1); the checks
    are ``evalapp.store.studies``' (LookupError for an unknown study, a ValueError naming the field)."""
    from .studies import update_study
    fields = {k: v for k, v in (("repeat_fraction", repeat_fraction), ("gold_fraction", gold_fraction))
              if v is not None}
    d = update_study(db, study, **fields)
    return {"study": d["name"], "repeat_fraction": d["repeat_fraction"], "gold_fraction": d["gold_fraction"]}


# ---------------------------------------------------------------------------------------------- quality

# Labels for agreement, always about the same two videos (the original assignment's left video = "first"):
PAIR_LABELS = {"second better": 0, "tie": 1, "first better": 2}


def _winner_video(row) -> int | None:
    return None if row.outcome == "tie" else (row.video_left_id if row.outcome == "left" else row.video_right_id)


def _pair_label(row, first_video: int) -> int:
    w = _winner_video(row)
    return 1 if w is None else (2 if w == first_video else 0)


def repeat_labels(rows) -> dict[str, tuple[list[int], list[int]]]:
    """Per annotator who answered repeats: (labels of the originals, labels of their repeats), aligned.

    rows: ``JudgmentRow``s (all of them, excluded annotators included). A repeat was served with sides
    swapped; both answers are mapped to "which of the two videos won" before comparing (``PAIR_LABELS``).
    """
    by_assignment = {r.assignment_id: r for r in rows}
    out: dict[str, tuple[list[int], list[int]]] = {}
    for r in rows:
        if r.repeat_of is None or r.repeat_of not in by_assignment:
            continue
        o = by_assignment[r.repeat_of]
        first = o.video_left_id
        r1, r2 = out.setdefault(r.annotator, ([], []))
        r1.append(_pair_label(o, first))
        r2.append(_pair_label(r, first))
    return out


def _finite(x) -> float | None:
    return float(x) if x is not None and np.isfinite(x) else None


def _kappa(r1, r2) -> float | None:
    from ..ratings.agreement import cohens_kappa
    if not r1:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        return _finite(cohens_kappa(r1, r2, n_categories=3))


def annotator_quality(db: Database, study: str | None = None) -> dict[str, Any]:
    """Per annotator: judgments, agreement on repeats (raw and Cohen's kappa), position bias (share of
    "left" among decided judgments with a 95% Wilson interval), time per judgment (served -> judged),
    gold accuracy (with its interval). All figures come from ``evalapp.ratings.agreement``.

    Returns {"annotators": [...], "overall": {"repeats", "agreement", "kappa", "alpha", "gold", "gold_accuracy"}}.
    Excluded annotators are listed (flagged): quality is how an admin decides whom to exclude.
    """
    from ..ratings import agreement as ag
    from .judgments import judgment_rows

    rows = judgment_rows(db, study, include_excluded=True)
    gold = {frozenset((g["video_a"], g["video_b"])): g for g in list_gold_pairs(db)}
    repeats = repeat_labels(rows)
    by_name: dict[str, list] = {}
    for r in rows:
        by_name.setdefault(r.annotator, []).append(r)
    out = []
    all_g_ans, all_g_exp = [], []
    for a in list_annotators(db):
        mine = by_name.get(a["name"], [])
        left_won = [1.0 if r.outcome == "left" else 0.0 if r.outcome == "right" else 0.5 for r in mine]
        pb = ag.position_bias(left_won)
        secs = [(r.judged_at - r.served_at).total_seconds() if r.judged_at and r.served_at else float("nan")
                for r in mine]
        tpj = ag.time_per_judgment(secs)
        g_ans, g_exp = [], []
        for r in mine:
            g = gold.get(frozenset((r.video_left_id, r.video_right_id)))
            if g is None:
                continue
            w = _winner_video(r)
            g_ans.append("tie" if w is None else ("a" if w == g["video_a"] else "b"))
            g_exp.append(g["expected"])
        all_g_ans += g_ans
        all_g_exp += g_exp
        gold_stats = (ag.per_annotator_gold([a["name"]] * len(g_ans), g_ans, g_exp)[a["name"]] if g_ans
                      else {"gold": 0, "correct": 0, "accuracy": None, "ci_low": None, "ci_high": None})
        r1, r2 = repeats.get(a["name"], ([], []))
        out.append({
            "id": a["id"], "name": a["name"], "is_admin": a["is_admin"], "excluded": a["excluded"],
            "judgments": len(mine),
            "repeats": len(r1), "agreement": _finite(ag.raw_agreement(r1, r2)) if r1 else None, "kappa": _kappa(r1, r2),
            "left": pb["left"], "decided": pb["decided"], "left_share": _finite(pb["share"]),
            "left_ci_low": _finite(pb["ci_low"]), "left_ci_high": _finite(pb["ci_high"]), "position_biased": pb["biased"],
            "median_seconds": tpj["median"], "too_fast": tpj["too_fast"],
            "gold": gold_stats["gold"], "gold_correct": gold_stats["correct"],
            "gold_accuracy": _finite(gold_stats["accuracy"]), "gold_ci_low": _finite(gold_stats["ci_low"]),
            "gold_ci_high": _finite(gold_stats["ci_high"]),
        })
    p1 = [x for r1, _ in repeats.values() for x in r1]
    p2 = [x for _, r2 in repeats.values() for x in r2]
    alpha = None
    if p1:
        table = np.zeros((len(p1), 3), dtype=np.int64)
        table[np.arange(len(p1)), p1] += 1
        table[np.arange(len(p2)), p2] += 1
        with np.errstate(divide="ignore", invalid="ignore"):
            alpha = _finite(ag.krippendorff_alpha_nominal(table))
    overall = {"repeats": len(p1), "agreement": _finite(ag.raw_agreement(p1, p2)) if p1 else None,
               "kappa": _kappa(p1, p2), "alpha": alpha, "gold": len(all_g_ans),
               "gold_accuracy": _finite(ag.gold_accuracy(all_g_ans, all_g_exp)) if all_g_ans else None}
    return {"annotators": out, "overall": overall, "study": study}
