"""The rows an import reads and writes: the instance's tasks, a video already stored for an agent and task, and
an imported video's row (with its actions, in the same transaction).

The file itself is :mod:`evalapp.media.videos`'s (``columns``: what ``StoredVideo.columns()`` says of it); the
import's checks are :mod:`evalapp.arena.import_files`'.
"""
from __future__ import annotations

from typing import Optional

from sqlalchemy import select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import InstrumentedAttribute

from .catalog import get_or_create_agent
from .db import Database
from .models import Agent, Task, Video
from .video_actions import ActionsValues, put_actions


def task_ids(db: Database) -> set[str]:
    with db.session() as s:
        return set(s.scalars(select(Task.id)))


def _existing(db: Database, agent: str, task: str, column: InstrumentedAttribute, value: str) -> Optional[int]:
    with db.session() as s:
        return s.scalar(select(Video.id).join(Agent, Video.agent_id == Agent.id)
                        .where(Agent.name == agent, Video.task_id == task, column == value))


def video_from_source(db: Database, agent: str, task: str, source_sha256: str) -> Optional[int]:
    """The video of this agent and task imported from a file with these bytes, if any."""
    return _existing(db, agent, task, Video.source_sha256, source_sha256)


def video_with_file(db: Database, agent: str, task: str, sha256: str) -> Optional[int]:
    """The video of this agent and task whose stored file has these bytes, if any."""
    return _existing(db, agent, task, Video.sha256, sha256)


def add_imported_video(db: Database, columns: dict, *, source_sha256: str, agent: str, task: str, name: str,
                       origin: str, episode: Optional[int], outcome: dict,
                       actions: Optional[ActionsValues]) -> tuple[bool, int]:
    """Insert the row of an imported video (its agent made if new) and its actions: (True, its id); or (False,
    the id of the same video stored by a concurrent import a moment ago)."""
    try:
        with db.write() as s:
            row = get_or_create_agent(s, agent, "imported")
            video = Video(**columns, source_sha256=source_sha256, agent_id=row.id, task_id=task,
                          original_name=name[:500], origin=origin, episode=episode, **outcome)
            s.add(video)
            s.flush()
            video_id = video.id
            if actions is not None:
                put_actions(s, video_id, actions)
    except IntegrityError:
        found = video_with_file(db, agent, task, columns["sha256"])
        if found is None:
            raise
        return False, found
    return True, video_id
