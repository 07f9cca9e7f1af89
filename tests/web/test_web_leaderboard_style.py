"""Style control and the robustness audit on a real instance: the /leaderboard page's style-controlled column and note, its JSON ``style``
object (each covariate with its coefficient and interval), and `evalapp leaderboard --style-control`, from stored
judgments whose videos have different lengths and world seeds of known difficulty."""
from __future__ import annotations

import json
import re

from click.testing import CliRunner
from sqlalchemy import select, update

from evalapp.store.models import Agent, Video
from tests.helpers.arena import AGENTS, signed_in
from tests.helpers.rows import add_judgments


def _styled_instance(arena):
    seq = []
    for i in range(90):
        x, y = AGENTS[i % 3], AGENTS[(i + 1) % 3]
        left, right = (x, y) if i % 2 else (y, x)
        seq.append((left, right, ("left", "right", "left", "tie")[i % 4], "collect_wood"))
    add_judgments(arena.db, seq)
    with arena.db.write() as s:  # the first agent's videos end early; seeds 0..2 with levels that differ by seed
        short = s.scalar(select(Agent.id).where(Agent.name == AGENTS[0]))
        s.execute(update(Video).where(Video.agent_id == short).values(frames=12))
        for v in s.scalars(select(Video)).all():
            v.seed = v.id % 3
            v.level = v.id % 3 + (v.id % 2)


def test_page_json_and_cli_show_the_style_controlled_ratings(arena, monkeypatch):
    _styled_instance(arena)
    _, token = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, token)
    board = json.loads(c.get("/leaderboard.json").data)
    style = board["style"]
    assert set(style["covariates"]) >= {"left", "length", "ended_early", "difficulty"}
    for cov in style["covariates"].values():
        assert cov["ci_low"] <= cov["coef"] <= cov["ci_high"]
    vpt = {r["name"]: r for r in board["agents"]}["VPT(bc)"]
    assert vpt["style_bt"] == vpt["style_ci_low"] == vpt["style_ci_high"] == 1500.0  # anchored, round by round
    for r in board["agents"]:
        assert r["style_ci_low"] <= r["style_bt"] <= r["style_ci_high"]
    html = c.get("/leaderboard").get_data(as_text=True)
    assert "BT style-controlled [95% CI]" in html and 'id="style-note"' in html
    cells = re.findall(r'<td class="style-bt">([^<]*)</td>', html)
    assert len(cells) == 3 and all(re.fullmatch(r"-?\d+\.\d \[-?\d+\.\d, -?\d+\.\d\]", x.strip()) for x in cells)
    # the robustness audit beside the intervals: a column and the footer sentence
    assert "Rank holds unless" in html and 'id="robustness-note"' in html
    holds = re.findall(r'<td class="holds">([^<]*)</td>', html)
    assert len(holds) == 3 and holds.count("–") == 1  # the last by BT has no one below it
    assert all(re.fullmatch(r"[\d,]+ of 90 dropped", x) for x in holds if x != "–"), holds
    assert re.search(r"rank 1 holds unless [\d,]+ of 90 judgments are dropped", html)
    # provisional agents (the stability rule) are marked beside their names, as the JSON says
    shaky = [r["name"] for r in board["agents"] if r["provisional"]]
    overall = html.split("<h2>Overall</h2>")[1].split("</table>")[0]
    assert shaky and overall.count('<span class="provisional"') == len(shaky)
    assert 'id="provisional-note"' in html
    assert "style_ci_high" in c.get("/leaderboard.csv").get_data(as_text=True).splitlines()[0]

    monkeypatch.setenv("EVALAPP_DATABASE_URL", arena.app.config["DATABASE_URL"])
    args = ["--instance", arena.app.config["INSTANCE"], "leaderboard", "--bootstrap", "100", "--elo-orders", "0"]
    res = CliRunner().invoke(main_cmd(), [*args, "--style-control", "--format", "json"], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["style"]["covariates"]["ended_early"]["coef"] is not None
    res = CliRunner().invoke(main_cmd(), [*args, "--style-control"], catch_exceptions=False)
    assert "Style control (BT with covariates" in res.output and "BT style" in res.output
    plain = CliRunner().invoke(main_cmd(), [*args, "--format", "json"], catch_exceptions=False)
    assert json.loads(plain.output)["style"] is None and json.loads(plain.output)["nu"] is None
    # the ties model on the instance's judgments (a quarter of them are ties)
    dav = CliRunner().invoke(main_cmd(), [*args, "--ties", "davidson", "--format", "json"], catch_exceptions=False)
    board = json.loads(dav.output)
    assert board["ties"] == "davidson" and board["nu_ci_low"] < board["nu"] < board["nu_ci_high"]


def main_cmd():
    from evalapp.cli import main

    return main
