"""`evalapp import`: agents' videos from a file or a folder into the store and the database.

A folder laid out as ``<agent>/<task>/<file>`` (:mod:`evalapp.formats.import_layout`) is imported file by file
(:mod:`.import_files`); a folder holding MineStudio v2 attempts (``manifest.json``) attempt by attempt
(:mod:`.minestudio_import`), with its policy as the agent, its task, seed and outcome.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

from ..formats.import_layout import ImportFileError, depth, discover, is_v2
from ..formats.import_walk import passed_over
from ..formats.minestudio import PICKLE_SUFFIXES, pickle_refusal
from ..store.db import Database
from ..store.imports import task_ids
from .import_files import ImportReport, import_candidates, unknown_task
from .minestudio_import import import_attempts


def import_path(db: Database, video_dir: str | Path, path: str | Path, agent: Optional[str] = None,
                task_id: Optional[str] = None, transcode: bool = True, origin: str = "import",
                progress: Optional[Callable[[str], None]] = None) -> ImportReport:
    """Import one file or a folder; returns what was imported, skipped and rejected (with reasons)."""
    path = Path(path)
    if is_v2(path):
        return import_attempts(db, video_dir, path, agent, task_id, transcode=transcode, origin=origin, progress=progress)
    candidates, ignored = discover(path, agent, task_id)
    skipped = passed_over(path) if path.is_dir() else []
    known_tasks = task_ids(db)
    if path.is_file() and task_id not in known_tasks:
        raise ImportFileError(f"{path}: {unknown_task(task_id, known_tasks)}")
    if not candidates:
        raise ImportFileError(f"{path}: no .mp4, .webm or .mov files laid out as <agent>/<task>/<file>"
                           + (f" ({len(ignored)} other files ignored)" if ignored else "")
                           + "".join(f"; passed over {label}: {why}" for label, why in skipped))
    report = ImportReport(ignored=[f for f in ignored if Path(f).suffix.lower() not in PICKLE_SUFFIXES],
                          rejected=[(f, pickle_refusal(f)) for f in ignored if Path(f).suffix.lower() in PICKLE_SUFFIXES],
                          passed_over=skipped)
    import_candidates(db, video_dir, candidates, known_tasks, report, depth(agent, task_id), transcode, origin, progress)
    return report
