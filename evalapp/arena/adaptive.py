"""The adaptive schedulers (``balanced``, ``active``): the agent-level rules of ``evalapp.ratings.scheduling``
adapted to videos.

:class:`RatingsScheduler` keeps a :class:`SchedulerMemory` per study (``PairContext.memory``): its
``SchedulerState`` and ``LiveRatings`` follow each judgment incrementally (Elo/counts O(1), BT refitted warm
every few judgments), fed with the judgments stored since the last call (by any process: they are read from the
database by id; excluded annotators' judgments are left out), rebuilt when the study's judgeable videos change.

**Queue.** The rating rule is asked for ``QUEUE_SIZE`` (task, agent, agent) picks at a time; requests pop from
that queue, so the expensive choice (the active rule's covariance updates) runs once per ``QUEUE_SIZE`` pairs,
not per request. The queue is refilled when empty or when ``QUEUE_SIZE // 2`` judgments arrived since it was
filled (it must follow the ratings). A fill depends on the study's judgments only (:meth:`RatingsScheduler.fill`),
so N server processes queue the same picks; each pops its own copy, so between two fills a pick may be served
up to N times instead of once (the bound docs/deploy.md states). An entry whose videos this annotator has all seen is skipped (left for
others); with none usable the uniform rule serves.
"""
from __future__ import annotations

import json
import logging
import threading
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import numpy as np

from ..ratings.scheduling import SchedulerState
from .pairs import HistoryScheduler, PairChoice, PairContext, uniform_scheduler

__all__ = ["SchedulerMemory", "RatingsScheduler"]

_SCORE_LEFT = {"left": 1.0, "right": 0.0}  # anything else (a tie) is 0.5
FILL_SEED = 0x51F7  # with the study and the judgment count: the seed of a queue fill (the same in every process)
log = logging.getLogger(__name__)


@dataclass
class SchedulerMemory:
    """An adaptive scheduler's state for one study, in this process.

    ``key``: the judgeable (task, agents) the state was built for; ``tasks`` / ``agents`` and their indexes map
    ids to the state's rows; ``history``: every judgment fed so far (in id order); ``queue``: the pending
    (task, left agent, right agent) picks, ``filled_at``: ``len(history)`` when it was filled, ``fills``: how
    many times it was.
    """

    tasks: list[str] = field(default_factory=list)
    agents: list[int] = field(default_factory=list)
    state: Optional[SchedulerState] = None
    key: Optional[tuple] = None
    history: list[tuple] = field(default_factory=list)
    queue: list[tuple[str, int, int]] = field(default_factory=list)
    filled_at: int = 0
    fills: int = 0
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)

    t_index: dict[str, int] = field(init=False, default_factory=dict)
    a_index: dict[int, int] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        self.t_index = {t: i for i, t in enumerate(self.tasks)}
        self.a_index = {a: i for i, a in enumerate(self.agents)}

    def reset(self, tasks: list[str], agents: list[int], state: SchedulerState, key: Optional[tuple]) -> None:
        """A fresh state for these tasks and agents (the history stays: it is replayed onto it)."""
        self.tasks, self.agents, self.state, self.key = tasks, agents, state, key
        self.__post_init__()
        self.queue, self.filled_at = [], 0


def _videos_key(videos: dict[str, dict[int, Any]]) -> tuple:
    return tuple((t, tuple(sorted(videos[t]))) for t in sorted(videos))


