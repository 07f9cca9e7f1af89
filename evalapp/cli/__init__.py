"""The ``evalapp`` command: thin click wrappers over plain functions in ``evalapp.arena`` and ``evalapp.store``.

Every command finds its instance the same way as the web app (``--instance`` or ``EVALAPP_INSTANCE``, else
``./instance``; :mod:`evalapp.cli.instance`). Errors a user can cause (a bad file, an unknown task or study, an
uninitialised database) end as a one-line ``Error: ...`` and exit status 1, never a traceback: every
:class:`evalapp.errors.EvalappError` a command lets through is turned into that by the group
(:class:`ArenaGroup`), so commands carry no try/except of their own for them.

Commands by group: :mod:`~evalapp.cli.data` (init, import, agents, videos, annotator), :mod:`~evalapp.cli.studies`
(study), :mod:`~evalapp.cli.results` (leaderboard, export, plot, db), :mod:`~evalapp.cli.serving` (serve, up);
:mod:`~evalapp.cli.ratings` (ratings, simulate), :mod:`~evalapp.cli.sim` (sim ...) and :mod:`~evalapp.cli.rollout`
(rollout, worker, references, agents add) are loaded when asked for; click parameter types are in
:mod:`~evalapp.cli.params`.
"""
from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path
from typing import Optional

import click

from ..errors import EvalappError
from ..formats.escape import terminal_text
from . import data, play, results, serving, studies
from .instance import Instance, _cfg, _db, _instance, login_link

__all__ = ["main", "ArenaGroup", "Instance", "login_link", "_cfg", "_db", "_instance"]

# Commands loaded only when asked for (the ratings and the world import
# NumPy/SciPy/numba, which `evalapp init` has no need to wait for), with the line `evalapp --help` shows for each,
# so that listing them loads none (tests/cli/test_cli_startup.py checks each line against its command's own).
LAZY_COMMANDS = {
    "ratings": ("evalapp.cli.ratings", "ratings_cmd", "Leaderboard (Elo, Elo over random orders, TrueSkill, "
                "Bradley-Terry with anchored intervals) from a judgments FILE (CSV or JSONL)."),
    "simulate": ("evalapp.cli.ratings", "simulate_cmd", "Simulated studies with known Bradley-Terry strengths "
                 "through the real scheduler and rating code."),
    "sim": ("evalapp.cli.sim", "sim_group", "The embedded SkillForge world: record episodes, draw a contact sheet, "
            "benchmark."),
    "rollout": ("evalapp.cli.rollout", "rollout_cmd", "Run agents on SkillForge tasks in the embedded world and "
                "register the H.264 videos."),
    "worker": ("evalapp.cli.rollout", "worker_cmd", "Run rollout jobs started from the admin page (and resume those "
               "a stopped worker left running)."),
    "references": ("evalapp.cli.rollout", "references_group", "Reference videos GROOT is conditioned on (one per "
                   "task) and the free-travel bias video."),
    "dataset": ("evalapp.cli.research", "dataset_cmd", "Make GROOT training episodes: scripted experts on every "
                "task with one, plus free travel and random play, in world seeds no evaluation episode uses."),
    "evaluate-agents": ("evalapp.cli.research", "evaluate_cmd", "Goal-following matrices, programmatic "
                        "tournament (Elo with VPT(bc) = 1500), condition-scale sweep, goal space and goal composition "
                        "of the bundled agents, in worlds no training episode used: by default every task from its "
                        "group start, as the rollouts play it; with --regime shared-start, the 10-task shared start."),
    "agent-serve": ("evalapp.cli.agent_serve", "agent_serve_cmd", "Serve the Python agent ENTRY (package.module:factory) "
                    "over HTTP/JSON, for `--kind remote` agents."),
}


class ArenaGroup(click.Group):
    """The ``evalapp`` group: lazily loaded commands of other packages; any :class:`EvalappError`, and database
    trouble no command expects (locked past the busy timeout, disk full, read-only file), as a one-line error."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(LAZY_COMMANDS))

    def get_command(self, ctx: click.Context, name: str) -> Optional[click.Command]:
        cmd = super().get_command(ctx, name)
        if cmd is None and name in LAZY_COMMANDS:
            module, attr, _ = LAZY_COMMANDS[name]
            cmd = getattr(importlib.import_module(module), attr)
        return cmd

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """click's listing, with the lazy commands' stored lines instead of importing them."""
        names = self.list_commands(ctx)
        limit = formatter.width - 6 - max((len(n) for n in names), default=0)
        rows = []
        for name in names:
            if name in LAZY_COMMANDS and name not in self.commands:
                rows.append((name, click.Command(name, help=LAZY_COMMANDS[name][2]).get_short_help_str(limit)))
                continue
            cmd = self.get_command(ctx, name)
            if cmd is not None and not cmd.hidden:
                rows.append((name, cmd.get_short_help_str(limit)))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def invoke(self, ctx: click.Context) -> object:
        try:
            return super().invoke(ctx)
        except EvalappError as e:
            raise click.ClickException(terminal_text(str(e))) from None
        except click.ClickException as e:  # (a click usage error quotes what was typed)
            e.message = terminal_text(e.message)
            raise
        except Exception as e:
            db = sys.modules.get("evalapp.store.db")  # not loaded: then no database error can have happened
            if db is not None and isinstance(e, (db.DatabaseUnavailable, db.ValueNotStorable)):
                raise click.ClickException(terminal_text(f"database error: {getattr(e, 'orig', None) or e}")) from None
            raise


@click.group(cls=ArenaGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--instance", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Instance folder (database, videos, secret key). Default: $EVALAPP_INSTANCE or ./instance.")
@click.pass_context
def main(ctx: click.Context, instance: Optional[Path]) -> None:
    """SkillForge Arena: blinded paired human evaluation of Minecraft agents.

    \b
    Quick start:
      evalapp up                      # init + demo rollouts + admin link + serve
      evalapp import videos/          # <agent>/<task>/<file>.mp4
      evalapp annotator add alice     # prints a sign-in link
      evalapp leaderboard --format markdown
    """
    if instance is not None:
        os.environ["EVALAPP_INSTANCE"] = str(instance.resolve())


for _module in (data, studies, results, serving, play):
    for _cmd in _module.COMMANDS:
        main.add_command(_cmd)
