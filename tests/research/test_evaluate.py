"""`evalapp evaluate-agents --regime shared-start` (issue 13's, where the shipped weights' claims were measured) on a
tiny sample (2 tasks, 1 world, 5 steps) with the bundled agents: every measurement is there, shaped as documented,
the figures are real PNGs, the worlds are evaluation worlds. The default (group starts) regime:
test_evaluate_groups.py."""
from __future__ import annotations

import json
from itertools import combinations

import numpy as np
import pytest

from tests.helpers.rollout import evalapp

TASKS = ("collect_wood", "collect_dirt")
AGENTS = ("GROOT", "STEVE-1(visual)", "VPT(bc)", "scripted", "random")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("evaluate")
    out = root / "out"
    r = evalapp(root / "inst", "evaluate-agents", "--regime", "shared-start", "--tasks", ",".join(TASKS), "--episodes", "1", "--steps", "5",
                "--refs-per-task", "2", "--ref-steps", "30", "--lambdas", "0,1.5", "--tv-steps", "5", "--out", str(out), "--json")
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout[r.stdout.index("{"):]), out


def test_goal_following_matrices(run):
    from evalapp.sim.tasks import TASKS as ALL

    result, _ = run
    assert set(result["goal_following"]) == {"GROOT", "STEVE-1(visual)", "VPT(bc)"}
    for m in result["goal_following"].values():
        assert m["rows"] == m["cols"] == list(TASKS)
        cells = np.asarray(m["cells"])
        assert cells.shape == (2, 2)
        assert all(0 <= cells[r, c] <= ALL[t].max_level for r in range(2) for c, t in enumerate(TASKS))
        assert len(m["diagonal_best"]) == 2
    vpt = np.asarray(result["goal_following"]["VPT(bc)"]["cells"])
    assert (vpt[0] == vpt[1]).all()  # it cannot see the reference: every row is the same episode
    assert result["goal_tv"]["VPT(bc)"]["tv"] == 0.0


def test_tournament_pairs_every_agent_on_the_same_worlds(run):
    result, _ = run
    tr = result["tournament"]
    assert tr["pairs"] == len(list(combinations(AGENTS, 2))) * len(TASKS)  # 1 world per task
    assert tr["anchor"]["agent"] == "VPT(bc)" and tr["anchor"]["note"] is None
    assert tr["elo"]["VPT(bc)"] == 1500.0 and set(tr["elo"]) == set(AGENTS)
    for a, b in combinations(AGENTS, 2):
        assert tr["win_rates"][a][b] + tr["win_rates"][b][a] == pytest.approx(1.0)
        h, g = tr["head_to_head"][a][b], tr["head_to_head"][b][a]
        assert (h["wins"], h["ties"], h["losses"]) == (g["losses"], g["ties"], g["wins"])
        assert sum(h.values()) == len(TASKS)  # one pair per task and world
        assert tr["win_rates"][a][b] == pytest.approx((h["wins"] + h["ties"] / 2) / len(TASKS), abs=1e-4)
    settings = result["settings"]
    from evalapp.agents.seeds import eval_seeds as _eval_seeds
    from evalapp.agents.seeds import evaluation_seed

    assert settings["seeds"] == [evaluation_seed(0, 0)] and settings["seeds"][0] in _eval_seeds()


def test_sweep_goal_space_composition_and_claims(run):
    result, _ = run
    assert set(result["lambda_sweep"]) == {"0.0", "1.5"}
    assert set(result["lambda_sweep"]["0.0"]["per_task"]) == set(TASKS)
    for name in ("GROOT", "STEVE-1(visual)"):
        g = result["goal_space"][name]
        assert g["labels"] == [t for t in TASKS for _ in range(2)] and np.asarray(g["xy"]).shape == (4, 2)
        assert 0 <= g["nc_accuracy"] <= 1 and g["chance"] == 0.5
    (c,) = result["composition"]
    assert (c["a"], c["b"]) == TASKS and set(c["composed"]) == set(TASKS)
    assert set(result["claims"]) == {"groot_beats_vpt", "diagonal", "lambda"}
    assert result["claims"]["diagonal"]["threshold"] == 2  # 75 % of 2 tasks, rounded up


