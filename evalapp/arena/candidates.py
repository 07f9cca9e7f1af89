"""The judgeable videos of a study (task -> agent -> video ids), built from the store's rows and cached per study.

Judgeable: in the serving format (``Video.format`` is :data:`~evalapp.media.video_format.SERVING`'s key: a row
stored before the format, or outside the importer and rollouts, is never served). Videos of different lengths are
paired by the study's length rule for the task (``evalapp.arena.lengths``): ``pad`` and ``trim`` serve both at one
length, so every video counts; ``equal`` keeps only the task's *judged length*, the length that most of its agents
have videos of (:func:`judged_length`), since a length that differs would tell which source made a video.

Rebuilt only when the video table changes (its row count / max id, the tasks' count / last update) or the study's
agents or tasks change: what is left per request are a few indexed lookups on the annotator's own rows.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Optional

from ..store import judging as sql
from ..store.studies import StudyRow
from ..media.video_format import SERVING
from .cache import ServingCache
from .lengths import rule_for, serving_gaps

__all__ = ["Candidates", "build_candidates", "candidates", "judged_length", "serving_report"]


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
    frames_of: dict[int, int] = field(default_factory=dict)  # video id -> its frames
    rules: dict[str, str] = field(default_factory=dict)  # task id -> its length rule (pad | trim | equal)
    # task -> agent name -> frames -> servable videos, before any rule: what "why no pairs" counts
    counts: dict[str, dict[str, dict[int, int]]] = field(default_factory=dict)


def judged_length(videos: Mapping[int, Mapping[Any, int]]) -> int:
    """The length a task is judged at, from frames -> agent -> number of videos of that length: the length the
    most agents have videos of, then the one with more videos, then the longer (a rule that does not depend on
    the order rows were stored in)."""
    return max(videos, key=lambda n: (len(videos[n]), sum(videos[n].values()), n))


def _by_rule(rows: list[sql.VideoRow], rules: Optional[dict[str, str]]
             ) -> tuple[list[sql.VideoRow], dict[str, int]]:
    """The rows a study may pair (all of a pad/trim task, the judged length's of an equal task) and each task's
    judged length."""
    counts: dict[str, dict[int, dict[int, int]]] = {}
    for r in rows:
        per_agent = counts.setdefault(r.task_id, {}).setdefault(r.frames, {})
        per_agent[r.agent_id] = per_agent.get(r.agent_id, 0) + 1
    lengths = {t: judged_length(by_length) for t, by_length in counts.items()}
    return [r for r in rows if rule_for(rules, r.task_id) != "equal" or r.frames == lengths[r.task_id]], lengths


def _counts(rows: list[sql.VideoRow]) -> dict[str, dict[str, dict[int, int]]]:
    out: dict[str, dict[str, dict[int, int]]] = {}
    for r in rows:
        per_length = out.setdefault(r.task_id, {}).setdefault(r.agent_name, {})
        per_length[r.frames] = per_length.get(r.frames, 0) + 1
    return out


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


def build_candidates(key: tuple, rows: list[sql.VideoRow], task_rows: list[sql.TaskRow],
                     rules: Optional[dict[str, str]] = None) -> Candidates:
    """The judgeable videos under the study's length ``rules``, for tasks where at least two agents have some."""
    counts = _counts(rows)
    rows, lengths = _by_rule(rows, rules)
    by_task: dict[str, dict[int, list[int]]] = {}
    names: dict[int, str] = {}
    agent_of: dict[int, int] = {}
    task_of: dict[int, str] = {}
    seeded: dict[tuple[str, int, int], list[int]] = {}  # (task, seed, agent) -> videos
    frames_of: dict[int, int] = {}
    for vid, aid, tid, aname, seed, frames in rows:
        frames_of[vid] = frames
        by_task.setdefault(tid, {}).setdefault(aid, []).append(vid)
        names[aid] = aname
        agent_of[vid], task_of[vid] = aid, tid
        if seed is not None:
            seeded.setdefault((tid, seed, aid), []).append(vid)
    videos = {t: {a: tuple(v) for a, v in ag.items()} for t, ag in by_task.items() if len(ag) >= 2}
    tasks = {t.id: {"id": t.id, "group": t.group, "title": t.title, "description": t.description,
                    "rubric": list(t.rubric or [])} for t in task_rows}
    return Candidates(key, videos, names, tasks, agent_of, task_of, _same_seed(videos, seeded), lengths,
                      frames_of, {t: rule_for(rules, t) for t in lengths}, counts)


def candidates(cache: ServingCache, conn: Any, study: StudyRow, stamp: Optional[tuple] = None) -> Candidates:
    """The study's judgeable videos, rebuilt only when the video table or the study changed."""
    study_key = (tuple(study.agents) if study.agents is not None else None,
                 tuple(study.tasks) if study.tasks is not None else None,
                 tuple(sorted((study.length_rules or {}).items())))
    key = (*(stamp if stamp is not None else sql.video_stamp(conn)), study_key)
    cached = cache.candidates.get(study.id)
    if cached is not None and cached.key == key:
        return cached
    fresh = build_candidates(key, sql.judgeable_videos(conn, study.agents, study.tasks, SERVING.key),
                             sql.task_rows(conn), study.length_rules)
    return cache.candidates.put(study.id, fresh)


def serving_report(conn: Any, study: StudyRow) -> dict[str, Any]:
    """What the study can serve, and why not where it cannot, with numbers: ``{"tasks": n servable, "gaps":
    [sentence per task with videos but no pair], "empty_tasks": tasks of the study without any servable video,
    "message": one paragraph or ""}`` (the study page, ``evalapp study list``, an admin's empty judging page)."""
    task_rows = sql.task_rows(conn)
    c = build_candidates((), sql.judgeable_videos(conn, study.agents, study.tasks, SERVING.key), task_rows,
                         study.length_rules)
    gaps = serving_gaps(c.counts, study.agents, study.length_rules, c.lengths)
    wanted = study.tasks if study.tasks is not None else [t.id for t in task_rows]
    empty = [t for t in wanted if t not in c.counts]
    parts = []
    if not c.videos:
        parts.append(f"Study {study.name!r} can serve no pair:")
    if gaps:
        parts.append("; ".join(gaps) + ".")
    if not c.videos and empty:
        n = len(empty)
        shown = ", ".join(empty[:5]) + (", ..." if n > 5 else "")
        parts.append(f"{n} task{'' if n == 1 else 's'} of the study {'has' if n == 1 else 'have'} no video in the "
                     f"serving format of its agents ({shown}).")
    return {"tasks": len(c.videos), "gaps": gaps, "empty_tasks": empty, "message": " ".join(parts)}