class RatingsScheduler(HistoryScheduler):
    """A rating rule ``(SchedulerState, n, numpy rng) -> picks`` served over videos (see the module doc)."""

    QUEUE_SIZE = 8

    def __init__(self, name: str, choose: Callable) -> None:
        self.name, self.choose = name, choose

    def new_memory(self) -> SchedulerMemory:
        return SchedulerMemory()

    @staticmethod
    def _rebuild(ctx: PairContext, mem: SchedulerMemory) -> None:
        tasks = sorted(ctx.videos)
        agents = sorted({a for by_agent in ctx.videos.values() for a in by_agent})
        has_video = np.zeros((len(tasks), len(agents)), dtype=bool)
        for ti, t in enumerate(tasks):
            for a in ctx.videos[t]:
                has_video[ti, agents.index(a)] = True
        mem.reset(tasks, agents, SchedulerState(has_video), _videos_key(ctx.videos))
        RatingsScheduler._replay(mem, mem.history)

    @staticmethod
    def _indexed(mem: SchedulerMemory, row: tuple) -> Optional[tuple[int, int, int, float]]:
        _jid, task, left, right, outcome = row
        t, i, j = mem.t_index.get(task), mem.a_index.get(left), mem.a_index.get(right)
        if t is None or i is None or j is None or i == j:
            return None
        return t, i, j, _SCORE_LEFT.get(outcome, 0.5)

    @staticmethod
    def _replay(mem: SchedulerMemory, rows: list[tuple]) -> None:
        """Feed many stored judgments at once: the same end state as ``_record`` per row, in array operations."""
        keep = [x for x in (RatingsScheduler._indexed(mem, r) for r in rows) if x is not None]
        if not keep:
            return
        arr = np.asarray(keep, dtype=np.float64)
        t, i, j = arr[:, 0].astype(np.int64), arr[:, 1].astype(np.int64), arr[:, 2].astype(np.int64)
        mem.state.record_many(t, i, j, arr[:, 3])

    @staticmethod
    def _record(mem: SchedulerMemory, row: tuple) -> None:
        got = RatingsScheduler._indexed(mem, row)
        if got is not None:
            mem.state.record(*got)

    def __call__(self, ctx: PairContext) -> Optional[PairChoice]:
        mem = ctx.memory if ctx.memory is not None else SchedulerMemory()
        with mem.lock:
            if not self._feed(ctx, mem):
                return None
            if not mem.queue or len(mem.history) - mem.filled_at >= max(1, self.QUEUE_SIZE // 2):
                self.fill(ctx.study_id, mem)
            for k, (task, left, right) in enumerate(mem.queue):
                got = ctx.pick_videos(task, left, right)
                if got is not None:
                    del mem.queue[k]
                    return PairChoice(task, *got)
        return uniform_scheduler(ctx)

    def fill(self, study_id: int, mem: SchedulerMemory) -> None:
        """Refill the queue from the state as it is: a function of the study and its judgments only (BT refitted
        cold, so not path-dependent on earlier warm fits; the rng seeded by the study and the number of judgments), so every server process that has read
        the same judgments queues the same picks as one process would."""
        mem.state.live.refit(cold=True)
        rng = np.random.default_rng((FILL_SEED, study_id, len(mem.history)))
        picks = self.choose(mem.state, self.QUEUE_SIZE, rng)
        mem.queue[:] = [(mem.tasks[t], mem.agents[i], mem.agents[j]) for t, i, j in picks]
        mem.filled_at = len(mem.history)
        mem.fills += 1
        log.info("scheduler %s study %d fill after %d judgments (last id %d): %s", self.name, study_id,
                 len(mem.history), mem.history[-1][0] if mem.history else 0, json.dumps(mem.queue))

    def warm(self, ctx: PairContext) -> None:
        mem = ctx.memory if ctx.memory is not None else SchedulerMemory()
        with mem.lock:
            self._feed(ctx, mem)

    def _feed(self, ctx: PairContext, mem: SchedulerMemory) -> bool:
        """Bring ``mem`` up to date with the stored judgments (under ``mem.lock``); False if there are no videos."""
        last = mem.history[-1][0] if mem.history else 0
        rows = ctx.load_history(last) if ctx.load_history is not None else ctx.new_judgments
        fresh = [r for r in rows if r[0] > last]
        mem.history.extend(fresh)
        if not ctx.videos:
            return False
        if mem.key != _videos_key(ctx.videos):
            self._rebuild(ctx, mem)
        elif len(fresh) > 64:
            self._replay(mem, fresh)
        else:
            for row in fresh:
                self._record(mem, row)
        return True
