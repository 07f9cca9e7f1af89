"""The ``evalapp`` command: thin click wrappers over plain functions in ``evalapp.store`` & co.

Every command finds its instance the same way as the web app (``--instance`` or
``EVALAPP_INSTANCE``, else ``./instance``). Errors a user can cause (a bad file, an unknown task,
an uninitialised database) end as a one-line ``Error: ...`` naming the file and the problem,
never a traceback.
"""
from __future__ import annotations

import importlib
import json
import os
import sys
from pathlib import Path
from typing import Any, Mapping, Optional

import click
from flask import Flask
from flask.cli import ScriptInfo

from .store.db import Database

EPILOG_INIT = "Example: evalapp init --tasks my_tasks.json"


# ---------------------------------------------------------------------------------------------- plumbing

class Instance:
    """What a command works on: the instance's configuration and (opened on first use) its database."""

    def __init__(self, config: Mapping[str, Any], db: Optional[Database] = None, app: Optional[Flask] = None):
        self.config = config
        self.app = app  # only when given by a Flask test runner or made for serving
        self._db = db

    @property
    def db(self) -> Database:
        if self._db is None:
            url = self.config["DATABASE_URL"]
            try:
                self._db = Database(url)
            except Exception as e:  # noqa: BLE001 - a missing driver or a malformed URL
                raise click.ClickException(f"cannot open the database {_safe_url(url)}: {e}") from None
        return self._db

    def close(self) -> None:
        if self._db is not None and self.app is None:
            self._db.dispose()


def _safe_url(url: str) -> str:
    """The URL with any password masked (for messages)."""
    from .store.db import safe_url

    return safe_url(url)


def _instance(ctx: Optional[click.Context] = None) -> Instance:
    """This invocation's instance: the Flask test runner's app, or the instance folder's settings.

    Commands other than ``serve``/``up`` do not build the web app (they need neither Flask
    blueprints nor templates), so they work even while the web layer cannot be imported.
    """
    ctx = ctx or click.get_current_context()
    root = ctx.find_root()
    if "evalapp.instance" not in root.meta:
        if isinstance(root.obj, ScriptInfo):
            app = root.obj.load_app()
            inst = Instance(app.config, app.extensions["evalapp.db"], app)
        else:
            from . import config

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
        from . import create_app

        try:
            inst.app = create_app()
        except OSError as e:
            raise click.ClickException(f"cannot open the instance folder: {e}") from None
    return inst.app


def _db(ctx: Optional[click.Context] = None, require_schema: bool = True) -> Database:
    """The instance's :class:`Database`; with ``require_schema``, refuses an uninitialised one."""
    from .store import schema

    inst = _instance(ctx)
    db = inst.db
    if require_schema:
        try:
            current = schema.current_revision(db)
        except Exception as e:  # noqa: BLE001 - any driver error means "cannot open"
            raise click.ClickException(f"cannot open the database {_safe_url(inst.config['DATABASE_URL'])}: {e}") from None
        if current != schema.head_revision():
            state = "is empty" if current is None else f"is at revision {current}, not the newest"
            raise click.ClickException(
                f"the database {_safe_url(inst.config['DATABASE_URL'])} {state}; run `evalapp init` first")
    return db


def _cfg(ctx: Optional[click.Context] = None) -> Mapping[str, Any]:
    return _instance(ctx).config


def _base_url(host: str, port: int) -> str:
    shown = "127.0.0.1" if host in ("0.0.0.0", "") else host
    return f"http://{shown}:{port}"


def login_link(base_url: str, token: str) -> str:
    """The sign-in link for ``token`` (the web layer's ``/login/<token>`` route)."""
    return f"{base_url.rstrip('/')}/login/{token}"


