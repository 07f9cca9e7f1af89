"""Rows of ``video_actions``: the actions behind a video, written with its video row, read for exports and tests.

The store knows the rows, not the file formats: what it writes are plain values (:class:`ActionsValues`, made from a
trajectory by :func:`evalapp.arena.trajectories.stored_actions`), what it reads back is an :class:`ActionsRow`
(``Trajectory(*row)`` is the trajectory; :func:`evalapp.arena.trajectories.trajectory_of` reads one).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Optional

from sqlalchemy import select
from sqlalchemy.orm import Session

from .db import Database
from .models import Agent, Task, Video, VideoActions


class ActionsValues(NamedTuple):
    """What a ``video_actions`` row stores, as plain values (the caller makes them from its trajectory:
    :func:`evalapp.arena.trajectories.stored_actions`)."""

    source: str
    steps: int
    reset_frame: bool
    actions: tuple[dict, ...]
    sha256: str
    rewards: Optional[list[list]]
    total_reward: Optional[float]


class ActionsRow(NamedTuple):
    """A ``video_actions`` row as read back, in the order of ``Trajectory``'s fields."""

    actions: tuple[dict, ...]
    source: str
    reset_frame: bool
    rewards: Optional[tuple[tuple[int, float], ...]]
    total_reward: Optional[float]


def put_actions(s: Session, video_id: int, v: ActionsValues) -> None:
    """Store (or replace) the actions of video ``video_id``; call inside ``db.write()`` with the video's row."""
    row = s.get(VideoActions, video_id)
    if row is None:
        row = VideoActions(video_id=video_id)
        s.add(row)
    row.source, row.steps, row.reset_frame = v.source, v.steps, v.reset_frame
    row.actions, row.actions_sha256 = [dict(a) for a in v.actions], v.sha256
    row.rewards, row.total_reward = v.rewards, v.total_reward


def frames_without_actions(db: Database, video_id: int) -> Optional[int]:
    """The frame count of stored video ``video_id`` (what actions given to it must fit), or None when it has its
    actions already."""
    with db.session() as s:
        if s.get(VideoActions, video_id) is not None:
            return None
        return s.get(Video, video_id).frames


def add_missing_actions(db: Database, video_id: int, v: ActionsValues) -> bool:
    """Give an already stored video the actions it lacks (a file imported before its actions were read); actions
    already there are kept. Returns whether these were added. The caller checks first that they fit the video's
    frames (:func:`frames_without_actions`)."""
    with db.write() as s:
        if s.get(VideoActions, video_id) is not None:
            return False
        put_actions(s, video_id, v)
        return True


def actions_of(db: Database, video_id: int) -> Optional[ActionsRow]:
    with db.session() as s:
        row = s.get(VideoActions, video_id)
        return None if row is None else _row(row)


def _row(row: VideoActions) -> ActionsRow:
    rewards = None if row.rewards is None else tuple((int(t), float(r)) for t, r in row.rewards)
    return ActionsRow(tuple(row.actions), row.source, bool(row.reset_frame), rewards, row.total_reward)


@dataclass(frozen=True)
class ActedVideo:
    """A stored video with what an export needs to describe it."""

    video_id: int
    path: str
    sha256: str
    agent: str
    agent_kind: str
    task: str
    task_title: str
    seed: Optional[int]
    episode: Optional[int]
    level: Optional[int]
    success: Optional[bool]
    frames: int
    duration_s: float
    actions: Optional[ActionsRow]  # None: no actions were kept


def rollout_videos(db: Database, agent: Optional[str] = None, task: Optional[str] = None) -> list[ActedVideo]:
    """Rollout videos (origin "rollout"), with their actions where kept, by task, agent, seed and episode."""
    q = (select(Video, Agent.name, Agent.kind, Task.title, VideoActions)
         .join(Agent, Video.agent_id == Agent.id).join(Task, Video.task_id == Task.id)
         .outerjoin(VideoActions, VideoActions.video_id == Video.id)
         .where(Video.origin == "rollout")
         .order_by(Video.task_id, Agent.name, Video.seed, Video.episode, Video.id))
    if agent is not None:
        q = q.where(Agent.name == agent)
    if task is not None:
        q = q.where(Video.task_id == task)
    with db.session() as s:
        return [ActedVideo(v.id, v.path, v.sha256, name, kind, v.task_id, title, v.seed, v.episode, v.level,
                           v.success, v.frames, v.duration_s, None if row is None else _row(row))
                for v, name, kind, title, row in s.execute(q)]
