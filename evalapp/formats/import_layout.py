"""What an import path holds: the video files to import, each with the agent and task its place names.

Layout of a folder: ``<agent>/<task>/<file>.mp4|webm|mov`` (MineStudio's ``episode_<n>.mp4`` names give the
episode number). ``--agent``/``--task`` may stand for the missing levels when the folder is an agent's folder or a
task folder. A MineStudio v1 ``episode_<i>.mp4`` brings the ``episode_<i>_action.json`` beside it; a folder holding
v2 attempts (``manifest.json`` claiming the format, :func:`is_v2`) is read attempt by attempt instead. Files only:
which agents and tasks exist is the caller's to check.
"""
from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..errors import InvalidInput
from .import_walk import entry_problem
from .minestudio import Recording, find_manifests

IMPORTABLE = {".mp4", ".webm", ".mov"}
EPISODE = re.compile(r"(?:^|[_\-])episode[_\-]?(\d+)$", re.IGNORECASE)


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


def parse_episode(stem: str) -> Optional[int]:
    """``episode_12`` -> 12 (MineStudio's RecordCallback names); None for other names."""
    m = EPISODE.search(stem)
    return int(m.group(1)) if m else None


def depth(agent: Optional[str], task_id: Optional[str]) -> int:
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
    levels = depth(agent, task_id)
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
        if len(parts) != levels:  # kept as a candidate without agent/task: rejected with the layout reason
            candidates.append(Candidate(f, "", "", str(rel), None))
            continue
        folder_agent = parts[0] if levels == 3 else None
        folder_task = parts[-2] if levels >= 2 else None
        acts = f.with_name(f.stem + "_action.json")
        candidates.append(Candidate(f, agent or folder_agent, task_id or folder_task, str(rel), parse_episode(f.stem),
                                    acts if acts in actions_files else None))
    return candidates, ignored


def claims_format(manifest: Path) -> bool:
    """Whether a ``manifest.json`` says it is a MineStudio artifact (an unrelated one is left to the video import)."""
    try:
        head = json.loads(manifest.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return True  # unreadable: reported by read_attempt, with the reason
    return isinstance(head, dict) and ("format" in head or "schema_version" in head)


def is_v2(path: Path) -> bool:
    """Whether ``path`` holds MineStudio v2 attempts (a ``manifest.json`` that claims the format)."""
    return any(claims_format(m) for m in find_manifests(path))
