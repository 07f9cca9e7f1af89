"""Judgments files (CSV, JSONL): bad rows by line number, clear file errors; the two click commands."""
import json

import pytest
from click.testing import CliRunner

from evalapp.cli.ratings import parse_anchor, ratings_cmd, simulate_cmd
from evalapp.ratings.io import JudgmentFileError, judgment_mask, read_judgments

CSV = """agent_a,agent_b,outcome,task,annotator,left,time
GROOT,VPT(bc),a,collect_wood,ann1,GROOT,2026-01-01T10:00:00Z
VPT(bc),HUMAN,b,collect_wood,ann2,HUMAN,2026-01-01T10:01:00Z
GROOT,GROOT,a,collect_wood,ann1,GROOT,
GROOT,HUMAN,maybe,build_snow_golems,ann1,GROOT,
GROOT,HUMAN,TIE,build_snow_golems,ann2,HUMAN,2026-01-01T10:03:00Z
,HUMAN,a,build_snow_golems,ann2,,
HUMAN,VPT(bc),a,build_snow_golems,ann1,nobody,
HUMAN,VPT(bc),a,build_snow_golems,ann1,b,1767261900
"""


@pytest.fixture
def csv_file(tmp_path):
    p = tmp_path / "judgments.csv"
    p.write_text(CSV)
    return p


def test_csv_rows_and_bad_rows_by_line(csv_file):
    j = read_judgments(csv_file)
    assert j.agents == ["GROOT", "VPT(bc)", "HUMAN"]
    assert list(j.lines) == [2, 3, 6, 9]
    assert list(j.score) == [1.0, 0.0, 0.5, 1.0]
    assert list(j.a) == [0, 1, 0, 2] and list(j.b) == [1, 2, 2, 1]
    assert list(j.left) == [True, False, False, False]
    assert j.task[2] == "build_snow_golems" and j.annotator[1] == "ann2"
    assert j.time[0] == 1767261600.0 and j.time[3] == 1767261900.0
    bad = {b.line: b.reason for b in j.bad}
    assert set(bad) == {4, 5, 7, 8}
    assert "same agent" in bad[4] and "maybe" in bad[5] and "agent_a" in bad[7] and "nobody" in bad[8]


def test_jsonl_with_a_broken_line(tmp_path):
    p = tmp_path / "j.jsonl"
    p.write_text('{"agent_a": "A", "agent_b": "B", "outcome": "a"}\n\n{not json}\n'
                 '{"agent_a": "B", "agent_b": "A", "outcome": "tie", "task": "t"}\n[1, 2]\n')
    j = read_judgments(p)
    assert len(j) == 2 and j.left is None and list(j.score) == [1.0, 0.5]
    assert [b.line for b in j.bad] == [3, 5] and "invalid JSON" in j.bad[0].reason


@pytest.mark.parametrize("content,name,msg", [(None, "missing.csv", "no such file"),
                                              ("a,b\n1,2\n", "h.csv", "header lacks agent_a, agent_b, outcome"),
                                              ("", "e.csv", "empty file"),
                                              ("x", "j.txt", "unknown file type")])
def test_file_errors_name_the_file(tmp_path, content, name, msg):
    p = tmp_path / name
    if content is not None:
        p.write_text(content)
    with pytest.raises(JudgmentFileError) as e:
        read_judgments(p)
    assert str(p) in str(e.value) and msg in str(e.value)


def test_masks(csv_file):
    j = read_judgments(csv_file)
    assert list(judgment_mask(len(j), task=j.task, tasks={"collect_wood"})) == [True, True, False, False]
    assert list(judgment_mask(len(j), annotator=j.annotator, exclude_annotators=["ann1"])) == [False, True, True, False]
    m = judgment_mask(len(j), time=j.time, time_from=1767261650.0, time_to=1767261800.0)
    assert list(m) == [False, True, True, False]
    assert list(judgment_mask(4, task_groups=["a", "b", "a", "c"], group={"a", "c"})) == [True, False, True, True]


