"""`evalapp init`: bring a database to the newest schema, mirror the task registry into it and
make sure the default study exists. Running it again changes nothing that is already right.

Why tasks are mirrored into the database: videos, assignments and judgments reference task ids
with foreign keys, and exports must keep a task's title even if a registry file later drops it
(tasks are upserted, never deleted).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

from sqlalchemy import select

from ..tasks import TaskSpec, load_tasks
from . import schema
from .db import Database
from .models import Task
from .studies import DEFAULT_STUDY, create_default_study


@dataclass
class InitReport:
    revision: str
    tasks_added: list[str] = field(default_factory=list)
    tasks_updated: list[str] = field(default_factory=list)
    tasks_total: int = 0
    study_created: bool = False

    def summary(self) -> str:
        parts = [f"database at revision {self.revision}",
                 f"{self.tasks_total} tasks ({len(self.tasks_added)} added, {len(self.tasks_updated)} updated)"]
        parts.append(f"study {DEFAULT_STUDY!r} " + ("created" if self.study_created else "present"))
        return "; ".join(parts)


def _task_values(t: TaskSpec) -> dict:
    return {"group": t.group, "title": t.title, "description": t.description, "precondition": t.precondition,
            "skill_assessed": t.skill_assessed, "rubric": list(t.rubric), "source": t.source}


def sync_tasks(db: Database, tasks: Iterable[TaskSpec]) -> tuple[list[str], list[str]]:
    """Upsert registry tasks into the ``task`` table; returns (added ids, updated ids)."""
    added, updated = [], []
    with db.write() as s:
        existing = {t.id: t for t in s.scalars(select(Task))}
        for spec in tasks:
            values = _task_values(spec)
            row = existing.get(spec.id)
            if row is None:
                s.add(Task(id=spec.id, **values))
                added.append(spec.id)
            elif any(getattr(row, k) != v for k, v in values.items()):
                for k, v in values.items():
                    setattr(row, k, v)
                updated.append(spec.id)
    return added, updated


def init_db(db: Database, task_files: Iterable[str | Path] = ()) -> InitReport:
    """Upgrade to head, load the SkillForge tasks (+ ``task_files``), create the default study.

    The task files are validated before anything is written, so a bad file leaves the database
    as it was (raises :class:`evalapp.tasks.TaskFileError`).
    """
    tasks = load_tasks(task_files)
    schema.upgrade(db)
    added, updated = sync_tasks(db, tasks.values())
    _, created = create_default_study(db)
    return InitReport(revision=schema.current_revision(db) or "", tasks_added=added, tasks_updated=updated,
                      tasks_total=len(tasks), study_created=created)