def _echo_table(rows: list[dict], columns: list[str]) -> None:
    if not rows:
        click.echo("(none)")
        return
    widths = {c: max(len(c), *(len(str(r.get(c, ""))) for r in rows)) for c in columns}
    click.echo("  ".join(c.ljust(widths[c]) for c in columns))
    click.echo("  ".join("-" * widths[c] for c in columns))
    for r in rows:
        click.echo("  ".join(str(r.get(c, "")).ljust(widths[c]) for c in columns))


# ---------------------------------------------------------------------------------------------- the group

# Commands written in other packages, loaded only when asked for (the ratings and the world import
# NumPy/SciPy/numba, which `evalapp init` has no need to wait for). Absent packages are skipped.
LAZY_COMMANDS = {
    "ratings": ("evalapp.ratings.cli", "ratings_cmd"),
    "simulate": ("evalapp.ratings.cli", "simulate_cmd"),
    "sim": ("evalapp.sim.cli", "sim_group"),
    "rollout": ("evalapp.rollout.cli", "rollout_cmd"),
    "worker": ("evalapp.rollout.cli", "worker_cmd"),
    "references": ("evalapp.rollout.cli", "references_group"),
    "dataset": ("evalapp.rollout.dataset", "dataset_cmd"),
}


def _lazy_present(module: str) -> bool:
    rel = module.split(".", 1)[1].replace(".", "/") + ".py"
    return (Path(__file__).parent / rel).exists()


