"""The admin listing of stored videos (``evalapp videos list`` and ``/admin/videos``): each video with its world
seed, episode and programmatic outcome, filtered by agent and task, a page at a time on the web.

Why one function for both: the page and the command show the same rows (``store.catalog.video_row``) and refuse
the same unknown agent or task (404, with a "did you mean"), so a filter that finds nothing means "no videos",
never "a typo".
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from ..errors import NotFound
from ..store.catalog import agent_names, count_videos, list_videos, task_ids
from ..store.db import Database
from ..suggest import did_you_mean

__all__ = ["PAGE_SIZE", "VideoPage", "UnknownFilter", "video_listing"]

PAGE_SIZE = 100  # rows a page of /admin/videos shows by default (config VIDEOS_PER_PAGE); the CLI lists all


class UnknownFilter(NotFound):
    """An agent or task filter that names nothing stored."""


@dataclass(frozen=True)
class VideoPage:
    """One page of the listing: ``rows`` (``video_row`` dicts), the number of matching videos in all, the 1-based
    page and the number of pages (at least 1, so an empty listing is page 1 of 1)."""

    rows: list[dict]
    total: int
    page: int
    pages: int
    agent: Optional[str]
    task: Optional[str]


def _check(db: Database, agent: Optional[str], task: Optional[str]) -> None:
    if agent is not None:
        names = agent_names(db)
        if agent not in names:
            raise UnknownFilter(f"unknown agent {agent[:120]!r}{did_you_mean(agent, names)}")
    if task is not None:
        tasks = task_ids(db)
        if task not in tasks:
            raise UnknownFilter(f"unknown task {task[:120]!r}{did_you_mean(task, tasks)}")


def video_listing(db: Database, agent: Optional[str] = None, task: Optional[str] = None, page: Optional[int] = None,
                  page_size: int = PAGE_SIZE) -> VideoPage:
    """The videos of ``agent`` on ``task`` (None: any), by agent, task and id; page ``page`` (1-based) of
    ``page_size`` rows, or every row when ``page`` is None. A page past the last one is empty, not an error."""
    _check(db, agent, task)
    total = count_videos(db, agent, task)
    if page is None:
        return VideoPage(list_videos(db, agent, task), total, 1, 1, agent, task)
    page_size = max(1, page_size)
    pages = max(1, -(-total // page_size))
    rows = list_videos(db, agent, task, limit=page_size, offset=(page - 1) * page_size) if page <= pages else []
    return VideoPage(rows, total, page, pages, agent, task)

