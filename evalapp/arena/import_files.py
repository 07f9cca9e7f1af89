"""Importing the candidate files of `evalapp import`, each on its own: a bad file is rejected by name with the
reason and the rest goes on. A file already imported for the same agent and task (same source SHA-256, or the same
stored file after re-encoding) is skipped, so an import can be re-run after fixing a problem; a skipped video gains
the actions it was imported without. Pickle files are refused by name, never loaded.

Exit rule (documented in docs/app-data.md): the import *fails* when at least one file was
rejected and none was imported or already present; otherwise it succeeds and the summary lists
what was rejected.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Optional

from ..formats.import_layout import Candidate
from ..formats.minestudio import Recording, read_v1_actions
from ..formats.trajectory import Trajectory, TrajectoryError
from ..media.normalise import check_header, output_frames
from ..media.probe import VideoError, probe
from ..media.videos import sha256_file, store_video
from ..names import name_problem
from ..store.db import Database
from ..store.imports import add_imported_video, video_from_source, video_with_file
from ..store.video_actions import add_missing_actions, frames_without_actions
from .trajectories import stored_actions
from ..suggest import did_you_mean

MAX_AGENT_NAME = 120


@dataclass
class ImportReport:
    imported: list[tuple[str, int, str]] = field(default_factory=list)  # (label, video id, action)
    skipped: list[tuple[str, int]] = field(default_factory=list)  # (label, existing video id)
    rejected: list[tuple[str, str]] = field(default_factory=list)  # (label, reason)
    ignored: list[str] = field(default_factory=list)  # files that are not videos
    passed_over: list[tuple[str, str]] = field(default_factory=list)  # (label, why): see import_walk

    @property
    def failed(self) -> bool:
        return bool(self.rejected) and not self.imported and not self.skipped

    def summary(self) -> str:
        lines = [f"imported {len(self.imported)}, skipped {len(self.skipped)} already present, "
                 f"rejected {len(self.rejected)}" + (f", ignored {len(self.ignored)} non-video files" if self.ignored else "")]
        lines[0] += f", passed over {len(self.passed_over)} other entries" if self.passed_over else ""
        lines += [f"  rejected {label}: {reason}" for label, reason in self.rejected]
        lines += [f"  ignored {label}: not a .mp4, .webm or .mov file" for label in self.ignored]
        lines += [f"  passed over {label}: {why}" for label, why in self.passed_over]
        return "\n".join(lines)


def _check_agent(name: str) -> Optional[str]:
    if not name or not name.strip():
        return "empty agent name"
    if len(name) > MAX_AGENT_NAME:
        return f"agent name longer than {MAX_AGENT_NAME} characters"
    problem = name_problem(name)
    return f"agent name {name[:60]!r} refused: {problem}" if problem else None


def import_candidates(db: Database, video_dir: str | Path, candidates: Iterable[Candidate], known_tasks: set[str],
                      report: ImportReport, depth: int = 3, transcode: bool = True, origin: str = "import",
                      progress: Optional[Callable[[str], None]] = None) -> None:
    """Check each candidate's agent and task, import it, and note the outcome in ``report``."""
    for c in candidates:
        layout = {3: "<agent>/<task>/<file>", 2: "<task>/<file> (with --agent)", 1: "<file> (with --agent and --task)"}
        reason = (f"not laid out as {layout[depth]}" if not c.agent and not c.task else None) or _check_agent(c.agent) or (None if c.task in known_tasks else unknown_task(c.task, known_tasks))
        if reason:
            report.rejected.append((c.label, reason))
            continue
        outcome = import_file(db, video_dir, c, transcode=transcode, origin=origin)
        kind, value = outcome
        if kind == "imported":
            report.imported.append((c.label, *value))
        elif kind == "skipped":
            report.skipped.append((c.label, value))
        else:
            report.rejected.append((c.label, value))
        if progress is not None:
            progress(_progress_line(c.label, kind, value))


def _progress_line(label: str, kind: str, value: object) -> str:
    if kind == "imported":
        return f"  {label}: {value[1]} as video {value[0]}"
    if kind == "skipped":
        return f"  {label}: already present (video {value})"
    return f"  {label}: REJECTED: {value}"


def unknown_task(task_id: Optional[str], known: Iterable[str]) -> str:
    return f"unknown task {task_id!r}{did_you_mean(task_id or '', known, n=3)}"


def import_file(db: Database, video_dir: str | Path, c: Candidate, transcode: bool = True,
                origin: str = "import") -> tuple[str, object]:
    """One file: ("imported", (video id, action)) | ("skipped", existing id) | ("rejected", reason)."""
    try:
        source_sha = sha256_file(c.file)
        trajectory = _trajectory(c)
    except OSError as e:
        return "rejected", f"cannot read: {e.strerror or e}"
    except TrajectoryError as e:
        return "rejected", str(e)
    actions_name = f"{c.label} ({c.recording.label} actions)" if c.recording else f"{c.label} actions"
    found = video_from_source(db, c.agent, c.task, source_sha)
    if found is not None:
        return _skip(db, found, trajectory, actions_name)
    try:
        check_header(c.file)  # the size and declared length limits, before anything is decoded
        info = probe(c.file)
        if trajectory is not None and (problem := trajectory.frames_problem(info.frames, actions_name)):
            return "rejected", problem
        if trajectory is not None and output_frames(info) != info.frames:  # resampled: no frame has its action
            return "rejected", (f"{actions_name}: one action per frame at {info.fps:g} fps, but videos are stored "
                                f"at 20 fps ({output_frames(info)} frames); record at 20 fps to import the actions")
        stored = store_video(c.file, video_dir, transcode=transcode, source_probe=info)  # limits, re-encode
    except VideoError as e:
        return "rejected", str(e)
    except OSError as e:
        return "rejected", f"cannot store: {e.strerror or e}"
    found = video_with_file(db, c.agent, c.task, stored.sha256)  # same content, other metadata
    if found is not None:
        return _skip(db, found, trajectory, actions_name)
    new, video_id = add_imported_video(db, stored.columns(), source_sha256=source_sha, agent=c.agent, task=c.task,
                                       name=c.label, origin=origin, episode=c.episode,
                                       outcome=_outcome(c.recording),
                                       actions=None if trajectory is None else stored_actions(trajectory))
    return ("imported", (video_id, stored.action)) if new else ("skipped", video_id)


def _trajectory(c: Candidate) -> Optional[Trajectory]:
    if c.recording is not None:
        return c.recording.trajectory
    if c.actions_file is not None:
        return read_v1_actions(c.actions_file, str(Path(c.label).with_name(c.actions_file.name)))
    return None


def _skip(db: Database, video_id: int, trajectory: Optional[Trajectory], actions_name: str) -> tuple[str, object]:
    """An already stored video is kept as it is; it gains the actions it was imported without, if they fit."""
    frames = None if trajectory is None else frames_without_actions(db, video_id)
    if frames is None:  # nothing to add, or actions it has already (those are kept)
        return "skipped", video_id
    problem = trajectory.frames_problem(frames, actions_name)
    if problem is None:
        add_missing_actions(db, video_id, stored_actions(trajectory))
        return "skipped", video_id
    return "rejected", problem


def _outcome(r: Optional[Recording]) -> dict:
    """A v2 attempt's seed and programmatic outcome for its video row."""
    return {} if r is None else {"seed": r.seed, "level": r.level, "success": r.success}
