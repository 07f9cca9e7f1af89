"""The judgeable videos of a study (task -> agent -> video ids), built from the store's rows and cached per study.

Judgeable: in the serving format (``Video.format`` is :data:`~evalapp.store.video_format.SERVING`'s key: a row
stored before the format, or outside the importer and rollouts, is never served) and of the task's *judged length*.
A pair is only ever two videos of equal length, because a length that differs tells the annotator which source made
a video (a 30 s video beside 10 s ones, for one agent only): per task, the study pairs the videos of the length that
most of its agents have videos of (:func:`judged_length`); videos of other lengths are not served in that study.

Rebuilt only when the video table changes (its row count / max id, the tasks' count / last update) or the study's
agents or tasks change: what is left per request are a few indexed lookups on the annotator's own rows.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Optional

from ..store import judging as sql
from ..store.studies import StudyRow
from ..store.video_format import SERVING
from .cache import ServingCache

__all__ = ["Candidates", "build_candidates", "candidates", "judged_length"]


@dataclass
class Candidates:
    key: tuple
    videos: dict[str, dict[int, tuple[int, ...]]]
    agent_names: dict[int, str]
    tasks: dict[str, dict[str, Any]]
    agent_of: dict[int, int] = field(default_factory=dict)  # video id -> agent id
    task_of: dict[int, str] = field(default_factory=dict)  # video id -> task id
    same_seed: dict[tuple[str, int, int], tuple[tuple[int, int], ...]] = field(default_factory=dict)
    lengths: dict[str, int] = field(default_factory=dict)  # task id -> the judged length (frames)


def judged_length(videos: Mapping[int, Mapping[Any, int]]) -> int:
    """The length a task is judged at, from frames -> agent -> number of videos of that length: the length the
    most agents have videos of, then the one with more videos, then the longer (a rule that does not depend on
    the order rows were stored in)."""
    return max(videos, key=lambda n: (len(videos[n]), sum(videos[n].values()), n))


def _of_judged_length(rows: list[sql.VideoRow]) -> tuple[list[sql.VideoRow], dict[str, int]]:
    counts: dict[str, dict[int, dict[int, int]]] = {}
    for r in rows:
        per_agent = counts.setdefault(r.task_id, {}).setdefault(r.frames, {})
        per_agent[r.agent_id] = per_agent.get(r.agent_id, 0) + 1
    lengths = {t: judged_length(by_length) for t, by_length in counts.items()}
    return [r for r in rows if r.frames == lengths[r.task_id]], lengths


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
    """The judgeable videos: of each task's judged length, for tasks where at least two agents have videos of it."""
    rows, lengths = _of_judged_length(rows)
    by_task: dict[str, dict[int, list[int]]] = {}
    names: dict[int, str] = {}
    agent_of: dict[int, int] = {}
    task_of: dict[int, str] = {}
    seeded: dict[tuple[str, int, int], list[int]] = {}  # (task, seed, agent) -> videos
    for vid, aid, tid, aname, seed, _frames in rows:
        by_task.setdefault(tid, {}).setdefault(aid, []).append(vid)
        names[aid] = aname
        agent_of[vid], task_of[vid] = aid, tid
        if seed is not None:
            seeded.setdefault((tid, seed, aid), []).append(vid)
    videos = {t: {a: tuple(v) for a, v in ag.items()} for t, ag in by_task.items() if len(ag) >= 2}
    tasks = {t.id: {"id": t.id, "group": t.group, "title": t.title, "description": t.description,
                    "rubric": list(t.rubric or [])} for t in task_rows}
    return Candidates(key, videos, names, tasks, agent_of, task_of, _same_seed(videos, seeded),
                      {t: n for t, n in lengths.items() if t in videos})


def candidates(cache: ServingCache, conn: Any, study: StudyRow, stamp: Optional[tuple] = None) -> Candidates:
    """The study's judgeable videos, rebuilt only when the video table or the study changed."""
    study_key = (tuple(study.agents) if study.agents is not None else None,
                 tuple(study.tasks) if study.tasks is not None else None)
    key = (*(stamp if stamp is not None else sql.video_stamp(conn)), study_key)
    cached = cache.candidates.get(study.id)
    if cached is not None and cached.key == key:
        return cached
    fresh = build_candidates(key, sql.judgeable_videos(conn, study.agents, study.tasks, SERVING.key), sql.task_rows(conn))
    return cache.candidates.put(study.id, fresh)
