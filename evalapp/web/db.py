"""The app's database: opened by :func:`init_app` from ``DATABASE_URL``, found by :func:`get_db` in a request."""
from __future__ import annotations

from flask import Flask, current_app

from ..store.db import Database

EXTENSION = "evalapp.db"


def init_app(app: Flask) -> None:
    """Open the app's database (engine + sessions) from ``DATABASE_URL``."""
    app.extensions[EXTENSION] = Database(app.config["DATABASE_URL"])


def get_db() -> Database:
    """The current app's :class:`~evalapp.store.db.Database`."""
    return current_app.extensions[EXTENSION]
