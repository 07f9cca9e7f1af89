"""The judgeable videos of a study (task -> agent -> video ids), built from the store's rows and cached per study.

Rebuilt only when the video table changes (its row count / max id, the tasks' count / last update) or the study's
agents or tasks change: what is left per request are a few indexed lookups on the annotator's own rows.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from ..store import judging as sql
from ..store.studies import StudyRow
from .cache import ServingCache

__all__ = ["Candidates", "build_candidates", "candidates"]


@dataclass
class Candidates:
    key: tuple
    videos: dict[str, dict[int, tuple[int, ...]]]
    agent_names: dict[int, str]
    tasks: dict[str, dict[str, Any]]
    agent_of: dict[int, int] = field(default_factory=dict)  # video id -> agent id
    task_of: dict[int, str] = field(default_factory=dict)  # video id -> task id
    same_seed: dict[tuple[str, int, int], tuple[tuple[int, int], ...]] = field(default_factory=dict)


def _same_seed(videos: dict[str, Any], seeded: dict[tuple[str, int, int], list[int]]
               ) -> dict[tuple[str, int, int], tuple[tuple[int, int], ...]]:
    """(task, agent a, agent b) with a < b -> the pairs of their videos recorded with the same world seed."""
    by_seed: dict[tuple[str, int], list[int]] = {}
    for (tid, seed, aid) in seeded:
        by_seed.setdefault((tid, seed), []).append(aid)
    out: dict[tuple[str, int, int], list[tuple[int, int]]] = {}
    for (tid, seed), agents in by_seed.items():
        if tid not in videos:
            continue
        agents.sort()
        for i, a in enumerate(agents):
            for b in agents[i + 1:]:
                out.setdefault((tid, a, b), []).extend(
                    (va, vb) for va in seeded[(tid, seed, a)] for vb in seeded[(tid, seed, b)])
    return {k: tuple(v) for k, v in out.items()}


def build_candidates(key: tuple, rows: list[sql.VideoRow], task_rows: list[sql.TaskRow]) -> Candidates:
    """The judgeable videos: tasks where at least two agents have videos."""
    by_task: dict[str, dict[int, list[int]]] = {}
    names: dict[int, str] = {}
    agent_of: dict[int, int] = {}
    task_of: dict[int, str] = {}
    seeded: dict[tuple[str, int, int], list[int]] = {}  # (task, seed, agent) -> videos
    for vid, aid, tid, aname, seed in rows:
        by_task.setdefault(tid, {}).setdefault(aid, []).append(vid)
        names[aid] = aname
        agent_of[vid], task_of[vid] = aid, tid
        if seed is not None:
            seeded.setdefault((tid, seed, aid), []).append(vid)
    videos = {t: {a: tuple(v) for a, v in ag.items()} for t, ag in by_task.items() if len(ag) >= 2}
    tasks = {t.id: {"id": t.id, "group": t.group, "title": t.title, "description": t.description,
                    "rubric": list(t.rubric or [])} for t in task_rows}
    return Candidates(key, videos, names, tasks, agent_of, task_of, _same_seed(videos, seeded))


def candidates(cache: ServingCache, conn: Any, study: StudyRow, stamp: Optional[tuple] = None) -> Candidates:
    """The study's judgeable videos, rebuilt only when the video table or the study changed."""
    study_key = (tuple(study.agents) if study.agents is not None else None,
                 tuple(study.tasks) if study.tasks is not None else None)
    key = (*(stamp if stamp is not None else sql.video_stamp(conn)), study_key)
    cached = cache.candidates.get(study.id)
    if cached is not None and cached.key == key:
        return cached
    fresh = build_candidates(key, sql.judgeable_videos(conn, study.agents, study.tasks), sql.task_rows(conn))
    return cache.candidates.put(study.id, fresh)
