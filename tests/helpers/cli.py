"""Helpers for the command-line tests: running a command through the ``evalapp`` group (``run``), the database of an
instance folder (tests/cli/conftest.py's ``inst``), and every command of the group."""
from __future__ import annotations

import os

import click
from click.testing import CliRunner

from evalapp.cli import main
from evalapp.store.db import Database


def run(*args, ok=True):
    res = CliRunner().invoke(main, list(args), catch_exceptions=False)
    assert "Traceback" not in res.output
    if ok is True:
        assert res.exit_code == 0, res.output
    elif ok is False:
        assert res.exit_code != 0, res.output
    return res


def instance_db(inst):
    """The Database the commands of ``inst`` open."""
    return Database(os.environ.get("EVALAPP_DATABASE_URL") or f"sqlite:///{inst / 'evalapp.db'}")


def commands(group: click.Group, path: tuple[str, ...] = ()):
    """(path of names, command) of every command under ``group``, nested groups and lazily loaded ones included."""
    ctx = click.Context(group)
    for name in group.list_commands(ctx):
        cmd = group.get_command(ctx, name)
        if isinstance(cmd, click.Group):
            yield from commands(cmd, path + (name,))
        else:
            yield path + (name,), cmd
