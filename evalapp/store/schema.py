"""Creating and upgrading the schema with Alembic, configured from code (no alembic.ini).

Why Alembic and not ``create_all``: instances live on across releases; a migration carries an
existing database (and its judgments) to the new schema. ``upgrade(db)`` runs through the app's
engine, so SQLite's pragmas hold during migrations too.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.config import Config
from alembic.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import inspect

from ..errors import Unavailable
from .db import Database
from .models import Base

MIGRATIONS_DIR = Path(__file__).with_name("migrations")


def alembic_config(db: Database) -> Config:
    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS_DIR))
    cfg.set_main_option("sqlalchemy.url", db.url.replace("%", "%%"))
    return cfg


class SchemaError(Unavailable):
    """A database whose tables were not made by these migrations and differ from the models."""


def upgrade(db: Database, revision: str = "head") -> None:
    """Create or upgrade the database to ``revision`` (default: the newest). Harmless when current.

    A database made with ``Base.metadata.create_all`` (no Alembic version, tables present) is
    adopted when its schema equals the models' (stamped at head); otherwise :class:`SchemaError`.
    """
    cfg = alembic_config(db)
    with db.engine.begin() as conn:
        cfg.attributes["connection"] = conn
        ctx = MigrationContext.configure(conn, opts={"compare_type": True})
        if ctx.get_current_revision() is None and inspect(conn).get_table_names():
            tables = set(inspect(conn).get_table_names())
            if tables & set(Base.metadata.tables):
                diff = compare_metadata(ctx, Base.metadata)
                if diff:
                    raise SchemaError(f"the database has tables not made by `evalapp init` that differ from the "
                                      f"models ({len(diff)} differences, first: {diff[0]!r}); use a fresh database")
                command.stamp(cfg, "head")
                return
        command.upgrade(cfg, revision)


def downgrade(db: Database, revision: str) -> None:
    cfg = alembic_config(db)
    with db.engine.begin() as conn:
        cfg.attributes["connection"] = conn
        command.downgrade(cfg, revision)


def current_revision(db: Database) -> Optional[str]:
    """The revision the database is at (None for an empty database)."""
    with db.engine.connect() as conn:
        return MigrationContext.configure(conn).get_current_revision()


def head_revision() -> str:
    return ScriptDirectory.from_config(alembic_config(Database("sqlite://"))).get_current_head()
