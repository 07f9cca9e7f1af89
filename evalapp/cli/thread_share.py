"""Which requests may take one of waitress's worker threads: a fair share for the play routes.

waitress hands every parsed request to one pool of threads in arrival order. A play frame request waits for the
world's next step (up to ``FRAME_WAIT_S``) on its thread, so one script that keeps 16 of them open holds the pool and
every other user's request, a static file included, queues behind them. :class:`FairDispatcher` gives each play
episode at most ``PER_EPISODE`` threads, and all play requests together at most half the pool: a request over its
share waits in waitress's I/O loop, on no thread and no CPU (its connection is not read meanwhile), until one of its
episode's requests ends. Every other request goes to the pool as before, so a static file finds a thread however
many play requests wait (``benchmarks/play_longpoll.py``).

It is waitress's own ``ThreadedTaskDispatcher`` with ``add_task`` deciding when a task joins its queue; it is
handed to waitress as ``_dispatcher`` (its documented test hook: pyproject pins waitress 3, and
``tests/cli/test_thread_share.py`` serves through it).
"""
from __future__ import annotations

import threading
from collections import Counter, deque
from collections.abc import Callable
from typing import Any

from waitress.task import ThreadedTaskDispatcher

# A page has a frame request and an input post open at once; a third of one episode is a script, and waits.
PER_EPISODE = 2
PLAY_PREFIX = "/api/play/"
ALL_PLAY = "play"  # the bucket every play request also counts against
NOT_AN_EPISODE = frozenset({"start", "mine"})  # /api/play/start, /api/play/mine: no episode yet

Buckets = tuple[tuple[str, int], ...]  # (bucket, how many of its requests may hold a thread at once)
Channel = Any  # a waitress HTTPChannel (or anything with service(), cancel() and its parsed requests)


def play_buckets(path: str, play_share: int) -> Buckets:
    """The buckets a request for ``path`` counts against: its episode's and all play requests' (none for others)."""
    if not path.startswith(PLAY_PREFIX):
        return ()
    sid = path[len(PLAY_PREFIX):].split("/", 1)[0]
    if not sid or sid in NOT_AN_EPISODE:
        return ((ALL_PLAY, play_share),)
    return ((ALL_PLAY, play_share), ("episode:" + sid, PER_EPISODE))


class _Counted:
    """One channel's turn in the pool; when it ends, its buckets' counts go down and a waiting task may start."""

    __slots__ = ("channel", "buckets", "dispatcher")

    def __init__(self, channel: Channel, buckets: Buckets, dispatcher: FairDispatcher) -> None:
        self.channel, self.buckets, self.dispatcher = channel, buckets, dispatcher

    def service(self) -> None:
        try:
            self.channel.service()
        finally:
            self.dispatcher._ended(self.buckets)

    def cancel(self) -> None:
        self.channel.cancel()


class FairDispatcher(ThreadedTaskDispatcher):
    """waitress's thread pool, with each request's buckets (``buckets_of(path)``) capping how many of a kind run."""

    def __init__(self, threads: int, buckets_of: Callable[[str, int], Buckets] = play_buckets) -> None:
        super().__init__()
        self._buckets_of = buckets_of
        self._share = max(1, threads // 2)
        self._running: Counter[str] = Counter()
        self._waiting: deque[tuple[Channel, Buckets]] = deque()
        self._fair = threading.Lock()
        self.set_thread_count(threads)

    def _fits(self, buckets: Buckets) -> bool:
        return all(self._running[b] < cap for b, cap in buckets)

    def _take(self, channel: Channel, buckets: Buckets) -> _Counted:
        for b, _ in buckets:
            self._running[b] += 1
        return _Counted(channel, buckets, self)

    def add_task(self, task: Channel) -> None:
        requests = getattr(task, "requests", None)
        buckets = self._buckets_of(getattr(requests[0], "path", None) or "", self._share) if requests else ()
        if not buckets:
            super().add_task(task)
            return
        with self._fair:
            if not self._fits(buckets):
                self._waiting.append((task, buckets))
                task = None
            else:
                task = self._take(task, buckets)
        if task is not None:
            super().add_task(task)

    def _ended(self, buckets: Buckets) -> None:
        """A counted task ended: start every waiting task that now fits, oldest first."""
        started = []
        with self._fair:
            for b, _ in buckets:
                self._running[b] -= 1
                if not self._running[b]:
                    del self._running[b]
            kept: deque[tuple[Channel, Buckets]] = deque()
            while self._waiting:
                channel, waiting = self._waiting.popleft()
                if self._fits(waiting):
                    started.append(self._take(channel, waiting))
                else:
                    kept.append((channel, waiting))
            self._waiting = kept
        for task in started:
            super().add_task(task)

    def shutdown(self, cancel_pending: bool = True, timeout: float = 5) -> bool:
        if cancel_pending:
            with self._fair:
                waiting, self._waiting = self._waiting, deque()
            for channel, _ in waiting:
                channel.cancel()
        return super().shutdown(cancel_pending, timeout)
