"""Agents, videos and studies as plain dicts for listings (CLI, admin pages), with explicit select()."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

from sqlalchemy import Select, func, select
from sqlalchemy.orm import Session

from ..errors import Conflict
from ..names import check_name, name_problem
from .db import Database
from .models import Agent, Annotator, Assignment, Judgment, Task, Video


def get_or_create_agent(s: Session, name: str, kind: str = "imported") -> Agent:
    """The agent called ``name``, created (with ``kind``) if new. Call inside ``db.write()``."""
    agent = _agent_named(s, name)
    if agent is None:
        agent = Agent(name=check_name("agent", name), kind=kind)
        s.add(agent)
        s.flush()
    return agent


def _agent_named(s: Session, name: str) -> Optional[Agent]:
    """The agent called ``name`` as stored, or as its NFKC form (what a new agent of that name is stored as)."""
    agent = s.scalar(select(Agent).where(Agent.name == name))
    if agent is None and name_problem(name) is None:
        agent = s.scalar(select(Agent).where(Agent.name == check_name("agent", name)))
    return agent


class AgentConflict(Conflict):
    """An agent of that name exists with another kind or other settings."""


def agent_settings(db: Database, name: str) -> Optional[tuple[str, dict]]:
    """(kind, settings) of the agent called ``name``, or None."""
    with db.session() as s:
        row = s.scalar(select(Agent).where(Agent.name == name))
        return None if row is None else (row.kind, dict(row.settings or {}))


def agent_names(db: Database) -> list[str]:
    with db.session() as s:
        return list(s.scalars(select(Agent.name).order_by(Agent.name)))


def agents_with_settings(db: Database) -> list[tuple[str, str, dict]]:
    """(name, kind, settings) of every agent, by name."""
    with db.session() as s:
        return [(a.name, a.kind, dict(a.settings or {})) for a in s.scalars(select(Agent).order_by(Agent.name))]


def save_agent_settings(db: Database, name: str, kind: str, settings: dict, replace: bool = False) -> int:
    """Create the agent, or overwrite its kind and settings when ``replace``; an existing agent with another kind
    or other settings is AgentConflict otherwise (an imported agent is never silently made something else).
    Returns its id."""
    with db.write() as s:
        row = _agent_named(s, name)
        if row is None:
            row = Agent(name=check_name("agent", name), kind=kind, settings=dict(settings))
            s.add(row)
        elif (row.kind, row.settings or {}) != (kind, settings):
            if not replace:
                raise AgentConflict(f"agent {name!r} already exists as kind {row.kind!r} with other settings")
            row.kind, row.settings = kind, dict(settings)
        s.flush()
        return row.id


def list_agents(db: Database) -> list[dict]:
    """Every agent with its kind, number of videos and number of tasks it has videos for."""
    with db.session() as s:
        counts = {aid: (n, t) for aid, n, t in s.execute(
            select(Video.agent_id, func.count(Video.id), func.count(func.distinct(Video.task_id)))
            .group_by(Video.agent_id))}
        return [{"id": a.id, "name": a.name, "kind": a.kind, "videos": counts.get(a.id, (0, 0))[0],
                 "tasks": counts.get(a.id, (0, 0))[1], "created_at": a.created_at}
                for a in s.scalars(select(Agent).order_by(Agent.name))]


def video_row(v: Video, agent_name: str, rubric: Sequence[str]) -> dict:
    """One video as listings show it (the keys of docs/app-data.md, "videos list"). ``rubric`` is its task's ladder:
    ``max_level`` and ``level_name`` come from it. ``seed``, ``episode``, ``level``, ``level_name`` and ``success``
    are None where nothing recorded them (a plain imported file has no programmatic outcome)."""
    known = v.level is not None and 0 <= v.level < len(rubric)
    return {"id": v.id, "agent": agent_name, "task": v.task_id, "origin": v.origin, "seed": v.seed,
            "episode": v.episode, "level": v.level, "max_level": len(rubric) - 1,
            "level_name": str(rubric[v.level]) if known else None, "success": v.success,
            "duration_s": round(v.duration_s, 3), "frames": v.frames, "width": v.width, "height": v.height,
            "codec": v.codec, "size_bytes": v.size_bytes, "sha256": v.sha256, "source_sha256": v.source_sha256,
            "path": v.path, "original_name": v.original_name, "created_at": v.created_at}


def _video_filter(q: Select, agent: Optional[str], task_id: Optional[str]) -> Select:
    if agent is not None:
        q = q.where(Agent.name == agent)
    if task_id is not None:
        q = q.where(Video.task_id == task_id)
    return q


def list_videos(db: Database, agent: Optional[str] = None, task_id: Optional[str] = None,
                limit: Optional[int] = None, offset: int = 0) -> list[dict]:
    """Stored videos (admin view: names the agent), by agent name, task, id; ``limit`` rows from ``offset`` on.

    A page is read agent by agent (agents are few), each from the (agent_id, task_id, id) index: ordering the
    whole join by the agent's name sorted every video for every page (2 s for page 900 of 100,000)."""
    base = _video_filter(select(Video, Agent.name, Task.rubric).join(Agent, Video.agent_id == Agent.id)
                         .join(Task, Video.task_id == Task.id), None, task_id)
    out: list[dict] = []
    with db.session() as s:
        blocks = s.execute(_video_filter(select(Agent.id, func.count(Video.id)).join(Video, Video.agent_id == Agent.id),
                                         agent, task_id).group_by(Agent.id, Agent.name).order_by(Agent.name)).all()
        for agent_id, n in blocks:
            if offset >= n:
                offset -= n
                continue
            # the page's ids from the index alone (an OFFSET walks index entries, not joined rows), then their rows
            ids = _video_filter(select(Video.id).where(Video.agent_id == agent_id), None, task_id)
            ids = ids.order_by(Video.task_id, Video.id).offset(offset).limit(None if limit is None else limit - len(out))
            q = base.where(Video.id.in_(ids.scalar_subquery())).order_by(Video.task_id, Video.id)
            out += [video_row(v, name, rubric or ()) for v, name, rubric in s.execute(q)]
            offset = 0
            if limit is not None and len(out) >= limit:
                break
    return out


