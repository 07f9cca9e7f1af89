"""Shared fixtures (flaskr style): an app on a fresh instance folder with a real SQLite file."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("OMP_NUM_THREADS", "1")

TESTS = Path(__file__).resolve().parent


def pytest_collect_file(file_path, parent):
    """Every folder of tests is a package (why: pyproject.toml, [tool.pytest.ini_options]); a test module in a
    folder without an __init__.py would be imported under its bare basename instead, so it fails to collect."""
    if file_path.suffix == ".py" and file_path.name.startswith("test_"):
        folder = file_path.resolve().parent
        missing = [d for d in (folder, *folder.parents) if d.is_relative_to(TESTS) and not (d / "__init__.py").is_file()]
        if missing:
            raise pytest.Collector.CollectError(f"{file_path}: add an empty __init__.py to {', '.join(map(str, missing))} "
                                    "(the tests are a package: see [tool.pytest.ini_options] in pyproject.toml)")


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
