"""`evalapp import`: agents' videos from a file or a folder into the store and the database.

Layout of a folder: ``<agent>/<task>/<file>.mp4|webm|mov`` (MineStudio's ``episode_<n>.mp4``
names give the episode number). ``--agent``/``--task`` may stand for the missing levels when the
folder is an agent's folder or a task folder. Each file is handled on its own: a bad file is
rejected by name with the reason and the rest goes on. A file already imported for the same
agent and task (same source SHA-256, or the same stored file after re-encoding) is skipped, so an
import can be re-run after fixing a problem.

MineStudio recordings (:mod:`evalapp.store.minestudio`): a v1 ``episode_<i>.mp4`` brings the actions of the
``episode_<i>_action.json`` beside it; a folder holding v2 attempts (``manifest.json``) is imported attempt by
attempt (:mod:`evalapp.store.minestudio_import`) with its policy as the agent, its task, seed and outcome. Pickle
files are refused by name, never loaded.

Exit rule (documented in docs/app-data.md): the import *fails* when at least one file was
rejected and none was imported or already present; otherwise it succeeds and the summary lists
what was rejected.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Optional

from sqlalchemy import select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import InstrumentedAttribute

from ..errors import InvalidInput
from ..names import name_problem
from ..suggest import did_you_mean
from .catalog import get_or_create_agent
from .db import Database
from .import_walk import entry_problem, passed_over
from .minestudio import PICKLE_SUFFIXES, Recording, pickle_refusal, read_v1_actions
from .models import Agent, Task, Video
from .normalise import check_header, output_frames
from .trajectory import Trajectory, TrajectoryError
from .video_actions import add_missing_actions, put_actions
from .videos import VideoError, probe, sha256_file, store_video

IMPORTABLE = {".mp4", ".webm", ".mov"}
EPISODE = re.compile(r"(?:^|[_\-])episode[_\-]?(\d+)$", re.IGNORECASE)
MAX_AGENT_NAME = 120


class ImportFileError(InvalidInput):
    """The import as a whole cannot start (bad path, missing --agent/--task, unknown task for one file)."""


@dataclass(frozen=True)
class Candidate:
    """One file to import, with the agent and task it belongs to."""

    file: Path
    agent: str
    task: str
    label: str  # how the file is named in messages: relative to the imported folder
    episode: Optional[int] = None
    actions_file: Optional[Path] = None  # MineStudio v1: episode_<i>_action.json beside the video
    recording: Optional[Recording] = None  # MineStudio v2: the attempt, read and checked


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


def parse_episode(stem: str) -> Optional[int]:
    """``episode_12`` -> 12 (MineStudio's RecordCallback names); None for other names."""
    m = EPISODE.search(stem)
    return int(m.group(1)) if m else None


def _check_agent(name: str) -> Optional[str]:
    if not name or not name.strip():
        return "empty agent name"
    if len(name) > MAX_AGENT_NAME:
        return f"agent name longer than {MAX_AGENT_NAME} characters"
    problem = name_problem(name)
    return f"agent name {name[:60]!r} refused: {problem}" if problem else None


def _depth(agent: Optional[str], task_id: Optional[str]) -> int:
    return 1 if (agent and task_id) else 2 if agent else 3


def discover(path: Path, agent: Optional[str] = None, task_id: Optional[str] = None
             ) -> tuple[list[Candidate], list[str]]:
    """The candidate files under ``path`` and the files ignored (not .mp4/.webm/.mov)."""
    if not path.exists():
        problem = entry_problem(path, path.parent) if path.is_symlink() else None
        raise ImportFileError(f"{path}: {problem or 'no such file or folder'}")
    if not path.is_file() and not path.is_dir():
        raise ImportFileError(f"{path}: {entry_problem(path, path.parent)}")
    if path.is_file():
        if not agent or not task_id:
            raise ImportFileError(f"{path}: importing one file needs --agent and --task")
        if path.suffix.lower() not in IMPORTABLE:
            raise ImportFileError(f"{path}: not a .mp4, .webm or .mov file")
        return [Candidate(path, agent, task_id, path.name, parse_episode(path.stem))], []
    # levels below the folder: <agent>/<task>/<file>; an agent's folder with --agent; a task folder with both
    depth = _depth(agent, task_id)
    candidates, ignored = [], []
    files = sorted(p for p in path.rglob("*") if p.is_file())
    actions_files = {f for f in files if f.name.endswith("_action.json") and f.with_name(f.name[:-12] + ".mp4") in files}
    for f in files:
        rel = f.relative_to(path)
        if any(part.startswith(".") for part in rel.parts) or f in actions_files:
            continue  # hidden files and folders (.DS_Store, the store's own .tmp); actions go with their video
        if f.suffix.lower() not in IMPORTABLE:
            ignored.append(str(rel))
            continue
        parts = rel.parts
        if len(parts) != depth:  # kept as a candidate without agent/task: rejected with the layout reason
            candidates.append(Candidate(f, "", "", str(rel), None))
            continue
        folder_agent = parts[0] if depth == 3 else None
        folder_task = parts[-2] if depth >= 2 else None
        acts = f.with_name(f.stem + "_action.json")
        candidates.append(Candidate(f, agent or folder_agent, task_id or folder_task, str(rel), parse_episode(f.stem),
                                    acts if acts in actions_files else None))
    return candidates, ignored


def import_path(db: Database, video_dir: str | Path, path: str | Path, agent: Optional[str] = None,
                task_id: Optional[str] = None, transcode: bool = True, origin: str = "import",
                progress: Optional[Callable[[str], None]] = None) -> ImportReport:
    """Import one file or a folder; returns what was imported, skipped and rejected (with reasons)."""
    path = Path(path)
    from .minestudio_import import import_attempts, is_v2  # it builds on this module's candidates

    if is_v2(path):
        return import_attempts(db, video_dir, path, agent, task_id, transcode=transcode, origin=origin, progress=progress)
    candidates, ignored = discover(path, agent, task_id)
    skipped = passed_over(path) if path.is_dir() else []
    with db.session() as s:
        known_tasks = set(s.scalars(select(Task.id)))
    if path.is_file() and task_id not in known_tasks:
        raise ImportFileError(f"{path}: {_unknown_task(task_id, known_tasks)}")
    if not candidates:
        raise ImportFileError(f"{path}: no .mp4, .webm or .mov files laid out as <agent>/<task>/<file>"
                           + (f" ({len(ignored)} other files ignored)" if ignored else "")
                           + "".join(f"; passed over {label}: {why}" for label, why in skipped))
    report = ImportReport(ignored=[f for f in ignored if Path(f).suffix.lower() not in PICKLE_SUFFIXES],
                          rejected=[(f, pickle_refusal(f)) for f in ignored if Path(f).suffix.lower() in PICKLE_SUFFIXES],
                          passed_over=skipped)
    import_candidates(db, video_dir, candidates, known_tasks, report, _depth(agent, task_id), transcode, origin, progress)
    return report


def import_candidates(db: Database, video_dir: str | Path, candidates: Iterable[Candidate], known_tasks: set[str],
                      report: ImportReport, depth: int = 3, transcode: bool = True, origin: str = "import",
                      progress: Optional[Callable[[str], None]] = None) -> None:
    """Check each candidate's agent and task, import it, and note the outcome in ``report``."""
    for c in candidates:
        layout = {3: "<agent>/<task>/<file>", 2: "<task>/<file> (with --agent)", 1: "<file> (with --agent and --task)"}
        reason = (f"not laid out as {layout[depth]}" if not c.agent and not c.task else None) or _check_agent(c.agent) or (None if c.task in known_tasks else _unknown_task(c.task, known_tasks))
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


def _unknown_task(task_id: Optional[str], known: Iterable[str]) -> str:
    return f"unknown task {task_id!r}{did_you_mean(task_id or '', known, n=3)}"


def _existing(db: Database, agent: str, task: str, column: InstrumentedAttribute, value: str) -> Optional[int]:
    with db.session() as s:
        return s.scalar(select(Video.id).join(Agent, Video.agent_id == Agent.id)
                        .where(Agent.name == agent, Video.task_id == task, column == value))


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
    found = _existing(db, c.agent, c.task, Video.source_sha256, source_sha)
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
    found = _existing(db, c.agent, c.task, Video.sha256, stored.sha256)  # same content, other metadata
    if found is not None:
        return _skip(db, found, trajectory, actions_name)
    try:
        with db.write() as s:
            agent = get_or_create_agent(s, c.agent, "imported")
            video = Video(**stored.columns(), source_sha256=source_sha, agent_id=agent.id, task_id=c.task,
                          original_name=c.label[:500], origin=origin, episode=c.episode, **_outcome(c.recording))
            s.add(video)
            s.flush()
            video_id = video.id
            if trajectory is not None:
                put_actions(s, video_id, trajectory)
    except IntegrityError:  # the same video stored by a concurrent import a moment ago
        found = _existing(db, c.agent, c.task, Video.sha256, stored.sha256)
        if found is None:
            raise
        return "skipped", found
    return "imported", (video_id, stored.action)


def _trajectory(c: Candidate) -> Optional[Trajectory]:
    if c.recording is not None:
        return c.recording.trajectory
    if c.actions_file is not None:
        return read_v1_actions(c.actions_file, str(Path(c.label).with_name(c.actions_file.name)))
    return None


def _skip(db: Database, video_id: int, trajectory: Optional[Trajectory], actions_name: str) -> tuple[str, object]:
    """An already stored video is kept as it is; it gains the actions it was imported without, if they fit."""
    problem = None if trajectory is None else add_missing_actions(db, video_id, trajectory, actions_name)
    return ("rejected", problem) if problem else ("skipped", video_id)


def _outcome(r: Optional[Recording]) -> dict:
    """A v2 attempt's seed and programmatic outcome for its video row."""
    return {} if r is None else {"seed": r.seed, "level": r.level, "success": r.success}
