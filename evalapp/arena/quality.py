"""Annotator quality: gold pairs (admin-marked answers), agreement on repeated pairs, position bias and time per
judgment. Every figure comes from ``evalapp.ratings.agreement`` (imported where used: the app starts without
SciPy); the rows from ``evalapp.store``.
"""
from __future__ import annotations

from typing import Any, Optional

import numpy as np

from .. import errors
from ..store import annotators as rows
from ..store.db import Database
from ..store.judgments import JudgmentRow
from .leaderboards import judgment_rows
from .studies import update_study
from .trust import OUTLIER_ALPHA, trust_figures

__all__ = ["GoldPairError", "GOLD_EXPECTED", "PAIR_LABELS", "add_gold_pair", "set_quality_fractions",
           "repeat_labels", "annotator_quality"]

GOLD_EXPECTED = ("a", "b", "tie")
# Labels for agreement, always about the same two videos (the original assignment's left video = "first"):
PAIR_LABELS = {"second better": 0, "tie": 1, "first better": 2}


class GoldPairError(errors.InvalidInput):
    """A gold pair the admin asked for that cannot be stored (unknown video, different tasks, duplicate...)."""


def add_gold_pair(db: Database, video_a_id: int, video_b_id: int, expected: str) -> dict:
    """Mark the pair (video a, video b) with its expected answer: "a" (a is better), "b" or "tie".

    Both videos must exist, differ, and show the same task (a pair is only ever served within a task).
    The pair is stored once whatever the order: (b, a) after (a, b) is a duplicate.
    """
    if expected not in GOLD_EXPECTED:
        raise GoldPairError(f"expected must be one of {', '.join(GOLD_EXPECTED)}, got {expected!r}")
    if video_a_id == video_b_id:
        raise GoldPairError("a gold pair needs two different videos")
    task = rows.video_tasks(db, [video_a_id, video_b_id])
    for vid in (video_a_id, video_b_id):
        if vid not in task:
            raise GoldPairError(f"there is no video {vid}")
    if task[video_a_id] != task[video_b_id]:
        raise GoldPairError(f"video {video_a_id} shows {task[video_a_id]} and video {video_b_id} shows "
                            f"{task[video_b_id]}: a gold pair must show the same task")
    dup = rows.gold_pair_id(db, video_a_id, video_b_id)
    if dup is not None:
        raise GoldPairError(f"videos {video_a_id} and {video_b_id} are already gold pair {dup}")
    gid = rows.insert_gold_pair(db, video_a_id, video_b_id, expected)
    return {"id": gid, "video_a": video_a_id, "video_b": video_b_id, "expected": expected, "task": task[video_a_id]}


def set_quality_fractions(db: Database, study: str, repeat_fraction: float | str | None = None,
                          gold_fraction: float | str | None = None) -> dict:
    """Set a study's share of repeated pairs and of gold pairs (each in [0, 1], together at most 1); the checks
    are ``evalapp.arena.studies``' (NoStudy for an unknown study, a StudyError naming the field)."""
    fields = {k: v for k, v in (("repeat_fraction", repeat_fraction), ("gold_fraction", gold_fraction))
              if v is not None}
    d = update_study(db, study, **fields)
    return {"study": d["name"], "repeat_fraction": d["repeat_fraction"], "gold_fraction": d["gold_fraction"]}


def _winner_video(row: JudgmentRow) -> int | None:
    if row.outcome in ("tie", "both_bad"):
        return None
    return row.video_left_id if row.outcome == "left" else row.video_right_id


def _pair_label(row: JudgmentRow, first_video: int) -> int:
    w = _winner_video(row)
    return 1 if w is None else (2 if w == first_video else 0)


def repeat_labels(judged: list[JudgmentRow]) -> dict[str, tuple[list[int], list[int]]]:
    """Per annotator who answered repeats: (labels of the originals, labels of their repeats), aligned.

    judged: ``JudgmentRow``s (all of them, excluded annotators included). A repeat was served with sides
    swapped; both answers are mapped to "which of the two videos won" before comparing (``PAIR_LABELS``).
    """
    by_assignment = {r.assignment_id: r for r in judged}
    out: dict[str, tuple[list[int], list[int]]] = {}
    for r in judged:
        if r.repeat_of is None or r.repeat_of not in by_assignment:
            continue
        o = by_assignment[r.repeat_of]
        first = o.video_left_id
        r1, r2 = out.setdefault(r.annotator, ([], []))
        r1.append(_pair_label(o, first))
        r2.append(_pair_label(r, first))
    return out


def _finite(x: Any) -> float | None:
    return float(x) if x is not None and np.isfinite(x) else None


def _kappa(r1: list[int], r2: list[int]) -> float | None:
    from ..ratings.agreement import cohens_kappa

    if not r1:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        return _finite(cohens_kappa(r1, r2, n_categories=3))


def _alpha(r1: list[int], r2: list[int]) -> float | None:
    from ..ratings.agreement import krippendorff_alpha_pairs

    return _finite(krippendorff_alpha_pairs(r1, r2, 3)) if r1 else None


