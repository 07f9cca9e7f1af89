"""The command line starts without the heavy libraries: `evalapp --help` and the help of every command that needs
no model or world load neither NumPy nor Flask nor SQLAlchemy (why they start fast; the times themselves are
measured by benchmarks/cli_startup.py), and the lines `evalapp --help` shows for lazily loaded commands are their
commands' own."""
from __future__ import annotations

import importlib
import json
import subprocess
import sys

import pytest

from evalapp.cli import LAZY_COMMANDS, main

PROBE = """
import json, sys
from evalapp.cli import main
try:
    main(sys.argv[1:], prog_name="evalapp")
except SystemExit:
    pass
print(json.dumps(sorted(m for m in ("numpy", "flask", "sqlalchemy", "scipy", "numba") if m in sys.modules)))
"""

LIGHT = [[], ["ratings"], ["simulate"], ["leaderboard"], ["init"], ["study", "list"], ["export", "judgments"],
         ["annotator", "add"], ["videos", "list"], ["db", "backup"], ["serve"], ["up"]]


@pytest.mark.parametrize("args", LIGHT, ids=lambda a: " ".join(a) or "evalapp")
def test_help_loads_no_heavy_library(args):
    out = subprocess.run([sys.executable, "-c", PROBE, *args, "--help"], capture_output=True, text=True, timeout=120)
    assert "Usage:" in out.stdout, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_lazy_command_lines_are_the_commands_own():
    for name, (module, attr, line) in LAZY_COMMANDS.items():
        cmd = getattr(importlib.import_module(module), attr)
        assert cmd.get_short_help_str(10_000) == line, name
    from click.testing import CliRunner

    out = CliRunner().invoke(main, ["--help"]).output
    for name in LAZY_COMMANDS:
        assert f"  {name} " in out


def test_the_choices_shown_without_numpy_are_the_registries():
    from evalapp.ratings.defaults import SCHEDULER_NAMES, TIES_MODELS
    from evalapp.arena.schedulers import SCHEDULERS

    assert SCHEDULER_NAMES == tuple(sorted(SCHEDULERS))
    assert TIES_MODELS == ("half", "davidson")
