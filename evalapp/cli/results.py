"""``evalapp leaderboard | export | plot | db backup``: what the judgments say, and keeping them safe."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import click

from .params import WholeNumber
from .instance import _cfg, _db, echo_or_write

FORMATS = ["table", "json", "csv", "markdown", "latex"]


@click.command("leaderboard", epilog="Example: evalapp leaderboard --group build --format markdown")
@click.option("--study", default=None, help="Only this study's judgments (default: all studies).")
@click.option("--group", "group", default=None, help="Only tasks of this group (collect, explore, craft, tool, survive, build).")
@click.option("--anchor", default=None, help="Agent pinned at 1500 Elo (default: the instance's ANCHOR, VPT(bc)).")
@click.option("--bootstrap", default=1000, show_default=True, type=WholeNumber(0, 100_000),
              help="Bootstrap rounds for the Bradley-Terry intervals.")
@click.option("--elo-orders", default=100, show_default=True, type=WholeNumber(0, 100_000),
              help="Random orders of the judgments for the Elo over orders (median and 95% range; 0: none).")
@click.option("--include-excluded", is_flag=True, help="Also count judgments of annotators marked excluded.")
@click.option("--ties", default="half", show_default=True, type=click.Choice(["half", "davidson"]),
              help="How BT counts a tie: half a win, or the Davidson model (a tie parameter nu, reported).")
@click.option("--style-control", is_flag=True,
              help="Also fit BT with covariates (side, length difference, ended early, seed difficulty): "
                   "controlled ratings and each covariate's coefficient.")
@click.option("--format", "fmt", type=click.Choice(FORMATS), default="table")
@click.option("--columns", default=None,
              help="Comma-separated columns to print, or 'all' (default: all; latex: name,elo,bt,bt_ci_low,"
                   "bt_ci_high,games,win_rate, what fits a paper's column).")
@click.pass_context
def leaderboard_cmd(ctx: click.Context, study: Optional[str], group: Optional[str], anchor: Optional[str],
                    bootstrap: int, elo_orders: int, include_excluded: bool, ties: str, style_control: bool,
                    fmt: str, columns: Optional[str]) -> None:
    """Elo (K=8, anchored at 1500) with its median and 95% range over random orders, TrueSkill and
    Bradley-Terry ratings (intervals anchored in every bootstrap round) from the judgments."""
    from ..arena.leaderboards import leaderboard
    from ..ratings.formats import parse_columns
    from ..ratings.leaderboard import format_leaderboard

    try:
        keys = parse_columns(columns, fmt)
    except ValueError as e:
        raise click.ClickException(str(e)) from None
    cfg = _cfg(ctx)
    try:
        board = leaderboard(_db(ctx), study=study, group=group, anchor=anchor or cfg.get("ANCHOR", "VPT(bc)"),
                            bootstrap=bootstrap, include_excluded=include_excluded,
                            anchor_value=cfg.get("ANCHOR_RATING", 1500.0), elo_k=cfg.get("ELO_K", 8.0),
                            elo_orders=elo_orders, ties=ties, style_control=style_control)
    except ValueError as e:  # the rating code refusing its input: say so in one line
        raise click.ClickException(f"cannot compute the leaderboard: {e}") from None
    if fmt == "json":
        click.echo(json.dumps(board, indent=2, default=str))
    else:
        click.echo(format_leaderboard(board, fmt, keys if columns else None), nl=False)  # None: the board's own


@click.group("export")
def export_group() -> None:
    """De-blinded exports (for researchers)."""


@export_group.command("judgments", epilog="Example: evalapp export judgments --format jsonl --out judgments.jsonl")
@click.option("--format", "fmt", type=click.Choice(["csv", "jsonl"]), default="csv")
@click.option("--study", default=None, help="Only this study.")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None, help="File to write (default: stdout).")
@click.pass_context
def export_judgments_cmd(ctx: click.Context, fmt: str, study: Optional[str], out: Optional[Path]) -> None:
    """Every judgment in the order judged, with agents, task, videos, sides, outcome, levels, annotator, times."""
    from ..arena.exports import export_judgments

    text = export_judgments(_db(ctx), fmt, study=study)
    echo_or_write(text, out, f"wrote {text.count(chr(10)) - (1 if fmt == 'csv' else 0)} judgments to {out}")


@export_group.command("annotators", epilog="Example: evalapp export annotators --study crowd-1 --format csv --out pay.csv")
@click.option("--study", required=True, help="The study whose annotators to list.")
@click.option("--format", "fmt", type=click.Choice(["csv", "json"]), default="csv")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None, help="File to write (default: stdout).")
@click.pass_context
def export_annotators_cmd(ctx: click.Context, study: str, fmt: str, out: Optional[Path]) -> None:
    """For paying a study's annotators: participant id, judgments, time spent, median seconds per judgment, gold
    accuracy, flags, excluded, completion code given."""
    from ..arena.payments import export_annotators

    echo_or_write(export_annotators(_db(ctx), study, fmt), out, f"wrote the annotators of {study} to {out}")


@export_group.command("rollouts", epilog="Example: evalapp export rollouts --format minestudio --out trajectories/")
@click.option("--format", "fmt", type=click.Choice(["minestudio"]), default="minestudio",
              help="minestudio: MineStudio v2 trajectories (minestudio.trajectory schema 1), one attempt per video.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Folder to write into (the run goes to OUT/evalapp-rollouts/).")
@click.option("--agent", default=None, help="Only this agent's rollouts.")
@click.option("--task", "task_id", default=None, help="Only this task's rollouts.")
@click.pass_context
def export_rollouts_cmd(ctx: click.Context, fmt: str, out: Path, agent: Optional[str], task_id: Optional[str]) -> None:
    """Rollout videos with their actions, task, policy, world seed, outcome and hashes, as MineStudio v2
    trajectories that `evalapp import` reads back."""
    from ..arena.trajectory_export import export_rollouts_minestudio

    click.echo(export_rollouts_minestudio(_db(ctx), _cfg(ctx)["VIDEO_DIR"], out, agent=agent, task=task_id).summary())


@click.command("plot", epilog="Example: evalapp plot --out plots/")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True, help="Folder for the PNG files.")
@click.option("--study", default=None)
@click.option("--group", "group", default=None)
@click.pass_context
def plot_cmd(ctx: click.Context, out: Path, study: Optional[str], group: Optional[str]) -> None:
    """Write ratings.png, win_rates.png and elo_history.png (as on the /leaderboard page)."""
    from ..plots import write_plots

    try:
        paths = write_plots(_db(ctx), out, study=study, group=group, anchor=_cfg(ctx).get("ANCHOR", "VPT(bc)"))
    except OSError as e:
        raise click.ClickException(f"cannot write plots to {out}: {e.strerror or e}") from None
    except ValueError as e:
        raise click.ClickException(f"cannot compute the leaderboard for the plots: {e}") from None
    for p in paths:
        click.echo(str(p))


@click.group("db")
def db_group() -> None:
    """Database maintenance."""


@db_group.command("backup", epilog="Example: evalapp db backup backups/evalapp-$(date +%F).db")
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.pass_context
def db_backup_cmd(ctx: click.Context, file: Path) -> None:
    """Copy the database while the app is serving: SQLite's online backup, or pg_dump's custom format on
    PostgreSQL (restore with pg_restore)."""
    from ..store.backup import backup_database
    from ..store.db import safe_url

    url = _cfg(ctx)["DATABASE_URL"]
    written = backup_database(url, file)
    click.echo(f"backed up {safe_url(url)} to {file} ({written})")


COMMANDS = (leaderboard_cmd, export_group, plot_cmd, db_group)
