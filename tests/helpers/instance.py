"""The initialised instance the ``make_instance`` fixture (tests/conftest.py) returns."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

# only for the annotations: the groot and ratings areas load tests/conftest.py too and need no Flask
if TYPE_CHECKING:
    from flask import Flask

    from evalapp.store.db import Database
    from tests.helpers.postgres import PostgresServer


def instance_config(folder: Path, **settings: Any) -> dict:
    """The app's configuration for a test instance in ``folder``: its SQLite file, its video store, a fixed secret
    key; the admin's quality figures recomputed on every new judgment (``QUALITY_MAX_AGE_S`` 0: tests that judge
    and then look must see it); ``settings`` override any of it."""
    return {"TESTING": True, "INSTANCE": str(folder), "SECRET_KEY": "test", "QUALITY_MAX_AGE_S": 0.0,
            "DATABASE_URL": f"sqlite:///{folder / 'evalapp.db'}", "VIDEO_DIR": str(folder / "videos"), **settings}


@dataclass
class Instance:
    """An instance folder as `evalapp init` leaves it (unless made with ``initialised=False``): the database at the
    newest schema with the SkillForge tasks and the default study, an empty video store. ``app`` is the Flask app on
    it (``db`` is then the app's own Database) or None for the store-only areas."""

    folder: Path
    video_dir: Path
    db: Database
    app: Flask | None = None


class Databases:
    """The databases of one test on one backend: ``url(folder)`` names the folder's (made on first use).

    A command run in-process on an instance folder finds its database as `evalapp` does, by
    ``EVALAPP_DATABASE_URL`` (else the folder's SQLite file): on PostgreSQL the first folder's URL is put there
    (``monkeypatch``, restored after the test); :meth:`use` points it at another folder's."""

    def __init__(self, backend: str, server: PostgresServer | None = None, monkeypatch: Any = None) -> None:
        self.backend = backend
        self.server = server
        self.monkeypatch = monkeypatch
        self._urls: dict[Path, str] = {}

    @property
    def is_postgres(self) -> bool:
        return self.backend == "postgresql"

    def url(self, folder: Path, initialised: bool = False) -> str:
        """The folder's database URL; on PostgreSQL a new database, a copy of an initialised one if asked
        (``make_instance`` asks when it will run `init_db` on it anyway)."""
        folder = Path(folder)
        if folder not in self._urls:
            self._urls[folder] = (self.server.new_database(initialised=initialised) if self.is_postgres
                                  else f"sqlite:///{folder / 'evalapp.db'}")
            if self.is_postgres and len(self._urls) == 1:
                self.use(folder)
        return self._urls[folder]

    def use(self, folder: Path) -> str:
        """Commands find ``folder``'s database: its URL in ``EVALAPP_DATABASE_URL`` (none on SQLite, where the
        folder's own file is the default)."""
        url = self.url(folder)
        if self.is_postgres:
            self.monkeypatch.setenv("EVALAPP_DATABASE_URL", url)
        else:
            self.monkeypatch.delenv("EVALAPP_DATABASE_URL", raising=False)
        return url

    def drop_all(self) -> None:
        if self.is_postgres:
            for url in self._urls.values():
                self.server.drop_database(url)
