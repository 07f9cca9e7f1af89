"""Rows that rollouts write and read: their video rows (one write transaction per finished video, so a killed run
never leaves a half-registered one), the keys of what exists (so a rerun skips it), and the rubric levels the
programmatic leaderboard compares. The files themselves are ``evalapp.rollout.register``'s business.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Optional, Sequence

from sqlalchemy import func, or_, select
from sqlalchemy.orm import Session, aliased

from .catalog import get_or_create_agent
from .db import Database
from .models import Agent, Assignment, Judgment, Task, Video, VideoActions
from .video_actions import ActionsValues, put_actions


class PlanFacts(NamedTuple):
    """What a rollout's plan needs of the database: which of its tasks the database has, the (agent, task, seed,
    episode) of its rollout videos already registered, and the lengths of its tasks' videos (:func:`video_lengths`)."""

    tasks: set[str]
    present: set[tuple]
    lengths: dict[str, dict[int, dict[str, int]]]


def rollout_plan_facts(db: Database, agents: Sequence[str], tasks: Sequence[str], fmt: str) -> PlanFacts:
    """:class:`PlanFacts` of these agents and tasks (videos in the serving format ``fmt``), in one read."""
    with db.session() as s:
        known = set(s.scalars(select(Task.id).where(Task.id.in_(list(tasks)))))
        rows = s.execute(select(Agent.name, Video.task_id, Video.seed, Video.episode).join(Agent)
                         .where(Video.origin == "rollout", Agent.name.in_(list(agents)),
                                Video.task_id.in_(list(tasks))))
        return PlanFacts(known, {tuple(r) for r in rows}, _lengths(s, tasks, fmt))


def video_lengths(db: Database, tasks: Sequence[str], fmt: str) -> dict[str, dict[int, dict[str, int]]]:
    """task -> frames -> agent name -> number of videos in the serving format ``fmt``, for these tasks: the
    lengths a new video of the task would be paired with."""
    with db.session() as s:
        return _lengths(s, tasks, fmt)


def _lengths(s: Session, tasks: Sequence[str], fmt: str) -> dict[str, dict[int, dict[str, int]]]:
    out: dict[str, dict[int, dict[str, int]]] = {}
    rows = s.execute(select(Video.task_id, Video.frames, Agent.name, func.count(Video.id)).join(Agent)
                     .where(Video.format == fmt, Video.task_id.in_(list(tasks)))
                     .group_by(Video.task_id, Video.frames, Agent.name))
    for task, frames, agent, n in rows:
        out.setdefault(task, {}).setdefault(int(frames), {})[agent] = int(n)
    return out


def path_in_use(db: Database, rel: str) -> bool:
    """Whether any video row points at the stored file ``rel`` (relative to the video folder)."""
    with db.session() as s:
        return s.scalar(select(Video.id).where(Video.path == rel).limit(1)) is not None


@dataclass(frozen=True)
class RolloutRow:
    """What ``record_rollout_video`` did: the row's id, "created" | "replaced" | "updated", and the stored paths
    of the rows it deleted (their files may now be unused)."""

    video_id: int
    action: str
    dropped: tuple[str, ...]


