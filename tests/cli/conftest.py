"""Fixtures for the CLI tests: `evalapp init` is under test here, so the app and the instance folder (``inst``)
start bare."""
from __future__ import annotations

import pytest


@pytest.fixture
def app(make_instance):
    """The Flask app on an instance folder whose database does not exist yet (overrides tests/conftest.py's)."""
    return make_instance(web=True, initialised=False).app


@pytest.fixture
def inst(tmp_path, monkeypatch, database):
    """A bare instance folder; its database (the folder's SQLite file, or a fresh PostgreSQL database in
    ``EVALAPP_DATABASE_URL``) is what the commands open."""
    folder = tmp_path / "inst"
    monkeypatch.setenv("EVALAPP_INSTANCE", str(folder))  # restored after the test, whatever --instance sets
    database.use(folder)
    return folder
