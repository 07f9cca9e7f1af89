"""What a pair scheduler sees and decides, and the paper's rule.

A *scheduler* is a plain function ``(PairContext) -> PairChoice | None``. ``uniform_scheduler`` is the paper's
rule (a task, two different agents with videos for it, one random video of each); the adaptive ones
(:class:`evalapp.arena.adaptive.RatingsScheduler`) fall back to it. The registry of named schedulers a study may
give is :mod:`evalapp.arena.schedulers`.
"""
from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

__all__ = ["PairChoice", "PairContext", "Scheduler", "HistoryScheduler", "uniform_scheduler"]


@dataclass(frozen=True)
class PairChoice:
    """What a scheduler decides: a task and two videos, already placed on their sides."""

    task_id: str
    left_video_id: int
    right_video_id: int


@dataclass
class PairContext:
    """Everything a scheduler may look at, with no database handle in it (schedulers stay pure).

    ``videos``: task id -> agent id -> tuple of video ids (only the study's agents and tasks, only tasks where at
    least two agents have videos). ``seen``: the unordered video pairs already served to this annotator.
    ``same_seed``: (task id, agent a, agent b) with a < b -> the video pairs (of a, of b) recorded with the same
    world seed (``Video.seed``); :meth:`pick_videos` prefers them.

    For adaptive schedulers: ``memory`` is the scheduler's own state for this study, kept in this process
    (:class:`evalapp.arena.adaptive.SchedulerMemory`), ``load_history(after_id)`` reads the study's judgments
    stored since (by any process), as ``HistoryRow``s in order; ``new_judgments`` are such rows handed in directly
    (tests). A scheduler calls ``load_history`` under its own lock, so that a cold start (100k stored judgments)
    is read once, not by every concurrent request.

    Sides: whatever a scheduler returns, pair serving counterbalances left/right per agent pair (the agent of the
    two that has been on the left less often goes left), so schedulers only choose *which* two videos.
    """

    study_id: int
    annotator_id: int
    videos: dict[str, dict[int, tuple[int, ...]]]
    seen: set[frozenset]
    rng: random.Random
    agent_names: dict[int, str] = field(default_factory=dict)
    memory: Any = None
    new_judgments: list[tuple[int, str, int, int, str]] = field(default_factory=list)
    load_history: Optional[Callable[[int], list[tuple[int, str, int, int, str]]]] = None
    same_seed: dict[tuple[str, int, int], tuple[tuple[int, int], ...]] = field(default_factory=dict)

    def is_seen(self, a: int, b: int) -> bool:
        return frozenset((a, b)) in self.seen

    def place(self, task_id: str, a: int, b: int) -> PairChoice:
        """Randomise left/right (pair serving then counterbalances per agent pair)."""
        if self.rng.random() < 0.5:
            a, b = b, a
        return PairChoice(task_id, a, b)

    def pick_videos(self, task_id: str, agent_a: int, agent_b: int,
                    seeded_only: bool = False) -> Optional[tuple[int, int]]:
        """An unseen pair (video of agent_a, video of agent_b) for the task, or None if none is left.

        Same-seed pairs first (both agents started in the same world: the comparison is about the
        agents, not the luck of the map), at random among them; then any unseen pair, at random.
        """
        lo, hi = (agent_a, agent_b) if agent_a < agent_b else (agent_b, agent_a)
        seeded = [p for p in self.same_seed.get((task_id, lo, hi), ()) if not self.is_seen(*p)]
        if seeded:
            va, vb = self.rng.choice(seeded)
            return (va, vb) if lo == agent_a else (vb, va)
        if seeded_only:
            return None
        by_agent = self.videos[task_id]
        xs, ys = by_agent[agent_a], by_agent[agent_b]
        for _ in range(8):
            va, vb = self.rng.choice(xs), self.rng.choice(ys)
            if not self.is_seen(va, vb):
                return va, vb
        rest = [(va, vb) for va in xs for vb in ys if not self.is_seen(va, vb)]
        return self.rng.choice(rest) if rest else None


Scheduler = Callable[[PairContext], Optional[PairChoice]]


class HistoryScheduler:
    """A scheduler that keeps its own state per study, fed with the study's stored judgments: pair serving hands
    it ``ctx.memory`` (made once per study by :meth:`new_memory`) and ``ctx.load_history``. See
    :class:`evalapp.arena.adaptive.RatingsScheduler`."""

    name: str

    def new_memory(self) -> Any:
        raise NotImplementedError

    def warm(self, ctx: PairContext) -> None:
        """Build the study's state now (server start), so that the first requests do not wait for it."""
        raise NotImplementedError

    def __call__(self, ctx: PairContext) -> Optional[PairChoice]:
        raise NotImplementedError


def _unseen_pairs(ctx: PairContext, task_id: str) -> list[tuple[int, int]]:
    by_agent = ctx.videos[task_id]
    agents = sorted(by_agent)
    out = []
    for i, a in enumerate(agents):
        for b in agents[i + 1:]:
            for va in by_agent[a]:
                for vb in by_agent[b]:
                    if frozenset((va, vb)) not in ctx.seen:
                        out.append((va, vb))
    return out


def _same_seed_first(ctx: PairContext, tasks: list[str]) -> Optional[PairChoice]:
    """The uniform draw restricted to same-seed pairs, then any same-seed pair left (None: none is left)."""
    rng = ctx.rng
    for _ in range(32):
        t = rng.choice(tasks)
        a, b = rng.sample(sorted(ctx.videos[t]), 2)
        got = ctx.pick_videos(t, a, b, seeded_only=True)
        if got is not None:
            return ctx.place(t, *got)
    rest = [(t, p) for (t, _a, _b), ps in ctx.same_seed.items() for p in ps if not ctx.is_seen(*p)]
    if rest:
        t, p = rng.choice(rest)
        return ctx.place(t, *p)
    return None


def uniform_scheduler(ctx: PairContext) -> Optional[PairChoice]:
    """The paper's rule: a uniformly random task, two different agents, one random video of each
    (a same-seed pair of theirs when one is left).

    Rejection sampling keeps the paper's distribution over tasks and agent pairs while few pairs are
    seen; when it keeps hitting exhausted agent pairs (an annotator near the end of the pool) it falls
    back to enumerating the unseen pairs of tasks in random order, so "nothing left" is exact.
    """
    rng = ctx.rng
    tasks = sorted(ctx.videos)
    if not tasks:
        return None
    if ctx.same_seed:
        got = _same_seed_first(ctx, tasks)
        if got is not None:
            return got
    for _ in range(32):
        t = rng.choice(tasks)
        a, b = rng.sample(sorted(ctx.videos[t]), 2)
        pair = ctx.pick_videos(t, a, b)
        if pair is not None:
            return ctx.place(t, *pair)
    rng.shuffle(tasks)
    for t in tasks:
        pairs = _unseen_pairs(ctx, t)
        if pairs:
            owner = {v: a for a, vs in ctx.videos[t].items() for v in vs}
            va, vb = rng.choice(pairs)
            pair = ctx.pick_videos(t, owner[va], owner[vb]) or (va, vb)  # same seed first within the agent pair
            return ctx.place(t, *pair)
    return None
