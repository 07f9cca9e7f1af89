"""``evalapp study list | create | set``: which agents and tasks compete, and with which pair scheduler."""
from __future__ import annotations

from typing import Any, Callable, Optional

import click

from .params import DecimalNumber
from .instance import _db, echo_rows, echo_table

STUDY_COLUMNS = ["name", "open", "agents", "tasks", "length", "scheduler", "ties", "levels", "repeats", "gold",
                 "public", "quota", "cap", "watch"]


def _study_row(d: dict) -> dict:
    return {"name": d["name"], "open": "yes" if d["active"] else "no",
            "agents": ",".join(d["agents"]) if d["agents"] is not None else "all",
            "tasks": f"{len(d['tasks'])} tasks" if d["tasks"] is not None else "all", "length": d["length"],
            "scheduler": d["scheduler"],
            "ties": "allowed" if d["allow_ties"] else "forced", "levels": "asked" if d["ask_levels"] else "",
            "repeats": f"{d['repeat_fraction']:g}", "gold": f"{d['gold_fraction']:g}",
            "public": "yes" if d["public"] else "no", "quota": d["quota"] or "", "cap": d["daily_cap"] or "",
            "watch": d["min_watch"],
            "serves": "" if "serving" not in d else (f"{d['serving']['tasks']} task"
                                                       f"{'' if d['serving']['tasks'] == 1 else 's'}"
                                                       if d["serving"]["tasks"] else "nothing")}


def _study_fields(agents: Optional[str], tasks: Optional[str], scheduler: Optional[str], ties: Optional[bool],
                  levels: Optional[bool], repeat_fraction: Optional[float], gold_fraction: Optional[float],
                  is_open: Optional[bool], length: Optional[str] = None, **crowd: Any) -> dict:
    """The options given (None = not given); ``all`` for agents or tasks means every one."""
    fields: dict[str, Any] = {k: v for k, v in crowd.items() if v is not None}
    for key, v in (("agents", agents), ("tasks", tasks)):
        if v is not None:
            fields[key] = None if v.strip().lower() == "all" else v
    for key, v in (("scheduler", scheduler), ("allow_ties", ties), ("ask_levels", levels),
                   ("repeat_fraction", repeat_fraction), ("gold_fraction", gold_fraction), ("active", is_open),
                   ("length_rules", length)):
        if v is not None:
            fields[key] = v
    return fields


def _study_options(f: Callable) -> Callable:
    for opt in reversed([
        click.option("--agents", default=None, help="Comma-separated agent names, or 'all' (default: all)."),
        click.option("--tasks", default=None, help="Comma-separated task ids and/or group:NAME (e.g. group:build), or 'all'."),
        click.option("--scheduler", default=None, help="uniform (the paper's), balanced or active."),
        click.option("--length", default=None,
                     help="Videos of different lengths: pad (default: the shorter holds its last frame, marked "
                          "'episode ended'), trim (both at the shorter's length) or equal (only the judged length); "
                          "per task: pad,collect_wood=trim."),
        click.option("--ties/--no-ties", "ties", default=None, help="Allow ties (default: forced choice, as the paper)."),
        click.option("--levels/--no-levels", "levels", default=None, help="Also ask the rubric level each video reached."),
        click.option("--repeat-fraction", type=DecimalNumber(0, 1), default=None, help="Share of pairs re-served (sides swapped) to measure agreement."),
        click.option("--gold-fraction", type=DecimalNumber(0, 1), default=None, help="Share of pairs drawn from the gold pairs."),
        *CROWD_OPTIONS,
    ]):
        f = opt(f)
    return f