def test_figures_are_written(run):
    from PIL import Image

    result, out = run
    names = {"matrix_groot.png", "matrix_steve-1-visual.png", "matrix_vpt-bc.png", "lambda_sweep.png",
             "goal_space.png"}
    assert set(result["figures"]) == names
    for n in names:
        with Image.open(out / n) as im:
            assert im.format == "PNG" and im.size[0] > 200 and im.size[1] > 150
    assert json.loads((out / "evaluation.json").read_text())["claims"] == result["claims"]


def test_bad_options_are_one_line_errors(tmp_path):
    r = evalapp(tmp_path, "evaluate-agents", "--regime", "shared-start", "--tasks", "collect_wood,build_snow_golems",
                "--episodes", "1")
    assert r.exit_code != 0 and "shared-start tasks" in r.output and "Traceback" not in r.output
    r = evalapp(tmp_path, "evaluate-agents", "--tasks", "collect_wood,build_snow_golem", "--episodes", "1")
    assert r.exit_code != 0 and "build_snow_golems" in r.output and "Traceback" not in r.output
    r = evalapp(tmp_path, "evaluate-agents", "--agents", "GROOT,VPT", "--episodes", "1")
    assert r.exit_code != 0 and "unknown agent 'VPT'" in r.output
    r = evalapp(tmp_path, "evaluate-agents", "--checkpoint", "GROOT", "--episodes", "1")
    assert r.exit_code != 0 and "NAME=FILE" in r.output
    r = evalapp(tmp_path, "evaluate-agents", "--checkpoint", f"GROOT={tmp_path / 'none.pt'}", "--episodes", "1")
    assert r.exit_code != 0 and "none.pt not found" in r.output
    for bad, says in (("GROOT", "NAME=LAMBDA"), ("GROOT=-1", "NAME=LAMBDA"), ("GROOT=x", "NAME=LAMBDA"),
                      ("scripted=1", "no condition scale"), ("STEVE-1(visual)=1", "not among the evaluated")):
        r = evalapp(tmp_path, "evaluate-agents", "--agents", "GROOT,scripted", "--cond-scale", bad, "--episodes", "1")
        assert r.exit_code != 0 and says in r.output and "Traceback" not in r.output, (bad, r.output)


def test_a_cond_scale_sets_the_agents_lambda():
    from evalapp.research.evaluate import resolve_specs

    specs = resolve_specs(["GROOT", "STEVE-1(visual)"], cond_scales={"GROOT": 1.25})
    assert specs["GROOT"].settings["cond_scale"] == 1.25
    from evalapp.agents.registry import BUILTIN_SETTINGS

    assert specs["STEVE-1(visual)"].settings["cond_scale"] == BUILTIN_SETTINGS["STEVE-1(visual)"]["cond_scale"]  # untouched


def test_lambda_claim_takes_the_best_positive_lambda_not_the_largest():
    """Hand-checked: the sweep measured on 2026-12-17 (0.78 at lambda 0, 0.99 at 0.5, falling to 0.55 at 3) meets
    the claim through lambda 0.5; a sweep whose positive lambdas all stay at or below lambda 0 does not."""
    from evalapp.research.evaluate import claims

    def sweep(means):
        return {"lambda_sweep": {str(k): {"mean": v, "per_task": {}} for k, v in means.items()}}

    c = claims(sweep({0.0: 0.78, 0.5: 0.99, 1.0: 0.85, 1.5: 0.55, 2.0: 0.57, 3.0: 0.55}))["lambda"]
    assert c["value"] == {"best_lambda": 0.5, "best": 0.99, "at_0": 0.78} and c["met"] is True
    c = claims(sweep({0.0: 0.5, 1.0: 0.5, 2.0: 0.4}))["lambda"]
    assert c["value"]["best_lambda"] == 1.0 and c["met"] is False  # a tie with lambda 0 is not "higher"
    c = claims(sweep({0.0: 0.2, 1.0: 0.3, 2.0: 0.3}))["lambda"]
    assert c["value"]["best_lambda"] == 1.0 and c["met"] is True  # on a tie the smaller lambda is named