class _Group(click.Group):
    """The ``evalapp`` group: lazily loaded commands of other packages, and database trouble that no
    command expects (locked past the busy timeout, disk full, read-only file) as a one-line error."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        names = set(super().list_commands(ctx))
        names |= {n for n, (mod, _) in LAZY_COMMANDS.items() if _lazy_present(mod)}
        return sorted(names)

    def get_command(self, ctx: click.Context, name: str):  # noqa: ANN201
        cmd = super().get_command(ctx, name)
        if cmd is None and name in LAZY_COMMANDS:
            module, attr = LAZY_COMMANDS[name]
            try:
                cmd = getattr(importlib.import_module(module), attr)
            except (ImportError, AttributeError):  # that package is not there (yet)
                return None
        return cmd

    def invoke(self, ctx: click.Context):  # noqa: ANN201
        from .store.db import DatabaseUnavailable

        try:
            return super().invoke(ctx)
        except DatabaseUnavailable as e:
            raise click.ClickException(f"database error: {getattr(e, 'orig', None) or e}") from None


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--instance", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Instance folder (database, videos, secret key). Default: $EVALAPP_INSTANCE or ./instance.")
@click.pass_context
def main(ctx: click.Context, instance: Optional[Path]) -> None:
    """SkillForge Arena: blinded paired human evaluation of Minecraft agents.

    \b
    Quick start:
      evalapp up                      # init + demo videos + admin link + serve
      evalapp import videos/          # <agent>/<task>/<file>.mp4
      evalapp annotator add alice     # prints a sign-in link
      evalapp leaderboard --format markdown
    """
    if instance is not None:
        os.environ["EVALAPP_INSTANCE"] = str(instance.resolve())


# ---------------------------------------------------------------------------------------------- init

def run_init(inst: Instance, task_files: tuple[Path, ...] = ()) -> str:
    from .store.setup import init_db
    from .tasks import TaskFileError

    files = [*inst.config.get("TASK_FILES", []), *task_files]
    from .store.db import DatabaseError
    from .store.schema import SchemaError

    try:
        report = init_db(inst.db, files)
    except (TaskFileError, SchemaError) as e:
        raise click.ClickException(str(e)) from None
    except DatabaseError as e:  # e.g. a database made outside the migrations, or a locked/read-only file
        raise click.ClickException(f"cannot create or upgrade the database {_safe_url(inst.config['DATABASE_URL'])}: "
                                   f"{getattr(e, 'orig', None) or e}") from None
    return report.summary()


@main.command("init", epilog=EPILOG_INIT)
@click.option("--tasks", "task_files", multiple=True, type=click.Path(dir_okay=False, path_type=Path),
              help="A JSON file of your own tasks (same fields as evalapp/tasks/skillforge.json). Repeatable.")
@click.pass_context
def init_cmd(ctx: click.Context, task_files: tuple[Path, ...]) -> None:
    """Create or upgrade the database, load the tasks, create the study "default". Safe to re-run."""
    click.echo(run_init(_instance(ctx), task_files))


# ---------------------------------------------------------------------------------------------- import

@main.command("import", epilog="Examples: evalapp import rollouts/  |  evalapp import a.mp4 --agent GROOT --task collect_wood")
@click.argument("path", type=click.Path(path_type=Path))
@click.option("--agent", default=None, help="Agent name (required for a single file; overrides the folder's).")
@click.option("--task", "task_id", default=None, help="Task id (required for a single file; overrides the folder's).")
@click.option("--no-transcode", is_flag=True, help="Reject files Chromium cannot play instead of transcoding them to H.264.")
@click.pass_context
def import_cmd(ctx: click.Context, path: Path, agent: Optional[str], task_id: Optional[str], no_transcode: bool) -> None:
    """Import videos: one file, or a folder laid out <agent>/<task>/<file>.mp4|webm|mov.

    Files are probed, made playable (remuxed without metadata, or transcoded to H.264) and
    stored content-addressed; importing the same file again stores nothing new. An unreadable
    file is rejected by name and the rest goes on. Exit status 1 when nothing could be stored
    and at least one file was rejected (or nothing was found at all).
    """
    from .store.importer import ImportError_, import_path

    db = _db(ctx)
    try:
        report = import_path(db, _cfg(ctx)["VIDEO_DIR"], path, agent=agent, task_id=task_id,
                             transcode=not no_transcode, progress=lambda msg: click.echo(msg))
    except ImportError_ as e:
        raise click.ClickException(str(e)) from None
    click.echo(report.summary())
    if report.failed:
        raise click.exceptions.Exit(1)


# ---------------------------------------------------------------------------------------------- listings

@main.group("agents")
def agents_group() -> None:
    """Agents and their videos."""


if _lazy_present("evalapp.rollout.cli"):  # `evalapp agents add` (rollout agents); the module imports only click
    from .rollout.cli import agents_add_cmd

    agents_group.add_command(agents_add_cmd, "add")


@agents_group.command("list")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table")
@click.pass_context
def agents_list_cmd(ctx: click.Context, fmt: str) -> None:
    """List agents with their kind and number of videos."""
    from .store.catalog import list_agents

    rows = list_agents(_db(ctx))
    if fmt == "json":
        click.echo(json.dumps(rows, indent=2, default=str))
    else:
        _echo_table(rows, ["id", "name", "kind", "videos", "tasks"])


@main.group("videos")
def videos_group() -> None:
    """The video store."""


@videos_group.command("list")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table")
@click.option("--agent", default=None, help="Only this agent's videos.")
@click.option("--task", "task_id", default=None, help="Only this task's videos.")
@click.pass_context
def videos_list_cmd(ctx: click.Context, fmt: str, agent: Optional[str], task_id: Optional[str]) -> None:
    """List stored videos (agent, task, duration, frames, size, codec, file)."""
    from .store.catalog import list_videos

    rows = list_videos(_db(ctx), agent=agent, task_id=task_id)
    if fmt == "json":
        click.echo(json.dumps(rows, indent=2, default=str))
    else:
        _echo_table(rows, ["id", "agent", "task", "episode", "duration_s", "frames", "width", "height", "codec",
                           "size_bytes", "path"])


# ---------------------------------------------------------------------------------------------- annotators

@main.group("annotator")
def annotator_group() -> None:
    """Annotators (the people who judge)."""


def add_annotator(db, name: str, is_admin: bool, base_url: str) -> str:  # noqa: ANN001
    from .store.annotators import AnnotatorExists, create_annotator

    try:
        _, token = create_annotator(db, name, is_admin)
    except (AnnotatorExists, ValueError) as e:
        raise click.ClickException(str(e)) from None
    return login_link(base_url, token)


@annotator_group.command("add", epilog="Example: evalapp annotator add alice --url https://arena.example.org")
@click.argument("name")
@click.option("--admin", is_flag=True, help="May see leaderboards, exports and admin pages.")
@click.option("--url", "base_url", default=None, help="Base URL of the app for the link (default http://127.0.0.1:5000).")
@click.pass_context
def annotator_add_cmd(ctx: click.Context, name: str, admin: bool, base_url: Optional[str]) -> None:
    """Register an annotator and print their sign-in link (the token is shown only now)."""
    link = add_annotator(_db(ctx), name, admin, base_url or _base_url("127.0.0.1", 5000))
    click.echo(f"{'admin' if admin else 'annotator'} {name!r} created; sign-in link (keep it private):")
    click.echo(link)


@annotator_group.command("link", epilog="Example: evalapp annotator link alice --url https://arena.example.org")
@click.argument("name")
@click.option("--url", "base_url", default=None, help="Base URL of the app for the link (default http://127.0.0.1:5000).")
@click.pass_context
def annotator_link_cmd(ctx: click.Context, name: str, base_url: Optional[str]) -> None:
    """Print a new sign-in link for an annotator who lost theirs; their old link stops working."""
    from .store.annotators import new_token

    try:
        _, token = new_token(_db(ctx), name)
    except LookupError as e:
        raise click.ClickException(f"{e}; `evalapp annotator add {name}` registers one") from None
    click.echo(f"new sign-in link for {name!r} (keep it private; the old one no longer works):")
    click.echo(login_link(base_url or _base_url("127.0.0.1", 5000), token))


# ---------------------------------------------------------------------------------------------- studies

STUDY_COLUMNS = ["name", "open", "agents", "tasks", "scheduler", "ties", "levels", "repeats", "gold"]


def _study_row(d: dict) -> dict:
    return {"name": d["name"], "open": "yes" if d["active"] else "no",
            "agents": ",".join(d["agents"]) if d["agents"] is not None else "all",
            "tasks": f"{len(d['tasks'])} tasks" if d["tasks"] is not None else "all", "scheduler": d["scheduler"],
            "ties": "allowed" if d["allow_ties"] else "forced", "levels": "asked" if d["ask_levels"] else "",
            "repeats": f"{d['repeat_fraction']:g}", "gold": f"{d['gold_fraction']:g}"}


def _study_fields(agents, tasks, scheduler, ties, levels, repeat_fraction, gold_fraction, is_open) -> dict:
    """The options given (None = not given); ``all`` for agents or tasks means every one."""
    fields: dict[str, Any] = {}
    for key, v in (("agents", agents), ("tasks", tasks)):
        if v is not None:
            fields[key] = None if v.strip().lower() == "all" else v
    for key, v in (("scheduler", scheduler), ("allow_ties", ties), ("ask_levels", levels),
                   ("repeat_fraction", repeat_fraction), ("gold_fraction", gold_fraction), ("active", is_open)):
        if v is not None:
            fields[key] = v
    return fields


def _study_options(f):
    for opt in reversed([
        click.option("--agents", default=None, help="Comma-separated agent names, or 'all' (default: all)."),
        click.option("--tasks", default=None, help="Comma-separated task ids and/or group:NAME (e.g. group:build), or 'all'."),
        click.option("--scheduler", default=None, help="uniform (the paper's), balanced or active."),
        click.option("--ties/--no-ties", "ties", default=None, help="Allow ties (default: forced choice, as the paper)."),
        click.option("--levels/--no-levels", "levels", default=None, help="Also ask the rubric level each video reached."),
        click.option("--repeat-fraction", type=float, default=None, help="Share of pairs re-served (sides swapped) to measure agreement."),
        click.option("--gold-fraction", type=float, default=None, help="Share of pairs drawn from the gold pairs."),
    ]):
        f = opt(f)
    return f


@main.group("study")
def study_group() -> None:
    """Studies: which agents and tasks compete, and with which pair scheduler."""


@study_group.command("list")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table")
@click.pass_context
def study_list_cmd(ctx: click.Context, fmt: str) -> None:
    """List the studies (annotators judge the first open one unless their link names another)."""
    from .store.catalog import list_studies

    rows = list_studies(_db(ctx))
    if fmt == "json":
        click.echo(json.dumps(rows, indent=2))
    else:
        _echo_table([_study_row(r) for r in rows], STUDY_COLUMNS)


@study_group.command("create", epilog="Example: evalapp study create build-active --agents GROOT,STEVE-1,VPT(bc) "
                                       "--tasks group:build --scheduler active --repeat-fraction 0.1")
@click.argument("name")
@_study_options
@click.pass_context
def study_create_cmd(ctx: click.Context, name: str, **opts: Any) -> None:
    """Create a study (open for judging at once)."""
    from .store.studies import StudyError, create_study

    try:
        d = create_study(_db(ctx), name, **_study_fields(is_open=None, **opts))
    except StudyError as e:
        raise click.ClickException(str(e)) from None
    _echo_table([_study_row(d)], STUDY_COLUMNS)


@study_group.command("set", epilog="Examples: evalapp study set default --close  |  evalapp study set s1 --scheduler active")
@click.argument("name")
@_study_options
@click.option("--open/--close", "is_open", default=None, help="Open the study for judging, or close it.")
@click.pass_context
def study_set_cmd(ctx: click.Context, name: str, **opts: Any) -> None:
    """Change a study; judgments already made stay in it, new pairs follow the new settings."""
    from .store.studies import StudyError, update_study

    fields = _study_fields(**opts)
    if not fields:
        raise click.UsageError("nothing to change: give at least one option (see --help)")
    try:
        d = update_study(_db(ctx), name, **fields)
    except LookupError as e:
        raise click.ClickException(str(e.args[0] if e.args else e)) from None
    except StudyError as e:
        raise click.ClickException(str(e)) from None
    _echo_table([_study_row(d)], STUDY_COLUMNS)


# ---------------------------------------------------------------------------------------------- leaderboard

FORMATS = ["table", "json", "csv", "markdown", "latex"]


@main.command("leaderboard", epilog="Example: evalapp leaderboard --group build --format markdown")
@click.option("--study", default=None, help="Only this study's judgments (default: all studies).")
@click.option("--group", "group", default=None, help="Only tasks of this group (collect, explore, craft, tool, survive, build).")
@click.option("--anchor", default=None, help="Agent pinned at 1500 Elo (default: the instance's ANCHOR, VPT(bc)).")
@click.option("--bootstrap", default=1000, show_default=True, type=click.IntRange(0, 100_000),
              help="Bootstrap rounds for the Bradley-Terry intervals.")
@click.option("--include-excluded", is_flag=True, help="Also count judgments of annotators marked excluded.")
@click.option("--format", "fmt", type=click.Choice(FORMATS), default="table")
@click.pass_context
def leaderboard_cmd(ctx: click.Context, study: Optional[str], group: Optional[str], anchor: Optional[str],
                    bootstrap: int, include_excluded: bool, fmt: str) -> None:
    """Elo (K=8, anchored at 1500), TrueSkill and Bradley-Terry ratings from the judgments."""
    from .store.judgments import LeaderboardError, leaderboard

    cfg = _cfg(ctx)
    try:
        board = leaderboard(_db(ctx), study=study, group=group, anchor=anchor or cfg.get("ANCHOR", "VPT(bc)"),
                            bootstrap=bootstrap, include_excluded=include_excluded,
                            anchor_value=cfg.get("ANCHOR_RATING", 1500.0), elo_k=cfg.get("ELO_K", 8.0))
    except LeaderboardError as e:
        raise click.ClickException(str(e)) from None
    except ValueError as e:  # the rating code refusing its input: say so in one line
        raise click.ClickException(f"cannot compute the leaderboard: {e}") from None
    from .ratings.leaderboard import format_leaderboard

    if fmt == "json":
        click.echo(json.dumps(board, indent=2, default=str))
    else:
        click.echo(format_leaderboard(board, fmt), nl=False)


# ---------------------------------------------------------------------------------------------- export

@main.group("export")
def export_group() -> None:
    """De-blinded exports (for researchers)."""


@export_group.command("judgments", epilog="Example: evalapp export judgments --format jsonl --out judgments.jsonl")
@click.option("--format", "fmt", type=click.Choice(["csv", "jsonl"]), default="csv")
@click.option("--study", default=None, help="Only this study.")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None, help="File to write (default: stdout).")
@click.pass_context
def export_judgments_cmd(ctx: click.Context, fmt: str, study: Optional[str], out: Optional[Path]) -> None:
    """Every judgment in the order judged, with agents, task, videos, sides, outcome, levels, annotator, times."""
    from .store.judgments import LeaderboardError, export_judgments

    try:
        text = export_judgments(_db(ctx), fmt, study=study)
    except LeaderboardError as e:
        raise click.ClickException(str(e)) from None
    if out is None:
        click.echo(text, nl=False)
        return
    _write_text(out, text)
    click.echo(f"wrote {text.count(chr(10)) - (1 if fmt == 'csv' else 0)} judgments to {out}", err=True)


def _write_text(out: Path, text: str) -> None:
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{out.name}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, out)
    except OSError as e:
        raise click.ClickException(f"cannot write {out}: {e.strerror or e}") from None


# ---------------------------------------------------------------------------------------------- plots

@main.command("plot", epilog="Example: evalapp plot --out plots/")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True, help="Folder for the PNG files.")
@click.option("--study", default=None)
@click.option("--group", "group", default=None)
@click.pass_context
def plot_cmd(ctx: click.Context, out: Path, study: Optional[str], group: Optional[str]) -> None:
    """Write ratings.png, win_rates.png and elo_history.png (as on the /leaderboard page)."""
    from .plots import write_plots
    from .store.judgments import LeaderboardError

    try:
        paths = write_plots(_db(ctx), out, study=study, group=group, anchor=_cfg(ctx).get("ANCHOR", "VPT(bc)"))
    except LeaderboardError as e:
        raise click.ClickException(str(e)) from None
    except OSError as e:
        raise click.ClickException(f"cannot write plots to {out}: {e.strerror or e}") from None
    except ValueError as e:
        raise click.ClickException(f"cannot compute the leaderboard for the plots: {e}") from None
    for p in paths:
        click.echo(str(p))


# ---------------------------------------------------------------------------------------------- db

@main.group("db")
def db_group() -> None:
    """Database maintenance."""


@db_group.command("backup", epilog="Example: evalapp db backup backups/evalapp-$(date +%F).db")
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.pass_context
def db_backup_cmd(ctx: click.Context, file: Path) -> None:
    """Copy the SQLite database with SQLite's online backup (safe while the app is serving)."""
    from .store.backup import BackupError, backup_database

    url = _cfg(ctx)["DATABASE_URL"]
    try:
        pages = backup_database(url, file)
    except BackupError as e:
        raise click.ClickException(str(e)) from None
    click.echo(f"backed up {_safe_url(url)} to {file} ({pages} pages)")


