"""The de-blinded record of every judgment, for researchers: CSV (with a header) or JSON Lines."""
from __future__ import annotations

import csv
import io
import json
from typing import Optional

from .. import errors
from ..formats.escape import csv_cell
from ..store.db import Database
from ..store.judgments import JudgmentRow
from .leaderboards import judgment_rows

__all__ = ["EXPORT_COLUMNS", "EXPORT_FORMATS", "ExportError", "export_record", "export_judgments"]

EXPORT_COLUMNS = ["judgment_id", "assignment_id", "study", "task", "task_group", "agent_left", "agent_right",
                  "video_left_id", "video_right_id", "video_left_file", "video_right_file", "outcome", "winner",
                  "agent_a", "agent_b", "outcome_ab", "score_a", "left_level", "right_level", "left_watched_ms",
                  "right_watched_ms", "annotator", "annotator_excluded", "repeat_of_assignment", "served_at",
                  "judged_at", "criteria", "reason", "counted", "served_frames"]
EXPORT_FORMATS = ("csv", "jsonl")


class ExportError(errors.NotFound):
    """An export format there is none of."""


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
        # per-criterion answers as one JSON object ({} where the study asked none); counted: in the leaderboards
        "criteria": json.dumps(r.criteria or {}, ensure_ascii=False, sort_keys=True), "reason": r.reason or "",
        "counted": not r.annotator_excluded,
        # the length both videos were shown at when one was padded or trimmed to it (empty: each as stored)
        "served_frames": r.served_frames,
    }


def export_judgments(db: Database, fmt: str = "csv", study: Optional[str] = None, group: Optional[str] = None,
                     include_excluded: bool = True) -> str:
    """Every judgment, de-blinded, in judging order, as CSV (with a header) or JSON Lines.

    Excluded annotators' judgments are included (with ``annotator_excluded``) unless
    ``include_excluded=False``: an export is the raw record, the leaderboard is the filtered view.
    """
    if fmt not in EXPORT_FORMATS:
        raise ExportError(f"unknown export format {fmt!r}; choose csv or jsonl")
    records = [export_record(r) for r in judgment_rows(db, study, group, include_excluded)]
    if fmt == "jsonl":
        return "".join(json.dumps(rec, ensure_ascii=False) + "\n" for rec in records)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=EXPORT_COLUMNS, lineterminator="\n")
    w.writeheader()
    for rec in records:
        w.writerow({k: csv_cell(v) for k, v in rec.items()})
    return buf.getvalue()
