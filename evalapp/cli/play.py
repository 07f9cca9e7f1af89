"""``evalapp play allow | revoke | list``: who may play the embedded world on /play (admins always may)."""
from __future__ import annotations

import click

from .instance import _db, echo_rows


@click.group("play")
def play_group() -> None:
    """Who may play tasks on /play (the episodes become HUMAN videos or GROOT reference videos)."""


@play_group.command("allow", epilog="Example: evalapp play allow alice")
@click.argument("name")
@click.pass_context
def allow_cmd(ctx: click.Context, name: str) -> None:
    """Allow the annotator NAME to play on /play."""
    from ..store.play_permissions import set_play_permission

    changed = set_play_permission(_db(ctx), name, True, granted_by="cli")
    click.echo(f"{name} may play" + ("" if changed else " (already allowed)"))


@play_group.command("revoke", epilog="Example: evalapp play revoke alice")
@click.argument("name")
@click.pass_context
def revoke_cmd(ctx: click.Context, name: str) -> None:
    """Stop allowing the annotator NAME to play (an admin still may)."""
    from ..store.play_permissions import set_play_permission

    changed = set_play_permission(_db(ctx), name, False)
    click.echo(f"{name} may no longer play" + ("" if changed else " (was not allowed)"))


@play_group.command("list")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table")
@click.pass_context
def list_cmd(ctx: click.Context, fmt: str) -> None:
    """Every annotator and whether they may play (admin, allowed, or no)."""
    from ..store.play_permissions import players

    echo_rows(players(_db(ctx)), fmt, ["name", "may_play", "why"])


COMMANDS = (play_group,)
