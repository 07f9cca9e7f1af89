"""The admin home page's overview: agents, tasks with their video counts, studies, and the table totals."""
from __future__ import annotations

from typing import Any

from ..store.catalog import catalog_counts
from ..store.judging import reader, video_stamp
from ..store.db import Database
from ..store.studies import all_studies
from .cache import Bounded
from .schedulers import scheduler_names

__all__ = ["catalog_overview"]


_video_counts: Bounded[tuple, tuple] = Bounded(8)


def catalog_overview(db: Database) -> dict[str, Any]:
    """Agents, tasks with video counts (and whether two agents have videos: judgeable), studies and totals. The
    video counts are remembered until a video or task changes (every admin page shows them)."""
    with reader(db) as conn:
        key = (db.url, video_stamp(conn))
    counts = catalog_counts(db, _video_counts.get(key))
    _video_counts.put(key, (counts.agents, counts.videos_per_task_agent))
    agents = [{"id": i, "name": n, "kind": k, "videos": c} for i, n, k, c in counts.agents]
    per_task: dict[str, dict[str, int]] = {}
    for tid, aname, c in counts.videos_per_task_agent:
        per_task.setdefault(tid, {})[aname] = c
    tasks = [{"id": tid, "group": grp, "title": title, "videos": sum(per_task.get(tid, {}).values()),
              "by_agent": per_task.get(tid, {}), "judgeable": sum(1 for c in per_task.get(tid, {}).values() if c) >= 2}
             for tid, grp, title in counts.tasks]
    known = set(scheduler_names())
    studies = [{"id": st.id, "name": st.name, "agents": st.agents, "tasks": st.tasks, "allow_ties": st.allow_ties,
                "ask_levels": st.ask_levels, "scheduler": st.scheduler, "repeat_fraction": st.repeat_fraction,
                "gold_fraction": st.gold_fraction, "active": st.active,
                "scheduler_in_use": st.scheduler if st.scheduler in known else "none (no such scheduler)"}
               for st in all_studies(db)]
    return {"agents": agents, "tasks": tasks, "studies": studies, "totals": counts.totals}