def test_ratings_command_table_and_json(csv_file):
    r = CliRunner().invoke(ratings_cmd, [str(csv_file), "--bootstrap", "50", "--anchor", "GROOT=1000"])
    assert r.exit_code == 0, r.output
    assert "line 5: outcome 'maybe' is not one of a, b, tie" in r.output  # stderr is mixed in by CliRunner
    assert "Anchor: GROOT = 1000" in r.output
    assert "Intervals: 95% bootstrap (50 rounds), each round anchored at GROOT = 1000 (intervals of the gap" in r.output
    assert "Position effect (left advantage): too few judgments (n = 4)" in r.output
    r = CliRunner().invoke(ratings_cmd, [str(csv_file), "--bootstrap", "0", "--elo-orders", "0", "--format", "csv"])
    assert r.exit_code == 0 and "too few judgments (n = 2)" in r.output
    r = CliRunner().invoke(ratings_cmd, [str(csv_file), "--bootstrap", "50", "--format", "json", "--seed", "3"])
    assert r.exit_code == 0
    board = json.loads(r.output)
    assert board["anchor"]["agent"] == "VPT(bc)" and board["source"]["judgments"] == 4
    assert [b["line"] for b in board["source"]["bad_rows"]] == [4, 5, 7, 8]
    rows = {x["name"]: x for x in board["agents"]}
    assert rows["VPT(bc)"]["elo"] == 1500.0 and rows["VPT(bc)"]["bt"] == 1500.0
    for key in ("bt", "bt_ci_low", "bt_ci_high", "rank_low", "rank_high", "trueskill_mu", "games", "elo_median",
                "elo_low", "elo_high", "too_few"):
        assert key in rows["GROOT"]
    # four judgments: every interval and win rate withheld, with the reason; the sides say left for all four rows
    assert rows["GROOT"]["too_few"]["intervals"] == "too few judgments (n = 2)" and rows["GROOT"]["win_rate"] is None
    assert board["position_effect"]["too_few"] == "too few judgments (n = 4)"
    assert board["elo_orders"] == 100 and rows["VPT(bc)"]["elo_median"] == 1500.0
    assert set(board["groups"]) == {"collect", "build"}  # SkillForge ids grouped by the registry


def test_ratings_command_errors_are_messages_not_tracebacks(tmp_path):
    runner = CliRunner()
    r = runner.invoke(ratings_cmd, [str(tmp_path / "nope.csv")])
    assert r.exit_code == 1 and "nope.csv: no such file" in r.output and "Traceback" not in r.output
    bad = tmp_path / "bad.csv"
    bad.write_text("agent_a,agent_b,outcome\nA,B,x\nA,A,a\n")
    r = runner.invoke(ratings_cmd, [str(bad)])
    assert r.exit_code == 1 and "bad.csv: no valid judgments" in r.output and "line 2" in r.output
    r = runner.invoke(ratings_cmd, [str(bad), "--anchor", "X=high"])
    assert r.exit_code == 2 and "must be a number" in r.output


def test_parse_anchor():
    assert parse_anchor("VPT(bc)=1500") == ("VPT(bc)", 1500.0)
    assert parse_anchor("a=b=1200") == ("a=b", 1200.0)
    assert parse_anchor("GROOT") == ("GROOT", 1500.0)


def test_simulate_command():
    r = CliRunner().invoke(simulate_cmd, ["--agents", "5", "--judgments", "400", "--studies", "2", "--bootstrap",
                                          "100", "--scheduler", "balanced", "--json", "--seed", "1"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["studies"] == 2 and out["config"]["scheduler"] == "balanced" and 0 <= out["coverage"] <= 1
    r = CliRunner().invoke(simulate_cmd, ["--judgments", "2000", "--position-bias", "0.3", "--bootstrap", "0"])
    assert r.exit_code == 0 and "share of 'left' answers" in r.output
    share = float(r.output.strip().split()[-1])
    assert 0.61 < share < 0.69  # 0.3 + 0.7 * ~0.5 (sd ~0.011 at 2000 judgments)
    r = CliRunner().invoke(simulate_cmd, ["--scheduler", "greedy"])
    assert r.exit_code == 2
    r = CliRunner().invoke(simulate_cmd, ["--judgments", "300", "--bootstrap", "50", "--anchor", "2"])
    assert r.exit_code == 0, r.output
    assert ("95% BT interval coverage of the anchored truth (6 non-anchor agents; agent 2 of true strength 1736.7 "
            "pinned at 1500 in every bootstrap round)") in r.output
    r = CliRunner().invoke(simulate_cmd, ["--agents", "5", "--anchor", "6"])
    assert r.exit_code == 2 and "there are only 5 agents" in r.output


def test_simulate_workers_give_the_same_studies():
    args = ["--agents", "4", "--judgments", "300", "--studies", "3", "--bootstrap", "50", "--json", "--seed", "5",
            "--scheduler", "active"]
    one = json.loads(CliRunner().invoke(simulate_cmd, args).output)
    two = json.loads(CliRunner().invoke(simulate_cmd, args + ["--workers", "2"]).output)
    assert one["studies"] == 3 and one == two  # every figure, coverage and the per-study list included