def test_tool_choice_reads_the_slot_held_after_each_step(run):
    from evalapp.sim.tasks.shared import tool_slot

    assert (tool_slot("collect_wood"), tool_slot("hunt_animals"), tool_slot("collect_dirt")) == (1, 2, 0)
    result, _ = run
    tc = result["tool_choice"]
    assert set(tc) == set(AGENTS)
    # the scripted expert presses the axe's key on its first step and the bare hand is where every episode starts
    assert tc["scripted"]["per_task"] == {"collect_wood": 1.0, "collect_dirt": 1.0}
    assert tc["scripted"]["tool_tasks"] == 1.0  # collect_wood is the one task here with a tool
    assert all(0 <= v <= 1 for c in tc.values() for v in c["per_task"].values())


def test_a_temperature_sets_the_agents_sampling_and_two_of_one_checkpoint_keep_their_own(tmp_path):
    from evalapp.agents.policies import groot_agent
    from evalapp.research.evaluate import resolve_specs

    specs = resolve_specs(["GROOT", "VPT(bc)"], temperatures={"GROOT": 0.25})
    assert specs["GROOT"].settings["temperature"] == 0.25 and specs["VPT(bc)"].settings["temperature"] is None
    cold = groot_agent(specs["GROOT"])
    assert cold.temperature == 0.25
    warm = groot_agent(resolve_specs(["GROOT"])["GROOT"])  # the same checkpoint: one model in the process
    assert warm is cold and warm.temperature == 1.0  # at the asking spec's temperature, not the first loader's
    for bad, says in (("GROOT", "NAME=T"), ("GROOT=-1", "NAME=T"), ("GROOT=11", "NAME=T"),
                      ("scripted=1", "no sampling temperature"), ("STEVE-1(visual)=1", "not among the evaluated")):
        r = evalapp(tmp_path, "evaluate-agents", "--agents", "GROOT,scripted", "--temperature", bad, "--episodes", "1")
        assert r.exit_code != 0 and says in r.output and "Traceback" not in r.output, (bad, r.output)


def test_level_fraction_is_each_tasks_share_of_its_top_rung_and_its_claim():
    """Hand-checked: collect_wood has 2 rungs above 0, collect_dirt 3, build_pillar 4."""
    from evalapp.research.evaluate import Settings, claims, level_fraction

    s = Settings(("collect_wood", "collect_dirt", "build_pillar"), episodes=2)
    own = {("collect_wood", 0): 2, ("collect_wood", 1): 1, ("collect_dirt", 0): 0, ("collect_dirt", 1): 3,
           ("build_pillar", 0): 1, ("build_pillar", 1): 1}
    f = level_fraction(own, s)
    assert f["per_task"] == {"collect_wood": 0.75, "collect_dirt": 0.5, "build_pillar": 0.25}
    assert f["by_group"] == {"collect": 0.625, "build": 0.25}
    assert f["mean"] == 0.5  # each task once: (0.75 + 0.5 + 0.25) / 3, not the pooled levels
    c = claims({"settings": {"regime": "groups"}, "level_fraction": {"GROOT": f}})["level_fraction"]
    assert c == {"value": 0.5, "threshold": 0.45, "met": True}
    low = claims({"settings": {"regime": "groups"}, "level_fraction": {"GROOT": {**f, "mean": 0.449}}})
    assert low["level_fraction"]["met"] is False
    assert "level_fraction" not in claims({"settings": {"regime": "shared-start"}, "level_fraction": {"GROOT": f}})
