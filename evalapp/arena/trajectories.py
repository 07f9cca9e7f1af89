"""A stored video's actions as a :class:`~evalapp.formats.trajectory.Trajectory` (the store keeps the rows)."""
from __future__ import annotations

from typing import Optional

from ..formats.trajectory import Trajectory
from ..store.db import Database
from ..store.video_actions import actions_of


def trajectory_of(db: Database, video_id: int) -> Optional[Trajectory]:
    """The actions behind video ``video_id``, or None when none were kept."""
    row = actions_of(db, video_id)
    return None if row is None else Trajectory(*row)
