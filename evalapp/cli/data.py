"""``evalapp init | import | agents | videos | annotator``: the instance's database, videos and people."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Optional

import click

from .rollout import agents_add_cmd
if TYPE_CHECKING:
    from ..store.db import Database
from .instance import Instance, _cfg, _db, _instance, echo_rows, login_link, say
from .server_url import link_base

EPILOG_INIT = "Example: evalapp init --tasks my_tasks.json"


def run_init(inst: Instance, task_files: tuple[Path, ...] = ()) -> str:
    from ..store.db import DatabaseError, safe_url
    from ..store.setup import init_db

    files = [*inst.config.get("TASK_FILES", []), *task_files]
    try:
        report = init_db(inst.db, files)  # a bad task file is a TaskFileError: the group reports it
    except DatabaseError as e:  # e.g. a database made outside the migrations, or a locked/read-only file
        raise click.ClickException(f"cannot create or upgrade the database {safe_url(inst.config['DATABASE_URL'])}: "
                                   f"{getattr(e, 'orig', None) or e}") from None
    return report.summary()


@click.command("init", epilog=EPILOG_INIT)
@click.option("--tasks", "task_files", multiple=True, type=click.Path(dir_okay=False, path_type=Path),
              help="A JSON file of your own tasks (same fields as evalapp/tasks/skillforge.json). Repeatable.")
@click.pass_context
def init_cmd(ctx: click.Context, task_files: tuple[Path, ...]) -> None:
    """Create or upgrade the database, load the tasks, create the study "default". Safe to re-run."""
    click.echo(run_init(_instance(ctx), task_files))


@click.command("import", epilog="Examples: evalapp import rollouts/  |  evalapp import a.mp4 --agent GROOT --task collect_wood")
@click.argument("path", type=click.Path(path_type=Path))
@click.option("--agent", default=None, help="Agent name (required for a single file; overrides the folder's).")
@click.option("--task", "task_id", default=None, help="Task id (required for a single file; overrides the folder's).")
@click.option("--no-transcode", is_flag=True,
              help="Reject files in another codec, size, frame rate or pixel format than the serving format "
                   "(H.264 640x360, 20 fps) instead of converting them.")
@click.pass_context
def import_cmd(ctx: click.Context, path: Path, agent: Optional[str], task_id: Optional[str], no_transcode: bool) -> None:
    """Import videos: one file, or a folder laid out <agent>/<task>/<file>.mp4|webm|mov.

    Files are probed, checked against the limits (64..1920 px per side, 1..600 s), re-encoded
    into the serving format (H.264 640x360, 20 fps, no metadata) and stored content-addressed;
    importing the same file again stores nothing new. A file that cannot be read or is outside
    the limits is rejected by name and the rest goes on. Exit status 1 when nothing could be stored
    and at least one file was rejected (or nothing was found at all).
    """
    from ..arena.imports import import_path

    report = import_path(_db(ctx), _cfg(ctx)["VIDEO_DIR"], path, agent=agent, task_id=task_id,
                         transcode=not no_transcode, progress=say)
    say(report.summary())
    if report.failed:
        raise click.exceptions.Exit(1)


# ---------------------------------------------------------------------------------------------- listings

@click.group("agents")
def agents_group() -> None:
    """Agents and their videos."""


agents_group.add_command(agents_add_cmd, "add")  # `evalapp agents add`: rollout agents (evalapp.rollout)


@agents_group.command("list")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table")
@click.pass_context
def agents_list_cmd(ctx: click.Context, fmt: str) -> None:
    """List agents with their kind, files (a groot-kind agent's checkpoint) and number of videos: the stored ones and
    the built-ins (the bundled GROOT, VPT(bc) and STEVE-1(visual), scripted, random, noop), stored or not yet."""
    from ..agents.registry import agent_listing

    echo_rows(agent_listing(_db(ctx)), fmt, ["id", "name", "kind", "builtin", "videos", "tasks", "files"],
              lambda r: {**r, "id": "-" if r["id"] is None else r["id"], "builtin": "yes" if r["builtin"] else "no",
                         "files": r["files"] or "-"})


@click.group("videos")
def videos_group() -> None:
    """The video store."""


VIDEO_COLUMNS = ["id", "agent", "task", "origin", "seed", "episode", "level", "success", "duration_s", "frames",
                 "width", "height", "codec", "size_bytes", "path"]


def video_cells(row: dict) -> dict:
    """A listing row as the table prints it: level as "level/max level", success as yes/no, and "-" for what
    nothing recorded (an imported file has no world seed nor programmatic outcome)."""
    cells = {k: ("-" if v is None else v) for k, v in row.items()}
    cells["level"] = "-" if row["level"] is None else f"{row['level']}/{row['max_level']}"
    cells["success"] = "-" if row["success"] is None else ("yes" if row["success"] else "no")
    return cells


@videos_group.command("list", epilog="Example: evalapp videos list --agent GROOT --task collect_wood --format json")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table")
@click.option("--agent", default=None, help="Only this agent's videos.")
@click.option("--task", "task_id", default=None, help="Only this task's videos.")
@click.pass_context
def videos_list_cmd(ctx: click.Context, fmt: str, agent: Optional[str], task_id: Optional[str]) -> None:
    """List stored videos: agent, task, origin, world seed, episode, programmatic level (of the task's top level)
    and success, duration, frames, size, codec, file. "-" (JSON: null) where nothing recorded it, as for an
    imported file. The JSON keys are listed in docs/app-data.md."""
    from ..arena.video_list import video_listing

    echo_rows(video_listing(_db(ctx), agent=agent, task=task_id).rows, fmt, VIDEO_COLUMNS, video_cells)



@videos_group.command("reformat", epilog="Example: evalapp videos reformat")
@click.pass_context
def videos_reformat_cmd(ctx: click.Context) -> None:
    """Re-encode every stored video that is not in the serving format (stored before it existed), so it is served
    again; ids, levels and judgments stay. Only videos in the one format are served (docs/app-data.md)."""
    from ..arena.reformat import reformat_videos

    report = reformat_videos(_db(ctx), _cfg(ctx)["VIDEO_DIR"], progress=say)
    say(report.summary())
    if report.failed:
        ctx.exit(1)

# ---------------------------------------------------------------------------------------------- annotators

@click.group("annotator")
def annotator_group() -> None:
    """Annotators (the people who judge)."""


def add_annotator(db: Database, name: str, is_admin: bool, url: str) -> str:
    from ..store.annotators import create_annotator

    _, token = create_annotator(db, name, is_admin)
    return login_link(url, token)


_URL_OPTION = click.option("--url", "url", default=None,
                           help="Base URL of the app for the link (default: the running server's address, "
                                "else http://127.0.0.1:5000).")


@annotator_group.command("add", epilog="Example: evalapp annotator add alice --url https://arena.example.org")
@click.argument("name")
@click.option("--admin", is_flag=True, help="May see leaderboards, exports and admin pages.")
@_URL_OPTION
@click.pass_context
def annotator_add_cmd(ctx: click.Context, name: str, admin: bool, url: Optional[str]) -> None:
    """Register an annotator and print their sign-in link (the token is shown only now)."""
    link = add_annotator(_db(ctx), name, admin, link_base(_cfg(ctx)["INSTANCE"], url))
    click.echo(f"{'admin' if admin else 'annotator'} {name!r} created; sign-in link (keep it private):")
    click.echo(link)


@annotator_group.command("link", epilog="Example: evalapp annotator link alice --url https://arena.example.org")
@click.argument("name")
@_URL_OPTION
@click.pass_context
def annotator_link_cmd(ctx: click.Context, name: str, url: Optional[str]) -> None:
    """Print a new sign-in link for an annotator (a lost or leaked link): the old link, every session opened with
    it and its Bearer token stop working at once."""
    from ..store.annotators import NoSuchAnnotator, new_token

    try:
        _, token = new_token(_db(ctx), name)
    except NoSuchAnnotator as e:  # the message says how to add one
        raise click.ClickException(f"{e}; `evalapp annotator add {name}` registers one") from None
    click.echo(f"new sign-in link for {name!r} (keep it private; the old one and its sessions no longer work):")
    click.echo(login_link(link_base(_cfg(ctx)["INSTANCE"], url), token))


@annotator_group.command("list", epilog="Example: evalapp annotator list --format json")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table", show_default=True)
@click.pass_context
def annotator_list_cmd(ctx: click.Context, fmt: str) -> None:
    """List annotators: admin or not, access (active, disabled, removed), excluded, judgments made."""
    from ..store.annotators import list_annotators

    echo_rows(list_annotators(_db(ctx)), fmt, ["id", "name", "is_admin", "access", "excluded", "judgments"])


@annotator_group.command("disable", epilog="Example: evalapp annotator disable alice")
@click.argument("name")
@click.pass_context
def annotator_disable_cmd(ctx: click.Context, name: str) -> None:
    """End an annotator's access now (their link, sessions and token); judgments are kept. `enable` undoes it."""
    from ..store.annotators import disable_annotator

    a = disable_annotator(_db(ctx), name)
    click.echo(f"{a.name!r} is disabled: their link, sessions and token no longer work; judgments kept")


@annotator_group.command("enable", epilog="Example: evalapp annotator enable alice --url https://arena.example.org")
@click.argument("name")
@_URL_OPTION
@click.pass_context
def annotator_enable_cmd(ctx: click.Context, name: str, url: Optional[str]) -> None:
    """Let a disabled annotator in again and print their new sign-in link (the old one stays dead)."""
    from ..store.annotators import enable_annotator

    a, token = enable_annotator(_db(ctx), name)
    click.echo(f"{a.name!r} is enabled; new sign-in link (keep it private):")
    click.echo(login_link(link_base(_cfg(ctx)["INSTANCE"], url), token))


@annotator_group.command("remove", epilog="Example: evalapp annotator remove alice")
@click.argument("name")
@click.pass_context
def annotator_remove_cmd(ctx: click.Context, name: str) -> None:
    """Remove an annotator for good: access ends now and cannot come back. Their judgments stay (in the
    leaderboards unless excluded, and in the exports under their name): the row is kept, marked removed."""
    from ..store.annotators import remove_annotator

    a = remove_annotator(_db(ctx), name)
    click.echo(f"{a.name!r} is removed: their link, sessions and token no longer work; judgments kept")


COMMANDS = (init_cmd, import_cmd, agents_group, videos_group, annotator_group)
