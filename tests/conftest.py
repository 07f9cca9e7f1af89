"""Shared fixtures (flaskr style): the one initialised instance (``make_instance``) on a fresh folder with a real
database, and the app, client and CLI runner on it.

The database is a SQLite file; with ``--database=sqlite,postgresql`` (what `make test` passes) every test of the
store, web and CLI suites that uses ``database`` (``make_instance`` does) runs once on each, PostgreSQL being a
throwaway server this session starts (``tests/helpers/postgres.py``), one fresh database per test."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests.helpers.instance import Databases, Instance, instance_config

os.environ.setdefault("OMP_NUM_THREADS", "1")

TESTS = Path(__file__).resolve().parent
BACKENDS = ("sqlite", "postgresql")
DATABASE_AREAS = ("store", "web", "cli")  # the suites that run on every selected backend


def pytest_addoption(parser):
    parser.addoption("--database", default=os.environ.get("EVALAPP_TEST_DATABASES", "sqlite"),
                     help="comma-separated backends the store, web and CLI suites run on: sqlite, postgresql "
                          "(default: $EVALAPP_TEST_DATABASES or sqlite; `make test` passes both)")


def _backends(config) -> list[str]:
    chosen = [b.strip() for b in config.getoption("--database").split(",") if b.strip()]
    bad = [b for b in chosen if b not in BACKENDS]
    if bad or not chosen:
        raise pytest.UsageError(f"--database: {', '.join(bad) or 'nothing'} is not one of {', '.join(BACKENDS)}")
    return chosen


def pytest_generate_tests(metafunc):
    """The store, web and CLI tests that touch a database run once per selected backend (ids ``[postgresql]``);
    with SQLite alone they are not parametrised, so their ids stay as they were."""
    if "database" not in metafunc.fixturenames:
        return
    path = Path(str(metafunc.definition.path)).resolve()
    area = path.relative_to(TESTS).parts[0] if path.is_relative_to(TESTS) else ""
    backends = _backends(metafunc.config)
    if metafunc.definition.get_closest_marker("sqlite_only"):
        return
    if area in DATABASE_AREAS and backends != ["sqlite"]:
        metafunc.parametrize("database", backends, indirect=True)


@pytest.fixture(scope="session")
def postgres_server():
    """One throwaway PostgreSQL cluster per test process (each xdist worker has its own); skips the tests that
    need it, with the reason, where it cannot be started."""
    from tests.helpers import postgres

    try:
        server = postgres.start()
    except postgres.NoPostgres as e:
        pytest.skip(f"PostgreSQL cannot be started here: {e}")
    yield server
    server.stop()


@pytest.fixture
def database(request, monkeypatch):
    """The backend of this test (``request.param``, default sqlite): ``database.url(folder)`` is the URL of a fresh
    database for an instance folder (its SQLite file, or a new PostgreSQL database dropped after the test);
    ``database.use(folder)`` makes in-process `evalapp` commands open it (tests/helpers/instance.py)."""
    backend = getattr(request, "param", "sqlite")
    server = request.getfixturevalue("postgres_server") if backend == "postgresql" else None
    dbs = Databases(backend, server, monkeypatch)
    yield dbs
    dbs.drop_all()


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
def make_instance(instance, database):
    """The one way the suite makes an initialised instance: ``make_instance(folder=None, *, web=False,
    initialised=True, **settings)`` returns an :class:`~tests.helpers.instance.Instance`.

    The database is created and migrated, the tasks loaded and the default study made by ``init_db``, exactly as
    `evalapp init` does (on PostgreSQL, a copy of a database ``init_db`` made this session, ``init_db`` run again); ``web=True`` builds the Flask app (``create_app``) on the instance and initialises the app's
    own Database. ``folder`` defaults to the test's ``instance`` folder (pass another for a second instance);
    ``settings`` override the app configuration (``instance_config``; ``DATABASE_URL`` defaults to the ``database``
    fixture's, a SQLite file in the folder or a fresh PostgreSQL database). Asked again for the same folder, it returns
    the same instance. The area fixtures (``app``, ``db``/``video_dir``, the rollout's ``inst``, the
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
        config = instance_config(folder, **{"DATABASE_URL": database.url(folder, initialised), **settings})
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
def db(make_instance):
    """The initialised instance's Database (a real SQLite file, or PostgreSQL), without the web app."""
    return make_instance().db


@pytest.fixture
def video_dir(make_instance):
    """The initialised instance's video store."""
    return make_instance().video_dir


@pytest.fixture
def client(app):
    return app.test_client()


@pytest.fixture
def runner(app):
    return app.test_cli_runner()
