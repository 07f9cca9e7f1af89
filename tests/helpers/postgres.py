"""A throwaway PostgreSQL server for the tests: Debian's binaries, ``initdb`` + ``pg_ctl`` in a temporary folder,
listening on a Unix socket only (no TCP port to collide with anything), one database per test.

Why a real server and not a mock: the store's SQL, its locking and the Alembic migrations are what is under test.
The server is tuned for a test run only (``fsync=off``: a crash loses a throwaway cluster, nothing else).
``initdb`` refuses to run as root, so as root the cluster belongs to the ``postgres`` user (``runuser``).
"""
from __future__ import annotations

import glob
import itertools
import os
import pwd
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional


class NoPostgres(RuntimeError):
    """PostgreSQL cannot be started here; the message says why (the tests that need it are skipped with it)."""


def bin_dir() -> Path:
    """The folder with ``initdb`` and ``pg_ctl``: ``$EVALAPP_PG_BIN``, else Debian's newest
    /usr/lib/postgresql/N/bin, else the one on PATH."""
    if os.environ.get("EVALAPP_PG_BIN"):
        return Path(os.environ["EVALAPP_PG_BIN"])
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/pg_ctl"), key=lambda p: int(Path(p).parts[-3]))
    if found:
        return Path(found[-1]).parent
    on_path = shutil.which("pg_ctl")
    if on_path:
        return Path(on_path).resolve().parent
    raise NoPostgres("no PostgreSQL binaries (pg_ctl) found: install Debian's `postgresql` package "
                     "(`make test` does) or set EVALAPP_PG_BIN")


@dataclass
class PostgresServer:
    """A running cluster; :meth:`new_database` makes an empty database and returns its URL."""

    root: Path
    socket_dir: Path
    bindir: Path
    user: str = "postgres"
    _names: itertools.count = field(default_factory=itertools.count)
    _template: str = ""

    def url(self, dbname: str) -> str:
        return f"postgresql+psycopg://{self.user}@/{dbname}?host={self.socket_dir}"

    def _admin(self, sql: str) -> None:
        import psycopg

        with psycopg.connect(dbname="postgres", user=self.user, host=str(self.socket_dir), autocommit=True) as c:
            c.execute(sql)

    def new_database(self, prefix: str = "t", initialised: bool = False) -> str:
        """A new database: empty, or (``initialised``) a copy of one that `init_db` made this session (why: the
        copy takes a file copy instead of running every migration again for each test; `init_db` on the copy
        then finds nothing to do, and the migrations from an empty database are tested on their own)."""
        name = f"{prefix}_{os.getpid()}_{next(self._names)}"
        template = self._initialised_template() if initialised else "template0"
        self._admin(f'CREATE DATABASE "{name}" TEMPLATE "{template}"')
        return self.url(name)

    def _initialised_template(self) -> str:
        if not self._template:
            from evalapp.store.db import Database
            from evalapp.store.setup import init_db

            name = f"init_{os.getpid()}"
            self._admin(f'CREATE DATABASE "{name}" TEMPLATE template0')
            db = Database(self.url(name))
            try:
                init_db(db)
            finally:
                db.dispose()  # a template may have no open connection while it is copied
            self._template = name
        return self._template

    def drop_database(self, url: str) -> None:
        name = url.split("/")[-1].split("?")[0]
        self._admin(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')

    def stop(self) -> None:
        _run_as(self.root, [str(self.bindir / "pg_ctl"), "-D", str(self.root / "data"), "-m", "immediate", "-w",
                            "stop"], check=False)
        shutil.rmtree(self.root, ignore_errors=True)


def _owner() -> Optional[pwd.struct_passwd]:
    """The account the cluster runs as when we are root (PostgreSQL will not run as root)."""
    if os.geteuid() != 0:
        return None
    try:
        return pwd.getpwnam("postgres")
    except KeyError:
        raise NoPostgres("running as root and there is no `postgres` user to own the cluster "
                         "(Debian's `postgresql` package makes it)") from None


def _run_as(root: Path, cmd: list[str], check: bool = True) -> subprocess.CompletedProcess:
    if _owner() is not None:
        cmd = ["runuser", "-u", "postgres", "--", *cmd]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=root)
    if check and res.returncode != 0:
        raise NoPostgres(f"{' '.join(cmd)} failed ({res.returncode}): {(res.stderr or res.stdout).strip()[-800:]}")
    return res


def start() -> PostgresServer:
    """initdb a fresh cluster in a new temporary folder and start it on a Unix socket there."""
    try:
        import psycopg  # noqa: F401 - the driver the store uses on PostgreSQL
    except ImportError:
        raise NoPostgres("psycopg is not installed (`pip install -e '.[test]'` installs it)") from None
    bindir = bin_dir()
    root = Path(tempfile.mkdtemp(prefix="evalapp-pg-"))
    owner = _owner()
    if owner is not None:
        os.chown(root, owner.pw_uid, owner.pw_gid)
    data, sock = root / "data", root / "sock"
    try:
        _run_as(root, ["mkdir", str(sock)])
        _run_as(root, [str(bindir / "initdb"), "-D", str(data), "-U", "postgres", "--auth=trust", "-E", "UTF8",
                       "--locale=C", "--no-sync"])
        opts = (f"-k {sock} -c listen_addresses='' -c fsync=off -c synchronous_commit=off "
                "-c full_page_writes=off -c max_connections=200 -c shared_buffers=32MB")
        _run_as(root, [str(bindir / "pg_ctl"), "-D", str(data), "-l", str(root / "log"), "-o", opts, "-w", "-t", "60",
                       "start"])
    except (NoPostgres, OSError, subprocess.TimeoutExpired) as e:
        log = root / "log"
        tail = log.read_text()[-800:] if log.exists() else ""
        shutil.rmtree(root, ignore_errors=True)
        raise NoPostgres(f"{e}{' | server log: ' + tail if tail else ''}") from None
    return PostgresServer(root=root, socket_dir=sock, bindir=bindir)
