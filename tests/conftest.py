"""Shared fixtures (flaskr style): an app on a fresh instance folder with a real SQLite file."""
from __future__ import annotations

import os

import pytest

os.environ.setdefault("OMP_NUM_THREADS", "1")


@pytest.fixture
def instance(tmp_path):
    folder = tmp_path / "instance"
    folder.mkdir()
    return folder


@pytest.fixture
def app(instance):
    from evalapp import create_app

    app = create_app({"TESTING": True, "INSTANCE": str(instance), "SECRET_KEY": "test",
                      "DATABASE_URL": f"sqlite:///{instance / 'evalapp.db'}", "VIDEO_DIR": str(instance / "videos")})
    yield app
    app.extensions["evalapp.db"].dispose()


@pytest.fixture
def client(app):
    return app.test_client()


@pytest.fixture
def runner(app):
    return app.test_cli_runner()
