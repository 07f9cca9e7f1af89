"""The CLI side of issue 15 items 3-5: `evalapp plot` with a mathtext name, safe exports, names refused."""
from __future__ import annotations

import csv
import io
from pathlib import Path

import pytest

from evalapp.store.models import Agent
from tests.helpers.cli import instance_db, run
from tests.helpers.rows import add_judgments, rename

SEQ = [("VPT(bc)", "GROOT", "right", "collect_wood"), ("STEVE-1", "VPT(bc)", "left", "build_pillar"),
       ("GROOT", "STEVE-1", "left", "collect_dirt")]


def test_plot_and_exports_with_hostile_stored_names(inst, tmp_path):
    run("init")
    db = instance_db(inst)
    add_judgments(db, SEQ, annotator="@ann")
    rename(db, Agent, "GROOT", r"m$\bogus{$x")
    rename(db, Agent, "STEVE-1", "=1+1")
    listed = run("plot", "--out", str(tmp_path / "plots")).output.split()
    assert len(listed) == 3 and all(Path(p).read_bytes()[:4] == b"\x89PNG" for p in listed)
    rows = list(csv.DictReader(io.StringIO(run("export", "judgments").output)))
    assert {r["annotator"] for r in rows} == {"'@ann"} and "'=1+1" in {r["agent_left"] for r in rows}
    board = list(csv.DictReader(io.StringIO(run("leaderboard", "--format", "csv", "--bootstrap", "0").output)))
    assert {r["name"] for r in board} == {"'=1+1", r"m$\bogus{$x", "VPT(bc)"}
    md = run("leaderboard", "--format", "markdown", "--bootstrap", "0").output
    assert r"m$\bogus{$x" in md
    tex = run("leaderboard", "--format", "latex", "--bootstrap", "0").output
    assert r"m\$\textbackslash{}bogus\{\$x" in tex
    db.dispose()


@pytest.mark.parametrize("bad", ["a/b", "..", "tab\tx", "rtl\u202ex"])
def test_bad_names_are_one_line_errors(inst, bad):
    run("init")
    res = run("annotator", "add", bad, ok=False)
    assert res.exit_code == 1 and "annotator name cannot be" in res.output and "Traceback" not in res.output
    res = run("study", "create", bad, ok=False)
    assert res.exit_code == 1 and "study name cannot be" in res.output
    res = run("agents", "add", bad, "--kind", "noop", ok=False)
    assert res.exit_code == 1 and "agent name cannot be" in res.output


UNPRINTABLE = ("\u202e", "\u2066", "\x1b", "\r", "\x07", "\u200f")


def test_no_cli_message_carries_a_control_or_bidi_character_to_the_terminal(inst, tmp_path):
    from tests.helpers.arena import make_mp4

    run("init")
    make_mp4(tmp_path / "in" / "evil\u202egpj.exe" / "collect_wood" / "a.mp4", seed=1)
    make_mp4(tmp_path / "in" / "GROOT" / "collect_wood" / "b\x1b[2Jc.mp4", seed=2)
    outputs = [run("import", str(tmp_path / "in"), ok=None).output,
               run("study", "set", "no\u202eone", "--close", ok=False).output,
               run("annotator", "disable", "x\u2066\x07y", ok=False).output,
               run("leaderboard", "--study", "s\u200ft", ok=False).output]
    for out in outputs:
        assert not any(ch in out for ch in UNPRINTABLE), repr(out)
    assert "evil\\u202egpj.exe" in outputs[0] and "no\\u202eone" in outputs[1]