def count_videos(db: Database, agent: Optional[str] = None, task_id: Optional[str] = None) -> int:
    q = _video_filter(select(func.count(Video.id)).join(Agent, Video.agent_id == Agent.id), agent, task_id)
    with db.session() as s:
        return int(s.scalar(q) or 0)


def task_ids(db: Database) -> list[str]:
    with db.session() as s:
        return list(s.scalars(select(Task.id).order_by(Task.id)))


@dataclass(frozen=True)
class CatalogCounts:
    """What the admin overview shows, as rows: agents (id, name, kind, videos), videos per (task, agent name),
    tasks (id, group, title) by group and id, and the table totals."""

    agents: list[tuple[int, str, str, int]]
    videos_per_task_agent: list[tuple[str, str, int]]
    tasks: list[tuple[str, str, str]]
    totals: dict[str, int]


def catalog_counts(db: Database, videos: Optional[tuple] = None) -> CatalogCounts:
    """The counts; ``videos``: the (agents, videos per task and agent) of an earlier call, where the caller knows
    the videos have not changed since (counting 100,000 videos takes a tenth of a second)."""
    with db.session() as s:
        if videos is None:
            videos = ([(i, n, k, int(c)) for i, n, k, c in s.execute(
                select(Agent.id, Agent.name, Agent.kind, func.count(Video.id))
                .outerjoin(Video, Video.agent_id == Agent.id).group_by(Agent.id).order_by(Agent.name))],
                [(t, a, int(c)) for t, a, c in s.execute(
                    select(Video.task_id, Agent.name, func.count(Video.id)).join(Agent, Agent.id == Video.agent_id)
                    .group_by(Video.task_id, Agent.name))])
        agents, per = videos
        tasks = [tuple(r) for r in s.execute(select(Task.id, Task.group, Task.title).order_by(Task.group, Task.id))]
        totals = {name: int(s.scalar(select(func.count(col))) or 0) for name, col in (
            ("judgments", Judgment.id), ("assignments", Assignment.id), ("annotators", Annotator.id),
            ("videos", Video.id))}
    return CatalogCounts(agents, per, tasks, totals)
