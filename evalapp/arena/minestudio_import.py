"""`evalapp import` of MineStudio v2 attempts: each ``manifest.json`` under the path is one video to import.

The attempt is read and every hash checked first (:func:`evalapp.formats.minestudio.read_attempt`); only then is
its video stored, with the actions, the policy as the agent (``--agent`` overrides), the task (``--task``
overrides), the seed and the outcome (success; our own exports also carry the rubric level and episode). An
attempt that fails a check is rejected by name, with the file and the problem, and nothing of it is stored.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

from ..formats.import_layout import Candidate, ImportFileError, claims_format
from ..formats.minestudio import FORMAT, find_manifests, read_attempt
from ..formats.trajectory import TrajectoryError
from ..store.db import Database
from ..store.imports import task_ids
from ..suggest import did_you_mean
from .import_files import ImportReport, import_candidates


def import_attempts(db: Database, video_dir: str | Path, path: Path, agent: Optional[str] = None,
                    task_id: Optional[str] = None, transcode: bool = True, origin: str = "import",
                    progress: Optional[Callable[[str], None]] = None) -> ImportReport:
    root = path.parent if path.is_file() else path
    manifests = [m for m in find_manifests(path) if claims_format(m)]
    known_tasks = task_ids(db)
    report = ImportReport()
    candidates = []
    for m in manifests:
        try:
            rec = read_attempt(m, root)
        except TrajectoryError as e:
            label = str(m.parent.relative_to(root)) if m.parent != root else m.parent.name
            report.rejected.append((label, str(e)))
            if progress is not None:
                progress(f"  {label}: REJECTED: {e}")
            continue
        who, what = agent or rec.agent, task_id or rec.task
        if not who:
            report.rejected.append((rec.label, f"{rec.label}/manifest.json names no policy id: pass --agent"))
            continue
        if not what:
            report.rejected.append((rec.label, f"{rec.label}/manifest.json names no task id: pass --task"))
            continue
        if what not in known_tasks:
            report.rejected.append((rec.label, f"{rec.label}/manifest.json: task {what!r} is not one of this instance's"
                                    f"{did_you_mean(what, known_tasks, n=3)} (--task names the task to file it under)"))
            continue
        video_label = str(rec.video.relative_to(root)) if rec.video.is_relative_to(root) else rec.video.name
        candidates.append(Candidate(rec.video, who, what, video_label, rec.episode, recording=rec))
    if not candidates and not report.rejected:
        raise ImportFileError(f"{path}: no {FORMAT} attempts found")
    import_candidates(db, video_dir, candidates, known_tasks, report, transcode=transcode, origin=origin,
                      progress=progress)
    return report
