"""Shared fixtures (flaskr style): the one initialised instance (``make_instance``) on a fresh folder with a real
SQLite file, and the app, client and CLI runner on it."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests.helpers.instance import Instance, instance_config

os.environ.setdefault("OMP_NUM_THREADS", "1")

TESTS = Path(__file__).resolve().parent


def pytest_collect_file(file_path, parent):
    """Every folder of tests is a package (why: pyproject.toml, [tool.pytest.ini_options]); a test module in a
    folder without an __init__.py would be imported under its bare basename instead, so it fails to collect."""
    if file_path.suffix == ".py" and file_path.name.startswith("test_"):
        folder = file_path.resolve().parent
        missing = [d for d in (folder, *folder.parents) if d.is_relative_to(TESTS) and not (d / "__init__.py").exists()]
        if missing:
            raise pytest.Collector.CollectError(
                f"{file_path}: add an empty __init__.py to {', '.join(map(str, missing))} "
                "(the tests are a package: see [tool.pytest.ini_options] in pyproject.toml)")


@pytest.fixture
def instance(tmp_path):
    """The (empty) instance folder of a test."""
    folder = tmp_path / "instance"
    folder.mkdir()
    return folder


@pytest.fixture
def make_instance(instance):
    """The one way the suite makes an initialised instance: ``make_instance(folder=None, *, web=False,
    initialised=True, **settings)`` returns an :class:`~tests.helpers.instance.Instance`.

    The database is created and migrated, the tasks loaded and the default study made by ``init_db``, exactly as
    `evalapp init` does; ``web=True`` builds the Flask app (``create_app``) on the instance and initialises the app's
    own Database. ``folder`` defaults to the test's ``instance`` folder (pass another for a second instance);
    ``settings`` override the app configuration (``instance_config``). Asked again for the same folder, it returns
    the same instance. The area fixtures (``app``, the store's ``db``/``video_dir``, the rollout's ``inst``, the
    web's ``empty_arena``) are thin wrappers; seeding agents, videos or annotators stays with the area."""
    made: dict[Path, tuple[tuple, Instance]] = {}

    def make(folder: Path | None = None, *, web: bool = False, initialised: bool = True, **settings) -> Instance:
        from evalapp import create_app
        from evalapp.store.db import Database
        from evalapp.store.setup import init_db

        folder = Path(instance if folder is None else folder)
        key = (web, initialised, sorted(settings.items()))
        if folder in made:
            if made[folder][0] != key:
                raise ValueError(f"{folder} is already an instance made with other arguments: one instance a folder")
            return made[folder][1]
        folder.mkdir(parents=True, exist_ok=True)
        config = instance_config(folder, **settings)
        app = create_app(config) if web else None
        db = app.extensions["evalapp.db"] if web else Database(config["DATABASE_URL"])
        inst = Instance(folder=folder, video_dir=Path(config["VIDEO_DIR"]), db=db, app=app)
        made[folder] = key, inst
        inst.video_dir.mkdir(parents=True, exist_ok=True)
        if initialised:
            init_db(db)
        return inst

    yield make
    for _, inst in made.values():
        inst.db.dispose()


@pytest.fixture
def app(make_instance):
    """The Flask app on an initialised instance (flaskr style: the app fixture comes with its database ready)."""
    return make_instance(web=True).app


@pytest.fixture
def client(app):
    return app.test_client()


@pytest.fixture
def runner(app):
    return app.test_cli_runner()