CROWD_OPTIONS = [
    click.option("--public/--private", "public", default=None,
                 help="Open the study to its public link (`evalapp study link NAME`) for a crowd platform."),
    click.option("--participant-params", default=None,
                 help="Query parameter names: participant,study,session (default PROLIFIC_PID,STUDY_ID,SESSION_ID)."),
    click.option("--quota", default=None, help="Judgments per participant; the completion code is shown after."),
    click.option("--daily-cap", default=None, help="Judgments per annotator per UTC day (empty: no cap)."),
    click.option("--min-watch", default=None, help="SECONDS since the pair was served, or PERCENT% of both videos."),
    click.option("--completion-code", default=None, help="The code shown once the quota is met."),
    click.option("--completion-url", default=None, help="Where a participant is sent once the quota is met."),
    click.option("--places", default=None,
                 help="At most N participants (Prolific's places); the next one is told the study is full."),
    click.option("--return-url", default=None,
                 help="Where a participant who finds the study full is sent back to (the platform's return URL)."),
    click.option("--instructions", default=None, help="The text of the instructions page (before the first pair)."),
    click.option("--require-desktop/--any-device", "require_desktop", default=None,
                 help="Tell phone and tablet participants, before they start, that a desktop is needed."),
    click.option("--both-bad/--no-both-bad", "allow_both_bad", default=None, help="Offer a 'both bad' answer."),
    click.option("--criteria", default=None,
                 help="Comma-separated per-criterion questions, each answered left/right/same ('' for none)."),
    click.option("--reason/--no-reason", "ask_reason", default=None, help="Ask a written reason with each vote."),
]


@click.group("study")
def study_group() -> None:
    """Studies: which agents and tasks compete, and with which pair scheduler."""


@study_group.command("list")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table")
@click.pass_context
def study_list_cmd(ctx: click.Context, fmt: str) -> None:
    """List the studies (annotators judge the first open one unless their link names another)."""
    from ..arena.studies import list_studies

    studies = list_studies(_db(ctx), serving=True)
    echo_rows(studies, fmt, STUDY_COLUMNS + ["serves"], _study_row)
    if fmt == "table":
        for d in studies:
            if d["serving"]["gaps"] or not d["serving"]["tasks"]:
                click.echo(f"{d['name']}: {d['serving']['message']}")


@study_group.command("create", epilog="Example: evalapp study create build-active "
                                       "--agents 'GROOT,STEVE-1(visual),VPT(bc)' --tasks group:build "
                                       "--scheduler active --repeat-fraction 0.1 --length pad")
@click.argument("name")
@_study_options
@click.pass_context
def study_create_cmd(ctx: click.Context, name: str, **opts: Any) -> None:
    """Create a study (open for judging at once)."""
    from ..arena.studies import create_study

    d = create_study(_db(ctx), name, **_study_fields(is_open=None, **opts))
    echo_table([_study_row(d)], STUDY_COLUMNS)


@study_group.command("set", epilog="Examples: evalapp study set default --close  |  evalapp study set s1 --scheduler active")
@click.argument("name")
@_study_options
@click.option("--open/--close", "is_open", default=None, help="Open the study for judging, or close it.")
@click.pass_context
def study_set_cmd(ctx: click.Context, name: str, **opts: Any) -> None:
    """Change a study; judgments already made stay in it, new pairs follow the new settings."""
    from ..arena.studies import update_study

    fields = _study_fields(**opts)
    if not fields:
        raise click.UsageError("nothing to change: give at least one option (see --help)")
    echo_table([_study_row(update_study(_db(ctx), name, **fields))], STUDY_COLUMNS)


@study_group.command("link", epilog="Example: evalapp study link crowd-1 --url https://arena.example.org")
@click.argument("name")
@click.option("--url", "base", default=None,
              help="The address the app is served at (default: the running server's, else http://127.0.0.1:5000).")
@click.pass_context
def study_link_cmd(ctx: click.Context, name: str, base: Optional[str]) -> None:
    """Print the study's public link for a crowd platform (its id parameters as placeholders)."""
    from ..arena.crowd import public_link

    from .instance import _cfg
    from .server_url import link_base

    click.echo(public_link(_db(ctx), name, link_base(_cfg(ctx)["INSTANCE"], base)))


COMMANDS = (study_group,)
