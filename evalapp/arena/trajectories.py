"""A video's actions between the file format and the store: a :class:`~evalapp.formats.trajectory.Trajectory` as the
values a ``video_actions`` row keeps, and a stored row as a trajectory again (the store keeps rows, not formats)."""
from __future__ import annotations

from typing import Optional

from ..formats.trajectory import Trajectory
from ..store.db import Database
from ..store.video_actions import ActionsValues, actions_of


def trajectory_of(db: Database, video_id: int) -> Optional[Trajectory]:
    """The actions behind video ``video_id``, or None when none were kept."""
    row = actions_of(db, video_id)
    return None if row is None else Trajectory(*row)


def stored_actions(t: Trajectory) -> ActionsValues:
    """What the store writes of trajectory ``t``."""
    return ActionsValues(t.source, t.steps, t.reset_frame, tuple(t.actions), t.sha256, t.reward_list(),
                         t.total_reward)
