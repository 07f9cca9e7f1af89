"""What this process remembers between requests, as owned objects with a size limit.

:class:`Bounded` is a small LRU map (the least recently used entry goes first once ``limit`` is reached), so a
long-running server keeps a steady footprint instead of emptying a dict when it grows past a threshold.
:class:`ServingCache` holds everything pair serving remembers about one database; :func:`serving_cache` finds
it (one per :class:`~evalapp.store.db.Database` object, dropped with it), :func:`forget` drops it (a restart).
"""
from __future__ import annotations

import threading
import weakref
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, Callable, Generic, Hashable, Optional, TypeVar

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


class Bounded(Generic[K, V]):
    """A thread-safe map of at most ``limit`` entries; the least recently used one is dropped first."""

    def __init__(self, limit: int) -> None:
        if limit < 1:
            raise ValueError("a bounded cache holds at least one entry")
        self.limit = limit
        self._data: OrderedDict[K, V] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: K) -> Optional[V]:
        with self._lock:
            value = self._data.get(key)
            if value is not None:
                self._data.move_to_end(key)
            return value

    def _store(self, key: K, value: V) -> V:
        """Put ``value`` at ``key`` as the most recent entry, dropping the oldest past ``limit`` (lock held)."""
        self._data[key] = value
        self._data.move_to_end(key)
        while len(self._data) > self.limit:
            self._data.popitem(last=False)
        return value

    def put(self, key: K, value: V) -> V:
        with self._lock:
            return self._store(key, value)

    def setdefault(self, key: K, make: Callable[[], V]) -> V:
        """The value at ``key``, or ``make()`` stored there (``make`` runs under the cache's lock: keep it cheap)."""
        with self._lock:
            value = self._data.get(key)
            if value is None:
                return self._store(key, make())
            self._data.move_to_end(key)
            return value

    def __contains__(self, key: object) -> bool:
        with self._lock:
            return key in self._data

    def __getitem__(self, key: K) -> V:
        value = self.get(key)
        if value is None:
            raise KeyError(key)
        return value

    def __len__(self) -> int:
        return len(self._data)

    def clear(self) -> None:
        with self._lock:
            self._data.clear()


# the limits: annotators judging at once, video tokens streaming at once (a token never changes meaning)
SEEN_LIMIT = 100_000
TOKEN_LIMIT = 200_000
STUDY_LIMIT = 1_000


@dataclass
class SeenPairs:
    """The pairs served to one annotator in one study that this process knows of: every assignment of theirs up to
    id ``upto`` (the ones this process served since are in ``pairs`` as well)."""

    pairs: set = field(default_factory=set)
    upto: int = 0


@dataclass
class LeftCounts:
    """A study's (left agent, right agent) -> non-repeat assignments, counting every assignment up to id ``upto``;
    ``lock`` guards both while a write transaction catches them up."""

    counts: dict = field(default_factory=dict)
    upto: int = 0
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)


@dataclass
class ServingCache:
    """What pair serving remembers about one database.

    ``candidates``: study id -> the judgeable videos (``evalapp.arena.candidates``). ``seen``: (annotator id,
    study id) -> :class:`SeenPairs`, caught up with the annotator's newer assignments (any process's) on every request;
    a hint for the scheduler (the write transaction re-checks the chosen pair). ``tokens``: video token ->
    (annotator id, VideoFile): a browser streaming a video sends many Range requests for it. ``schedulers``:
    study id -> an adaptive scheduler's state. ``left_counts``: study id -> :class:`LeftCounts`
    (counterbalancing), loaded once, then caught up with every process's new assignments inside the write
    transaction that chooses the sides. ``lock`` guards the sets inside ``seen``; ``load_lock``: one cold-start
    load at a time.
    """

    candidates: Bounded[int, Any] = field(default_factory=lambda: Bounded(STUDY_LIMIT))
    seen: Bounded[tuple[int, int], SeenPairs] = field(default_factory=lambda: Bounded(SEEN_LIMIT))
    tokens: Bounded[str, tuple] = field(default_factory=lambda: Bounded(TOKEN_LIMIT))
    schedulers: Bounded[int, Any] = field(default_factory=lambda: Bounded(STUDY_LIMIT))
    left_counts: Bounded[int, LeftCounts] = field(default_factory=lambda: Bounded(STUDY_LIMIT))
    lock: threading.Lock = field(default_factory=threading.Lock)  # guards the SeenPairs inside ``seen``
    load_lock: threading.Lock = field(default_factory=threading.Lock)


_caches: "weakref.WeakKeyDictionary[Any, ServingCache]" = weakref.WeakKeyDictionary()
_caches_lock = threading.Lock()


def serving_cache(db: Any) -> ServingCache:
    """The :class:`ServingCache` of ``db`` (made on first use)."""
    cache = _caches.get(db)
    if cache is None:
        with _caches_lock:
            cache = _caches.get(db)
            if cache is None:
                cache = _caches[db] = ServingCache()
    return cache


def forget(db: Any) -> None:
    """Drop what this process remembers about ``db`` (as a restart would)."""
    with _caches_lock:
        _caches.pop(db, None)
