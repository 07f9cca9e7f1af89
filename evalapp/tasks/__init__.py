"""The SkillForge task registry: tasks are data (``skillforge.json``), loaded into frozen dataclasses.

Why a loader with its own validation: researchers add tasks of their own from a file
(``evalapp init --tasks FILE``), and a typo there must come back as a message that names the
file, the task and the field, not as a KeyError deep in the judging page. Unknown task ids get a
"did you mean" (:mod:`evalapp.suggest`), as lm-evaluation-harness does for task names.
"""
from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Optional, Sequence

from ..errors import InvalidInput, NotFound
from ..suggest import close_matches, did_you_mean

REGISTRY_FILE = Path(__file__).with_name("skillforge.json")
GROUPS = ("collect", "explore", "craft", "tool", "survive", "build")
ID_PATTERN = re.compile(r"^[a-z][a-z0-9_]{1,79}$")
_REQUIRED_TEXT = ("title", "description")
_OPTIONAL_TEXT = ("precondition", "skill_assessed", "notes")
_KNOWN_FIELDS = {"id", "group", "rubric", *_REQUIRED_TEXT, *_OPTIONAL_TEXT}


class TaskFileError(InvalidInput):
    """A task file that cannot be used; the message names the file, the task and the field."""

    def __init__(self, file: str | Path, message: str, task: Optional[str] = None, field: Optional[str] = None):
        self.file, self.task, self.field = str(file), task, field
        where = str(file)
        if task is not None:
            where += f": task {task!r}"
        if field is not None:
            where += f": field {field!r}"
        super().__init__(f"{where}: {message}")


class UnknownTaskError(NotFound):
    """An id that is not in the registry; the message carries the "did you mean" (``suggestions``: up to 3)."""

    def __init__(self, task_id: str, known: Iterable[str]):
        known = list(known)
        self.task_id = task_id
        self.suggestions = close_matches(task_id, known, n=3)
        super().__init__(f"unknown task {task_id!r}{did_you_mean(task_id, known, n=3)}")


@dataclass(frozen=True)
class TaskSpec:
    """One task as the judging page shows it. ``rubric`` is the evaluation ladder, worst to best."""

    id: str  # slug of the paper's name, e.g. "build_snow_golems"
    group: str  # collect | explore | craft | tool | survive | build
    title: str
    description: str  # what the annotator reads as the instruction
    rubric: tuple[str, ...]  # ladder worst -> best; a marked level is an index into it
    precondition: str = ""  # how the world is set up (spawn biome, inventory, mobs)
    skill_assessed: str = ""
    notes: str = ""  # where the data departs from the paper, and why
    source: str = "skillforge"  # the registry file it came from (file name)


def _text(file: str | Path, raw: dict, tid: str, field: str, required: bool) -> str:
    if field not in raw:
        if required:
            raise TaskFileError(file, "is missing", tid, field)
        return ""
    value = raw[field]
    if not isinstance(value, str) or (required and not value.strip()):
        raise TaskFileError(file, f"must be a non-empty string, got {value!r}", tid, field)
    return value.strip()


def parse_task(file: str | Path, raw: object, index: int, groups: Sequence[str] = GROUPS) -> TaskSpec:
    """Validate one task entry of ``file`` (``index`` names it when it has no usable id)."""
    if not isinstance(raw, dict):
        raise TaskFileError(file, f"task #{index} must be an object, got {type(raw).__name__}")
    tid = raw.get("id")
    if not isinstance(tid, str) or not ID_PATTERN.match(tid):
        raise TaskFileError(file, f"must be a slug like 'collect_wood' (lowercase, digits, _), got {tid!r}",
                            f"#{index}", "id")
    unknown = set(raw) - _KNOWN_FIELDS
    if unknown:
        field = sorted(unknown)[0]
        raise TaskFileError(file, f"unknown field{did_you_mean(field, sorted(_KNOWN_FIELDS))}", tid, field)
    group = raw.get("group")
    if group not in groups:
        raise TaskFileError(file, f"must be one of {', '.join(groups)}, got {group!r}{did_you_mean(group, groups)}",
                            tid, "group")
    rubric = raw.get("rubric")
    if "rubric" not in raw:
        raise TaskFileError(file, "is missing", tid, "rubric")
    if not isinstance(rubric, list) or len(rubric) < 2:
        raise TaskFileError(file, "must be a list of at least 2 levels, worst to best", tid, "rubric")
    for i, level in enumerate(rubric):
        if not isinstance(level, str) or not level.strip():
            raise TaskFileError(file, f"level {i} must be a non-empty string, got {level!r}", tid, "rubric")
    return TaskSpec(
        id=tid, group=group, rubric=tuple(s.strip() for s in rubric),
        title=_text(file, raw, tid, "title", True), description=_text(file, raw, tid, "description", True),
        precondition=_text(file, raw, tid, "precondition", False),
        skill_assessed=_text(file, raw, tid, "skill_assessed", False),
        notes=_text(file, raw, tid, "notes", False), source=Path(file).name,
    )


def load_task_file(path: str | Path) -> list[TaskSpec]:
    """Read and validate one registry file: ``{"tasks": [...]}`` (optionally ``"groups"``) or a bare list."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise TaskFileError(path, "no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise TaskFileError(path, f"cannot be read: {e}") from None
    except json.JSONDecodeError as e:
        raise TaskFileError(path, f"is not valid JSON: {e.msg} at line {e.lineno} column {e.colno}") from None
    groups: Sequence[str] = GROUPS
    if isinstance(data, dict):
        if "groups" in data:
            groups = data["groups"]
            if not isinstance(groups, list) or not all(isinstance(g, str) and g for g in groups):
                raise TaskFileError(path, "'groups' must be a list of names")
        if "tasks" not in data:
            raise TaskFileError(path, "has no 'tasks' list")
        data = data["tasks"]
    if not isinstance(data, list) or not data:
        raise TaskFileError(path, "'tasks' must be a non-empty list")
    tasks, seen = [], set()
    for i, raw in enumerate(data):
        spec = parse_task(path, raw, i, groups)
        if spec.id in seen:
            raise TaskFileError(path, "appears twice", spec.id, "id")
        seen.add(spec.id)
        tasks.append(spec)
    return tasks


def load_tasks(extra_files: Iterable[str | Path] = ()) -> dict[str, TaskSpec]:
    """The SkillForge registry plus researchers' files, by id, in file order.

    A researcher's task may not silently replace a SkillForge task (or one from an earlier
    file): that is an error naming both files.
    """
    tasks: dict[str, TaskSpec] = {t.id: t for t in load_task_file(REGISTRY_FILE)}
    origin = {tid: str(REGISTRY_FILE) for tid in tasks}
    for f in extra_files:
        for t in load_task_file(f):
            if t.id in tasks:
                raise TaskFileError(f, f"is already defined in {origin[t.id]}", t.id, "id")
            tasks[t.id] = t
            origin[t.id] = str(f)
    return tasks


def get_task(task_id: str, tasks: Optional[dict[str, TaskSpec]] = None) -> TaskSpec:
    """One task by id; raises :class:`UnknownTaskError` (with "did you mean") when unknown."""
    tasks = load_tasks() if tasks is None else tasks
    try:
        return tasks[task_id]
    except KeyError:
        raise UnknownTaskError(task_id, tasks) from None


def suggest(task_id: str, known: Iterable[str]) -> list[str]:
    """Up to 3 close matches of an unknown id: :func:`evalapp.suggest.close_matches` under the registry's name."""
    return close_matches(task_id, known, n=3)
