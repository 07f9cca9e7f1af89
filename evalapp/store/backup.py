"""`evalapp db backup FILE`: a consistent copy of a live database.

SQLite: why the online backup API (``sqlite3.Connection.backup``) and not ``cp``: the app keeps writing
while it runs (WAL mode: recent commits live in ``-wal`` until a checkpoint), so copying the main
file can give a torn or stale database. The backup API copies page by page under SQLite's own
locking and the result is one self-contained file (journal mode DELETE, no -wal needed).

PostgreSQL: ``pg_dump --format=custom`` (one snapshot, so consistent while the app writes; restore
with ``pg_restore``), found on PATH or in Debian's /usr/lib/postgresql/N/bin; the password goes in
``PGPASSWORD``, never on the command line.
"""
from __future__ import annotations

import glob
import os
import shutil
import sqlite3
import subprocess
from pathlib import Path

from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError

from ..errors import InvalidInput


class BackupError(InvalidInput):
    """A backup that cannot be made; the message names the database or the file and the problem."""


def sqlite_path(url: str) -> Path:
    """The file behind a ``sqlite:///...`` URL; BackupError for any other database or an in-memory one."""
    try:
        u = make_url(url)
    except ArgumentError:
        raise BackupError(f"{url!r} is not a database URL") from None
    if u.get_backend_name() != "sqlite":
        raise BackupError(f"`db backup` copies SQLite and PostgreSQL databases only; "
                          f"{u.render_as_string(hide_password=True)} is {u.get_backend_name()} "
                          "(use that database's own tools)")
    if not u.database or u.database == ":memory:":
        raise BackupError(f"{url} is an in-memory database; there is nothing on disk to back up")
    return Path(u.database)


def backup_database(url: str, dest: str | Path, pages_per_step: int = 1024) -> str:
    """Copy the database at ``url`` to ``dest`` (written atomically); returns what was written ("N pages" for
    SQLite, "pg_dump custom format, N bytes" for PostgreSQL)."""
    try:
        backend = make_url(url).get_backend_name()
    except ArgumentError:
        raise BackupError(f"{url!r} is not a database URL") from None
    if backend == "postgresql":
        return _pg_dump(url, Path(dest))
    return f"{_sqlite_backup(url, Path(dest), pages_per_step)} pages"


def _pg_dump_binary() -> str:
    found = shutil.which("pg_dump") or max(glob.glob("/usr/lib/postgresql/*/bin/pg_dump"), default=None,
                                           key=lambda p: int(Path(p).parts[-3]))
    if not found:
        raise BackupError("`db backup` on PostgreSQL runs pg_dump, which is not installed "
                          "(Debian: apt-get install postgresql-client)")
    return found


def _pg_dump(url: str, dest: Path) -> str:
    u = make_url(url)
    shown = u.render_as_string(hide_password=True)
    env = dict(os.environ)
    if u.password:
        env["PGPASSWORD"] = str(u.password)
    libpq = u.set(drivername="postgresql", password=None).render_as_string(hide_password=False)
    _prepare(dest)
    tmp = dest.with_name(f".{dest.name}.partial")
    try:
        res = subprocess.run([_pg_dump_binary(), "--format=custom", "--no-owner", f"--file={tmp}",
                              f"--dbname={libpq}"], capture_output=True, text=True, env=env, timeout=3600)
        if res.returncode != 0:
            raise BackupError(f"{shown}: pg_dump failed: {res.stderr.strip()[-500:]}")
        os.replace(tmp, dest)
    except OSError as e:
        raise BackupError(f"{dest}: cannot write: {e.strerror or e}") from None
    finally:
        if tmp.exists():
            tmp.unlink()
    return f"pg_dump custom format, {dest.stat().st_size} bytes; restore with pg_restore"


def _prepare(dest: Path) -> None:
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise BackupError(f"{dest.parent}: cannot create folder: {e.strerror or e}") from None


def _sqlite_backup(url: str, dest: Path, pages_per_step: int) -> int:
    src_path = sqlite_path(url)
    if not src_path.exists():
        raise BackupError(f"{src_path}: no such database (run `evalapp init` first)")
    if dest.exists() and dest.resolve() == src_path.resolve():
        raise BackupError(f"{dest}: is the live database itself; choose another file")
    _prepare(dest)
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