# ---------------------------------------------------------------------------------------------- serving

def serve_app(app: Flask, host: str, port: int, threads: int = 8) -> None:
    import waitress

    from .store.judging import warm_up

    # Build the pair-serving caches (and an adaptive study's live ratings) before the first request.
    warmed = warm_up(app.extensions["evalapp.db"])
    if warmed:
        click.echo(f"warmed pair serving for: {', '.join(warmed)}")
    click.echo(f"serving on {_base_url(host, port)} (waitress, {threads} threads; Ctrl+C stops)")
    waitress.serve(app, host=host, port=port, threads=threads, ident="evalapp")


@main.command("serve", epilog="Example: evalapp serve --host 0.0.0.0 --port 8080")
@click.option("--host", default="127.0.0.1", show_default=True)
@click.option("--port", default=5000, show_default=True, type=click.IntRange(1, 65535))
@click.option("--threads", default=8, show_default=True, type=click.IntRange(1, 256))
@click.pass_context
def serve_cmd(ctx: click.Context, host: str, port: int, threads: int) -> None:
    """Serve the app with waitress (a production WSGI server)."""
    _db(ctx)
    serve_app(_app(ctx), host, port, threads)


def make_demo(inst: Instance, progress=None) -> str:  # noqa: ANN001
    from .demo import make_and_import_demo

    report = make_and_import_demo(inst.db, inst.config["VIDEO_DIR"], Path(inst.config["INSTANCE"]) / "demo-src",
                                  progress=progress)
    return report.summary()


