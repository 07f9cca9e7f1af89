"""Fixtures for the store's tests: an initialised database on a real SQLite file."""
from __future__ import annotations

import pytest


@pytest.fixture
def db(instance):
    from evalapp.store.db import Database
    from evalapp.store.setup import init_db

    database = Database(f"sqlite:///{instance / 'evalapp.db'}")
    init_db(database)
    yield database
    database.dispose()


@pytest.fixture
def video_dir(instance):
    d = instance / "videos"
    d.mkdir(exist_ok=True)
    return d
