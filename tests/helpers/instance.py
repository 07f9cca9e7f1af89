"""The initialised instance the ``make_instance`` fixture (tests/conftest.py) returns."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

# only for the annotations: the groot and ratings areas load tests/conftest.py too and need no Flask
if TYPE_CHECKING:
    from flask import Flask

    from evalapp.store.db import Database


def instance_config(folder: Path, **settings: Any) -> dict:
    """The app's configuration for a test instance in ``folder``: its SQLite file, its video store, a fixed secret
    key; ``settings`` override any of it."""
    return {"TESTING": True, "INSTANCE": str(folder), "SECRET_KEY": "test",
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
