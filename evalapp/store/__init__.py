"""Persistence: the only package that talks SQL (models, engine setup, migrations, video store)."""
from __future__ import annotations

from flask import Flask, current_app

from .db import Database


def init_app(app: Flask) -> None:
    """Open the app's database (engine + sessions) from ``DATABASE_URL``."""
    app.extensions["evalapp.db"] = Database(app.config["DATABASE_URL"])


def get_db() -> Database:
    """The current app's :class:`Database`."""
    return current_app.extensions["evalapp.db"]
