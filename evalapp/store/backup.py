"""`evalapp db backup FILE`: a consistent copy of a live SQLite database.

Why the online backup API (``sqlite3.Connection.backup``) and not ``cp``: the app keeps writing
while it runs (WAL mode: recent commits live in ``-wal`` until a checkpoint), so copying the main
file can give a torn or stale database. The backup API copies page by page under SQLite's own
locking and the result is one self-contained file (journal mode DELETE, no -wal needed).
"""
from __future__ import annotations

import os
import sqlite3
from pathlib import Path

from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError

from ..errors import InvalidInput


class BackupError(InvalidInput, ValueError):
    """A backup that cannot be made; the message names the database or the file and the problem."""


def sqlite_path(url: str) -> Path:
    """The file behind a ``sqlite:///...`` URL; BackupError for any other database or an in-memory one."""
    try:
        u = make_url(url)
    except ArgumentError:
        raise BackupError(f"{url!r} is not a database URL") from None
    if u.get_backend_name() != "sqlite":
        raise BackupError(f"`db backup` copies SQLite databases only; {u.render_as_string(hide_password=True)} is "
                          f"{u.get_backend_name()} (use that database's own tools, e.g. pg_dump)")
    if not u.database or u.database == ":memory:":
        raise BackupError(f"{url} is an in-memory database; there is nothing on disk to back up")
    return Path(u.database)


def backup_database(url: str, dest: str | Path, pages_per_step: int = 1024) -> int:
    """Copy the SQLite database at ``url`` to ``dest`` (written atomically); returns the number of pages."""
    src_path = sqlite_path(url)
    dest = Path(dest)
    if not src_path.exists():
        raise BackupError(f"{src_path}: no such database (run `evalapp init` first)")
    if dest.exists() and dest.resolve() == src_path.resolve():
        raise BackupError(f"{dest}: is the live database itself; choose another file")
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise BackupError(f"{dest.parent}: cannot create folder: {e.strerror or e}") from None
    tmp = dest.with_name(f".{dest.name}.partial")
    try:
        src = sqlite3.connect(f"file:{src_path}?mode=ro", uri=True, timeout=10)
        try:
            out = sqlite3.connect(tmp)
            try:
                src.backup(out, pages=pages_per_step)
                out.execute("PRAGMA journal_mode=DELETE")  # one self-contained file
                pages = out.execute("PRAGMA page_count").fetchone()[0]
                ok = out.execute("PRAGMA integrity_check").fetchone()[0]
            finally:
                out.close()
        finally:
            src.close()
        if ok != "ok":
            raise BackupError(f"{tmp}: the copy failed its integrity check: {ok}")
        os.replace(tmp, dest)
    except sqlite3.DatabaseError as e:
        raise BackupError(f"{src_path}: cannot back up: {e}") from None
    except OSError as e:
        raise BackupError(f"{dest}: cannot write: {e.strerror or e}") from None
    finally:
        if tmp.exists():
            tmp.unlink()
    return int(pages)