@main.command("demo")
@click.pass_context
def demo_cmd(ctx: click.Context) -> None:
    """Make the demo videos (synthetic, labelled DEMO DATA) and import them through the real import path."""
    _db(ctx)
    click.echo(make_demo(_instance(ctx), progress=click.echo))


def admin_link(db: Database, base_url: str) -> str:
    """A working admin sign-in link: the admin "admin" gets a fresh token (the previous start's link stops
    working) or is created on the first start. Tokens are stored hashed, so an old one cannot be shown again."""
    from .store.annotators import AnnotatorExists, create_annotator, new_token

    try:
        _, token = create_annotator(db, "admin", True)
    except AnnotatorExists:
        try:
            _, token = new_token(db, "admin", admin_only=True)
        except LookupError:  # someone named a non-admin annotator "admin"
            raise click.ClickException("the annotator 'admin' is not an admin; add one with "
                                       "`evalapp annotator add NAME --admin` and sign in with its link") from None
    return login_link(base_url, token)


@main.command("up", epilog="Example: evalapp up --port 8080")
@click.option("--host", default="127.0.0.1", show_default=True)
@click.option("--port", default=5000, show_default=True, type=click.IntRange(1, 65535))
@click.option("--no-serve", is_flag=True, help="Prepare everything and print the link, but do not serve.")
@click.pass_context
def up_cmd(ctx: click.Context, host: str, port: int, no_serve: bool) -> None:
    """Init, make demo videos if there are none, print an admin sign-in link, serve. (`make run`.)"""
    from .store.catalog import count_videos

    inst = _instance(ctx)
    click.echo(run_init(inst))
    if count_videos(inst.db) == 0:
        try:  # real rollouts in the embedded world (evalapp.rollout); the synthetic set if that cannot run
            from .rollout.demo import ensure_demo

            click.echo(ensure_demo(inst.db, inst.config, echo=click.echo))
        except Exception as e:  # noqa: BLE001 - any failure of the world/rollout stack: fall back, say why
            click.echo(f"embedded-world demo unavailable ({type(e).__name__}: {e}); "
                       "making demo videos (synthetic, labelled DEMO DATA) ...")
            click.echo(make_demo(inst))
    click.echo("admin sign-in link (keep it private):")
    click.echo(admin_link(inst.db, _base_url(host, port)))
    if not no_serve:
        from .rollout.demo import start_worker, stop_worker

        worker = start_worker(inst.config["INSTANCE"])  # runs the jobs started on /admin/jobs
        try:
            serve_app(_app(ctx), host, port)
        finally:
            stop_worker(worker)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
