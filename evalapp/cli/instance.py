"""What every ``evalapp`` command works on: the instance (``--instance`` or ``EVALAPP_INSTANCE``, else
``./instance``), its configuration and (opened on first use) its database; and small output helpers."""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional

import click

from ..formats.escape import terminal_text

if TYPE_CHECKING:  # Flask and SQLAlchemy load when a command uses them, not for `evalapp --help`
    from flask import Flask

    from ..store.db import Database


class Instance:
    """What a command works on: the instance's configuration and (opened on first use) its database."""

    def __init__(self, config: Mapping[str, Any], db: Optional[Database] = None, app: Optional[Flask] = None):
        self.config = config
        self.app = app  # only when given by a Flask test runner or made for serving
        self._db = db

    @property
    def db(self) -> Database:
        if self._db is None:
            from ..store.db import Database, safe_url

            url = self.config["DATABASE_URL"]
            try:
                self._db = Database(url)
            except Exception as e:  # noqa: BLE001 - a missing driver or a malformed URL
                raise click.ClickException(f"cannot open the database {safe_url(url)}: {e}") from None
        return self._db

    def close(self) -> None:
        if self._db is not None and self.app is None:
            self._db.dispose()


def _instance(ctx: Optional[click.Context] = None) -> Instance:
    """This invocation's instance: the Flask test runner's app, or the instance folder's settings.

    Commands other than ``serve``/``up`` do not build the web app (they need neither Flask
    blueprints nor templates).
    """
    ctx = ctx or click.get_current_context()
    root = ctx.find_root()
    if "evalapp.instance" not in root.meta:
        runner = sys.modules.get("flask.cli")  # only a Flask test runner (which has loaded Flask) passes one
        if runner is not None and isinstance(root.obj, runner.ScriptInfo):
            app = root.obj.load_app()
            inst = Instance(app.config, app.extensions["evalapp.db"], app)
        else:
            from .. import config

            folder = config.instance_path()
            cfg = config.default_config(folder)
            try:
                Path(cfg["VIDEO_DIR"]).mkdir(parents=True, exist_ok=True)
            except OSError as e:
                raise click.ClickException(f"cannot create the instance folder {folder}: {e.strerror or e}") from None
            inst = Instance(cfg)
        root.meta["evalapp.instance"] = inst
        root.call_on_close(inst.close)
    return root.meta["evalapp.instance"]


def _app(ctx: Optional[click.Context] = None) -> Flask:
    """The Flask app (for serving): the runner's, or one made from the instance folder."""
    inst = _instance(ctx)
    if inst.app is None:
        from .. import create_app

        try:
            inst.app = create_app()
        except OSError as e:
            raise click.ClickException(f"cannot open the instance folder: {e}") from None
    return inst.app


def _db(ctx: Optional[click.Context] = None, require_schema: bool = True) -> Database:
    """The instance's :class:`Database`; with ``require_schema``, refuses an uninitialised one."""
    from ..store import schema
    from ..store.db import safe_url

    inst = _instance(ctx)
    db = inst.db
    if require_schema:
        url = safe_url(inst.config["DATABASE_URL"])
        try:
            current = schema.current_revision(db)
        except Exception as e:  # noqa: BLE001 - any driver error means "cannot open"
            raise click.ClickException(f"cannot open the database {url}: {e}") from None
        if current != schema.head_revision():
            state = "is empty" if current is None else f"is at revision {current}, not the newest"
            raise click.ClickException(f"the database {url} {state}; run `evalapp init` first")
    return db


def _cfg(ctx: Optional[click.Context] = None) -> Mapping[str, Any]:
    return _instance(ctx).config


def base_url(host: str, port: int) -> str:
    shown = "127.0.0.1" if host in ("0.0.0.0", "") else host
    return f"http://{shown}:{port}"


def login_link(url: str, token: str) -> str:
    """The sign-in link for ``token`` (the web layer's ``/login/<token>`` route)."""
    return f"{url.rstrip('/')}/login/{token}"


def say(message: object, err: bool = False) -> None:
    """A message for the person at the terminal: names it quotes (files, studies, annotators) cannot carry a
    control or bidirectional character to the screen (:func:`evalapp.formats.escape.terminal_text`)."""
    click.echo(terminal_text(str(message)), err=err)


def echo_table(rows: list[dict], columns: list[str]) -> None:
    if not rows:
        click.echo("(none)")
        return
    cells = [{c: terminal_text(str(r.get(c, ""))) for c in columns} for r in rows]
    widths = {c: max(len(c), *(len(r[c]) for r in cells)) for c in columns}
    click.echo("  ".join(c.ljust(widths[c]) for c in columns))
    click.echo("  ".join("-" * widths[c] for c in columns))
    for r in cells:
        click.echo("  ".join(r[c].ljust(widths[c]) for c in columns))


def echo_rows(rows: list[dict], fmt: str, columns: list[str], table_row: Callable[[dict], dict] = dict) -> None:
    """A listing as JSON (``fmt == "json"``: the rows as they are) or as a table of ``columns``."""
    if fmt == "json":
        click.echo(json.dumps(rows, indent=2, default=str))
    else:
        echo_table([table_row(r) for r in rows], columns)


def write_text(out: Path, text: str) -> None:
    """Write ``text`` to ``out`` atomically (a temp file beside it, then a rename)."""
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{out.name}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, out)
    except OSError as e:
        raise click.ClickException(f"cannot write {out}: {e.strerror or e}") from None


def echo_or_write(text: str, out: Optional[Path], wrote: str) -> None:
    """``text`` on stdout, or written to the file ``out`` (as :func:`write_text` does) with ``wrote`` on stderr."""
    if out is None:
        click.echo(text, nl=False)
        return
    write_text(out, text)
    say(wrote, err=True)