def record_rollout_video(db: Database, *, sha: str, rel: str, agent: str, agent_kind: str, task: str, seed: int,
                         episode: int, level: Optional[int], success: Optional[bool], frames: int, fps: int,
                         size: tuple[int, int], size_bytes: int, force: bool,
                         trajectory: Optional[ActionsValues] = None, fmt: Optional[str] = None) -> RolloutRow:
    """Insert the row of a rollout video already moved to ``rel`` (origin "rollout"), and its actions
    (``trajectory``), in one write transaction.

    Identical bytes already stored for this agent and task: that row is refreshed ("updated"). With ``force``, an
    earlier rollout video of the same agent/task/seed/episode is deleted ("replaced") - unless annotators were
    already served it: then it stays, so their judgments keep what they saw. ``fmt``: the serving format's key
    (``Video.format``) the file was written in.
    """
    action = "created"
    dropped: list[str] = []
    with db.write() as s:
        a = get_or_create_agent(s, agent, agent_kind)
        same = s.scalar(select(Video).where(Video.agent_id == a.id, Video.task_id == task, Video.sha256 == sha))
        olds = list(s.scalars(select(Video).where(Video.agent_id == a.id, Video.task_id == task, Video.seed == seed,
                                                  Video.episode == episode, Video.origin == "rollout")))
        if force:
            for old in olds:
                if same is not None and old.id == same.id:
                    continue
                served = s.scalar(select(Assignment.id).where(or_(Assignment.left_video_id == old.id,
                                                                  Assignment.right_video_id == old.id)).limit(1))
                if served is None:
                    dropped.append(old.path)
                    s.delete(old)
                    action = "replaced"
        if same is not None:
            same.seed, same.episode, same.level, same.success, same.origin = seed, episode, level, success, "rollout"
            same.format = fmt
            if trajectory is not None:
                put_actions(s, same.id, trajectory)
            return RolloutRow(same.id, "updated", tuple(dropped))
        v = Video(sha256=sha, source_sha256=sha, agent_id=a.id, task_id=task,
                  original_name=f"rollout/{agent}/{task}/seed{seed}_episode_{episode}.mp4"[:500],
                  duration_s=frames / fps, frames=frames, width=size[0], height=size[1], codec="h264",
                  size_bytes=size_bytes, path=rel, origin="rollout", seed=seed, episode=episode,
                  level=level, success=success, format=fmt)
        s.add(v)
        s.flush()
        if trajectory is not None:
            put_actions(s, v.id, trajectory)
        return RolloutRow(v.id, action, tuple(dropped))


def level_videos(db: Database, group: Optional[str] = None) -> list[tuple]:
    """Videos with a rubric level: (video id, agent name, task, world seed, level, task group), by task and id."""
    q = (select(Video.id, Agent.name, Video.task_id, Video.seed, Video.level, Task.group)
         .join(Agent, Video.agent_id == Agent.id).join(Task, Video.task_id == Task.id)
         .where(Video.level.is_not(None)).order_by(Video.task_id, Video.id))
    if group is not None:
        q = q.where(Task.group == group)
    with db.session() as s:
        return [tuple(r) for r in s.execute(q)]


class JudgedLevels(NamedTuple):
    """A judgment whose two videos both have a level: its outcome ("left" | "tie" | "right"), the length the pair
    was served at (``cut``; None: each as stored), and per side the video's frames, final level and what its
    stored steps say (source, reset frame, [[step, reward], ...]; None where no steps are stored)."""

    outcome: str
    cut: Optional[int]
    left: tuple[int, int, Optional[str], bool, Optional[list]]
    right: tuple[int, int, Optional[str], bool, Optional[list]]


def judged_levels(db: Database, group: Optional[str] = None) -> list[JudgedLevels]:
    """Every judgment whose two videos both have a level, in judgment order."""
    lv, rv = aliased(Video), aliased(Video)
    la, ra = aliased(VideoActions), aliased(VideoActions)
    q = (select(Judgment.outcome, Assignment.frames, lv.frames, lv.level, la.source, la.reset_frame, la.rewards,
                rv.frames, rv.level, ra.source, ra.reset_frame, ra.rewards)
         .join(Assignment, Judgment.assignment_id == Assignment.id)
         .join(lv, Assignment.left_video_id == lv.id).join(rv, Assignment.right_video_id == rv.id)
         .outerjoin(la, la.video_id == lv.id).outerjoin(ra, ra.video_id == rv.id)
         .join(Task, Assignment.task_id == Task.id)
         .where(lv.level.is_not(None), rv.level.is_not(None)).order_by(Judgment.id))
    if group is not None:
        q = q.where(Task.group == group)
    with db.session() as s:
        return [JudgedLevels(r[0], r[1], (r[2], r[3], r[4], bool(r[5]), r[6]), (r[7], r[8], r[9], bool(r[10]), r[11]))
                for r in s.execute(q)]
