"""The payment export: one row per annotator of a study (each crowd participant, and anyone else who judged it)
with what paying them needs: judgments, time spent, median seconds per judgment, gold accuracy, flags, whether
they are excluded, and the completion code they were given.

``counted_judgments`` is the number of their judgments the leaderboards count (0 for an excluded annotator): the
same rule as the judgments export's ``counted`` column and the leaderboard (``Annotator.excluded``).
"""
from __future__ import annotations

import csv
import io
import json
from typing import Any

from .. import errors
from ..formats.escape import csv_cell
from ..store import crowd as crowd_rows
from ..store import studies as study_rows
from ..store.db import Database
from ..store.judging import reader
from .leaderboards import judgment_rows
from .quality import annotator_quality
from .studies import get_study
from .votes import watch_record

__all__ = ["PAYMENT_COLUMNS", "PAYMENT_FORMATS", "payment_records", "export_annotators"]

PAYMENT_COLUMNS = ["participant_id", "annotator", "judgments", "counted_judgments", "time_spent_s",
                   "median_seconds_per_judgment", "gold", "gold_accuracy", "flags", "excluded", "started_at",
                   "completed_at", "completion_code", "watch_rule"]
PAYMENT_FORMATS = ("csv", "json")


class PaymentFormatError(errors.InvalidInput):
    """An export format there is none of."""


def _flags(q: dict[str, Any]) -> list[str]:
    out = []
    if q.get("outlier"):
        out.append("outlier")
    if q.get("position_biased"):
        out.append("position-biased")
    if q.get("too_fast") is not None and q["too_fast"] > 0.5:
        out.append("too-fast")  # most judgments under 30 s (BASALT's floor)
    if q.get("gold") and q.get("gold_accuracy") is not None and q["gold_accuracy"] < 0.5:
        out.append("gold-failures")
    return out


def _watch_rule(db: Database, st: study_rows.StudyRow, annotator_id: int) -> str:
    """``met``, ``no rule``, or which votes were short of the study's watch rule (why no completion code)."""
    if not st.min_watch_s and not st.min_watch_share:
        return "no rule"
    with reader(db) as conn:
        return watch_record(conn, annotator_id, st) or "met"


def payment_records(db: Database, study: str) -> list[dict[str, Any]]:
    """The study's annotators (participants first seen first, then others who judged it), as JSON-ready dicts in
    :data:`PAYMENT_COLUMNS` order."""
    st_dict = get_study(db, study)  # NoStudy with a suggestion
    st = study_rows.find_study(db, study)
    quality = {q["name"]: q for q in annotator_quality(db, study)["annotators"]}
    spent: dict[str, float] = {}
    for r in judgment_rows(db, study, include_excluded=True):
        if r.judged_at and r.served_at:
            spent[r.annotator] = spent.get(r.annotator, 0.0) + (r.judged_at - r.served_at).total_seconds()
    participants = crowd_rows.participants_of_study(db, st.id)
    by_annotator = {p.annotator_id: p for p in participants}
    order = [q for q in quality.values() if q["id"] in by_annotator]
    order.sort(key=lambda q: by_annotator[q["id"]].id)
    order += [q for q in quality.values() if q["id"] not in by_annotator and q["judgments"]]
    out = []
    for q in order:
        p = by_annotator.get(q["id"])
        completed = p.completed_at if p is not None else None
        out.append({
            "participant_id": p.participant_id if p is not None else "", "annotator": q["name"],
            "judgments": q["judgments"], "counted_judgments": 0 if q["excluded"] else q["judgments"],
            "time_spent_s": round(spent.get(q["name"], 0.0), 3),
            "median_seconds_per_judgment": q["median_seconds"], "gold": q["gold"],
            "gold_accuracy": q["gold_accuracy"], "flags": _flags(q), "excluded": bool(q["excluded"]),
            "started_at": p.started_at.isoformat() if p is not None and p.started_at else None,
            "completed_at": completed.isoformat() if completed else None,
            "completion_code": st_dict["completion_code"] if completed else "",
            "watch_rule": _watch_rule(db, st, q["id"]),
        })
    return out


def export_annotators(db: Database, study: str, fmt: str = "csv") -> str:
    """:func:`payment_records` as CSV (with a header; flags joined by ``;``) or a JSON array."""
    if fmt not in PAYMENT_FORMATS:
        raise PaymentFormatError(f"unknown export format {fmt!r}; choose csv or json")
    records = payment_records(db, study)
    if fmt == "json":
        return json.dumps(records, indent=2, ensure_ascii=False) + "\n"
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=PAYMENT_COLUMNS, lineterminator="\n")
    w.writeheader()
    for rec in records:
        w.writerow({k: csv_cell(";".join(v) if k == "flags" else v) for k, v in rec.items()})
    return buf.getvalue()