_NO_GOLD = {"gold": 0, "correct": 0, "accuracy": None, "ci_low": None, "ci_high": None}


def _gold_answers(mine: list[JudgmentRow], gold: dict[frozenset, dict]) -> tuple[list[str], list[str]]:
    """The annotator's answers to gold pairs ("a" / "b" / "tie", about the gold pair's a and b) and the expected."""
    answers, expected = [], []
    for r in mine:
        g = gold.get(frozenset((r.video_left_id, r.video_right_id)))
        if g is None:
            continue
        w = _winner_video(r)
        answers.append("tie" if w is None else ("a" if w == g["video_a"] else "b"))
        expected.append(g["expected"])
    return answers, expected


def _annotator_row(a: dict, mine: list[JudgmentRow], repeats: tuple[list[int], list[int]],
                   g_ans: list[str], g_exp: list[str]) -> dict[str, Any]:
    from ..ratings import agreement as ag

    left_won = [1.0 if r.outcome == "left" else 0.0 if r.outcome == "right" else 0.5 for r in mine]
    pb = ag.position_bias(left_won)
    secs = [(r.judged_at - r.served_at).total_seconds() if r.judged_at and r.served_at else float("nan")
            for r in mine]
    tpj = ag.time_per_judgment(secs)
    gold_stats = ag.per_annotator_gold([a["name"]] * len(g_ans), g_ans, g_exp)[a["name"]] if g_ans else _NO_GOLD
    r1, r2 = repeats
    return {
        "id": a["id"], "name": a["name"], "is_admin": a["is_admin"], "excluded": a["excluded"], "access": a["access"],
        "judgments": len(mine),
        "repeats": len(r1), "agreement": _finite(ag.raw_agreement(r1, r2)) if r1 else None, "kappa": _kappa(r1, r2),
        "alpha": _alpha(r1, r2),
        "left": pb["left"], "decided": pb["decided"], "left_share": _finite(pb["share"]),
        "left_ci_low": _finite(pb["ci_low"]), "left_ci_high": _finite(pb["ci_high"]), "position_biased": pb["biased"],
        "median_seconds": tpj["median"], "too_fast": tpj["too_fast"],
        "gold": gold_stats["gold"], "gold_correct": gold_stats["correct"],
        "gold_accuracy": _finite(gold_stats["accuracy"]), "gold_ci_low": _finite(gold_stats["ci_low"]),
        "gold_ci_high": _finite(gold_stats["ci_high"]),
    }


def _overall(repeats: dict[str, tuple[list[int], list[int]]], g_ans: list[str], g_exp: list[str]) -> dict[str, Any]:
    from ..ratings import agreement as ag

    p1 = [x for r1, _ in repeats.values() for x in r1]
    p2 = [x for _, r2 in repeats.values() for x in r2]
    alpha = _alpha(p1, p2)
    return {"repeats": len(p1), "agreement": _finite(ag.raw_agreement(p1, p2)) if p1 else None,
            "kappa": _kappa(p1, p2), "alpha": alpha, "gold": len(g_ans),
            "gold_accuracy": _finite(ag.gold_accuracy(g_ans, g_exp)) if g_ans else None}


def annotator_quality(db: Database, study: Optional[str] = None) -> dict[str, Any]:
    """Per annotator: judgments, agreement on repeats (raw and Cohen's kappa), position bias (share of
    "left" among decided judgments with a 95% Wilson interval), time per judgment (served -> judged),
    gold accuracy (with its interval), agreement with the consensus of the others and the outlier test on it
    (``outlier``, at the false-positive rate ``outlier_alpha``; :mod:`evalapp.arena.trust`).

    Returns {"annotators": [...], "overall": {"repeats", "agreement", "kappa", "alpha", "gold", "gold_accuracy"}}.
    Excluded annotators are listed (flagged): quality is how an admin decides whom to exclude.
    """
    judged = judgment_rows(db, study, include_excluded=True)
    gold = {frozenset((g["video_a"], g["video_b"])): g for g in rows.list_gold_pairs(db)}
    repeats = repeat_labels(judged)
    by_name: dict[str, list[JudgmentRow]] = {}
    for r in judged:
        by_name.setdefault(r.annotator, []).append(r)
    trust = trust_figures(judged)
    out = []
    all_ans: list[str] = []
    all_exp: list[str] = []
    for a in rows.list_annotators(db):
        mine = by_name.get(a["name"], [])
        g_ans, g_exp = _gold_answers(mine, gold)
        all_ans += g_ans
        all_exp += g_exp
        out.append(_annotator_row(a, mine, repeats.get(a["name"], ([], [])), g_ans, g_exp))
        out[-1].update(trust.get(a["name"], _NO_TRUST))
    return {"annotators": out, "overall": _overall(repeats, all_ans, all_exp), "study": study,
            "outlier_alpha": OUTLIER_ALPHA}


_NO_TRUST = {"consensus_tested": 0, "consensus_agreement": None, "consensus_expected": None, "outlier_p": None,
             "outlier": False, "shared_pairs": 0, "shared_agreement": None}
