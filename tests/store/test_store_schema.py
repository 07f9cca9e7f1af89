"""Migrations: the migrated schema is the models' schema, from an empty database, on SQLite and PostgreSQL (the
``database`` fixture); `init` twice is harmless."""
from __future__ import annotations

from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import func, inspect, select, text

from evalapp.store import schema
from evalapp.store.db import Database
from evalapp.store.models import Base, Study, Task
from evalapp.store.setup import init_db


def test_migrated_schema_equals_models(tmp_path, database):
    db = Database(database.url(tmp_path))
    schema.upgrade(db)
    with db.engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn, opts={"compare_type": True}), Base.metadata)
        assert diff == []
        if db.is_sqlite:
            assert conn.execute(text("PRAGMA journal_mode")).scalar() == "wal"
    assert schema.current_revision(db) == schema.head_revision()
    assert set(inspect(db.engine).get_table_names()) >= set(Base.metadata.tables)
    db.dispose()


def test_upgrade_from_first_revision_keeps_rows_and_fills_video_path(tmp_path, database):
    db = Database(database.url(tmp_path))
    schema.upgrade(db, "0001")
    sha = "ab" + "0" * 62
    with db.engine.begin() as c:
        c.execute(text("INSERT INTO task (id, \"group\", title, description, precondition, skill_assessed, rubric, source,"
                       " updated_at) VALUES ('t1','collect','T','D','','','[\"a\",\"b\"]','x','2026-01-01')"))
        c.execute(text("INSERT INTO agent (name, kind, settings, created_at) VALUES ('GROOT','imported','{}','2026-01-01')"))
        c.execute(text("INSERT INTO video (sha256, source_sha256, agent_id, task_id, original_name, duration_s, frames,"
                       " width, height, codec, size_bytes, origin, created_at) VALUES (:s, :s, 1, 't1', 'x.mp4', 1, 20,"
                       " 64, 48, 'h264', 10, 'import', '2026-01-01')"), {"s": sha})
    schema.upgrade(db)
    with db.engine.connect() as c:
        assert c.execute(text("SELECT path FROM video")).scalar() == f"ab/{sha}.mp4"
    db.dispose()


def test_init_twice_is_harmless(tmp_path, database):
    db = Database(database.url(tmp_path))
    first = init_db(db)
    assert len(first.tasks_added) == 30 and first.study_created
    with db.write() as s:  # a researcher's change to the default study survives a re-init
        s.scalar(select(Study).where(Study.name == "default")).allow_ties = True
    second = init_db(db)
    assert second.tasks_added == [] and second.tasks_updated == [] and not second.study_created
    with db.session() as s:
        assert s.scalar(select(func.count(Task.id))) == 30
        studies = s.scalars(select(Study)).all()
        assert [st.name for st in studies] == ["default"] and studies[0].allow_ties is True
        assert studies[0].agents is None and studies[0].tasks is None and studies[0].scheduler == "uniform"
    db.dispose()


def test_init_with_bad_task_file_changes_nothing(tmp_path, database):
    import pytest

    from evalapp.tasks import TaskFileError

    bad = tmp_path / "bad.json"
    bad.write_text('{"tasks": [{"id": "x_y", "group": "build", "title": "T", "description": "D", "rubric": ["a"]}]}')
    db = Database(database.url(tmp_path))
    with pytest.raises(TaskFileError, match="bad.json: task 'x_y': field 'rubric'"):
        init_db(db, [bad])
    assert schema.current_revision(db) is None  # validated before anything was written
    db.dispose()


def test_a_create_all_database_is_adopted(tmp_path, database):
    db = Database(database.url(tmp_path))
    Base.metadata.create_all(db.engine)
    report = init_db(db)
    assert report.revision == schema.head_revision() and len(report.tasks_added) == 30
    db.dispose()


def test_every_migration_downgrades_and_upgrades_again(tmp_path, database):
    """From an empty database to the newest schema, back to the first revision and up again: each migration's
    downgrade undoes its upgrade on this backend."""
    db = Database(database.url(tmp_path))
    schema.upgrade(db)
    schema.downgrade(db, "0001")
    assert schema.current_revision(db) == "0001"
    schema.upgrade(db)
    with db.engine.connect() as conn:
        assert compare_metadata(MigrationContext.configure(conn, opts={"compare_type": True}), Base.metadata) == []
    db.dispose()
