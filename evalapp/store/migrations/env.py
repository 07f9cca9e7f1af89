"""Alembic environment, configured from code (``evalapp.store.schema``), no alembic.ini.

The caller passes an open connection in ``config.attributes["connection"]`` (so migrations run
through the app's engine with its SQLite pragmas); otherwise ``sqlalchemy.url`` is used.
Batch mode (``render_as_batch``) because SQLite cannot ALTER most things in place.
"""
from __future__ import annotations

from alembic import context
from sqlalchemy import Connection, create_engine

from evalapp.store.models import Base

config = context.config
target_metadata = Base.metadata


def _run(connection: Connection) -> None:
    context.configure(connection=connection, target_metadata=target_metadata, render_as_batch=True,
                      compare_type=True)
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_offline() -> None:
    context.configure(url=config.get_main_option("sqlalchemy.url"), target_metadata=target_metadata,
                      literal_binds=True, render_as_batch=True)
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    connection = config.attributes.get("connection")
    if connection is not None:
        _run(connection)
        return
    engine = create_engine(config.get_main_option("sqlalchemy.url"))
    try:
        with engine.connect() as conn:
            _run(conn)
    finally:
        engine.dispose()


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
