"""A write lock that every process on one SQLite file shares: ``flock`` on a file beside the database.

Why: SQLite makes a writer that finds the database locked sleep in its busy handler (1, 2, 5, ... up to 100 ms
between tries), so writers of several server processes (``evalapp serve --processes N``) would wait in those
sleeps, not in a queue. ``flock`` blocks in the kernel and wakes the next waiter the moment the holder lets go.
It only orders the writers: correctness still rests on ``BEGIN IMMEDIATE`` (a writer that does not take this lock,
a ``sqlite3`` shell say, is still kept out by SQLite).
"""
from __future__ import annotations

import fcntl
import os
from pathlib import Path
from typing import Optional


class FileLock:
    """An exclusive ``flock`` on ``path``, re-entrant within the thread that holds the caller's own lock.

    The caller serialises its threads first (``Database.write`` holds a per-process RLock around this): flock is
    per open file, so the threads of one process cannot exclude each other with it. The file is opened once per
    process (again after a fork, whose child must not share the parent's open file, hence its lock).
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._fd: Optional[int] = None
        self._pid = 0
        self._depth = 0  # nested write() calls of the holding thread

    def _file(self) -> int:
        if self._fd is None or self._pid != os.getpid():
            self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o600)
            self._pid = os.getpid()
            self._depth = 0
        return self._fd

    def __enter__(self) -> "FileLock":
        if self._depth == 0:
            fcntl.flock(self._file(), fcntl.LOCK_EX)
        self._depth += 1
        return self

    def __exit__(self, *exc: object) -> None:
        self._depth -= 1
        if self._depth == 0 and self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)


def lock_path(database: Optional[str]) -> Optional[Path]:
    """The lock file of a SQLite database file (None for an in-memory database)."""
    if not database or database == ":memory:" or database.startswith("file:"):
        return None
    return Path(database).with_name(Path(database).name + "-writelock")
