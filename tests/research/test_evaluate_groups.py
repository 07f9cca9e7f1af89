"""`evalapp evaluate-agents` in its default regime on a tiny sample (two tasks of each of two groups, 1 world, 5
steps): every episode is the arena's own (the group start, made as the rollouts make it, in the rollouts' worlds),
the goal-following matrices are one per group, the tournament has its per-group win rates."""
from __future__ import annotations

import json

import numpy as np
import pytest

from tests.helpers.rollout import evalapp

TASKS = ("collect_wood", "collect_dirt", "use_bow", "set_fires")
AGENTS = ("GROOT", "STEVE-1(visual)", "VPT(bc)", "scripted", "random")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("evaluate-groups")
    out = root / "out"
    r = evalapp(root / "inst", "evaluate-agents", "--tasks", ",".join(TASKS), "--episodes", "1", "--steps", "5",
                "--refs-per-task", "1", "--ref-steps", "30", "--lambdas", "0", "--tv-steps", "5", "--out", str(out),
                "--json")
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout[r.stdout.index("{"):]), out


def test_matrices_are_per_group_and_the_worlds_are_the_rollouts(run):
    from evalapp.agents.seeds import eval_seeds as _eval_seeds
    from evalapp.agents.seeds import world_seed

    result, out = run
    assert result["settings"]["regime"] == "groups"
    for name in ("GROOT", "STEVE-1(visual)", "VPT(bc)"):
        m = result["goal_following"][name]
        assert set(m["groups"]) == {"collect", "tool"} and len(m["diagonal_best"]) == 4
        assert m["groups"]["collect"]["rows"] == ["collect_wood", "collect_dirt"]
        assert np.asarray(m["groups"]["tool"]["cells"]).shape == (2, 2)
    assert result["settings"]["seeds"] == {t: [world_seed(0, t, 0)] for t in TASKS}
    assert all(s[0] in _eval_seeds() for s in result["settings"]["seeds"].values())
    assert result["claims"]["diagonal"]["threshold"] == 3          # 2/3 of 4 columns, rounded up
    tr = result["tournament"]
    assert tr["pairs"] == 10 * len(TASKS) and set(tr["win_rates_by_group"]) == {"collect", "tool"}
    assert result["tool_choice"]["scripted"]["per_task"]["use_bow"] == 1.0   # it presses the bow's key first
    assert {f for f in result["figures"] if f.startswith("matrix_groot")} == {"matrix_groot_collect.png",
                                                                            "matrix_groot_tool.png"}
    assert all((out / f).is_file() for f in result["figures"])


def test_an_evaluation_episode_is_the_rollouts_episode_and_its_references_come_from_another_biome():
    from evalapp.research.evaluate import FAST, Settings
    from evalapp.agents.references import make_task_reference
    from evalapp.agents.seeds import world_seed
    from evalapp.agents.filming import ARENA_START
    from evalapp.sim.env import make_env
    from evalapp.sim.tasks.groups import GROUP_STARTS

    s = Settings(("use_bow", "set_fires"), episodes=1, steps=5)
    seed = s.worlds("use_bow")[0]
    assert seed == world_seed(0, "use_bow", 0)
    mine = s.make_env("use_bow", seed, 5).reset()[0]
    rollout = make_env("use_bow", seed=seed, render_size=FAST, max_steps=5, start=ARENA_START).reset()[0]
    assert np.array_equal(mine["pov"], rollout["pov"]) and mine["inventory"] == rollout["inventory"]
    _, entry = make_task_reference("use_bow", FAST, index=0, search_steps=60)
    assert entry["biome"] != GROUP_STARTS["tool"].biome and entry["level"] >= 1


def test_the_rollout_films_each_task_from_its_group_start(tmp_path):
    """The rollout's own loop (film_unit): the scripted agent's first action is the hotbar key of its task's tool in
    the group start (the bow in slot 3 of the tool start; in use_bow's own start the bow is already in the hand)."""
    from evalapp.agents.registry import builtin_spec
    from evalapp.agents.seeds import world_seed
    from evalapp.agents.filming import EpisodeSpec, film_unit

    eps = [EpisodeSpec("scripted", t, 0, world_seed(0, t, 0), 3) for t in ("use_bow", "travel_by_boat")]
    filmed = film_unit(builtin_spec("scripted"), eps, tmp_path, size=(64, 64))
    try:
        first = [f.trajectory.actions[0] for f in filmed]
        assert first[0].get("hotbar.3") == 1 and first[1].get("hotbar.3") == 1   # bow; oak boat (explore slot 2)
    finally:
        for f in filmed:
            f.path.unlink(missing_ok=True)


def test_a_rerun_on_the_same_out_resumes_from_the_episodes_played(run, tmp_path):
    # every finished episode is in out/episodes.jsonl: a rerun plays none again and measures the same; an episode
    # line cut short (an interruption while writing) is played again
    import shutil

    result, out = run
    again = tmp_path / "out"
    shutil.copytree(out, again)
    lines = (again / "episodes.jsonl").read_text().splitlines()
    assert len(lines) == len({json.loads(x)["key"] for x in lines}) > 0
    (again / "episodes.jsonl").write_text("\n".join(lines[:-1]) + "\n" + lines[-1][:40])
    r = evalapp(tmp_path / "inst", "evaluate-agents", "--tasks", ",".join(TASKS), "--episodes", "1", "--steps", "5",
                "--refs-per-task", "1", "--ref-steps", "30", "--lambdas", "0", "--tv-steps", "5", "--out",
                str(again), "--json")
    assert r.exit_code == 0, r.output
    assert f"resuming: {len(lines) - 1} episodes already played" in r.output
    second = json.loads(r.stdout[r.stdout.index("{"):])
    for k in ("goal_following", "tournament", "tool_choice", "lambda_sweep", "claims"):
        assert second[k] == result[k], k
    rows = (again / "episodes.jsonl").read_text().splitlines()
    parsed = []
    for x in rows:
        try:
            parsed.append(json.loads(x)["key"])
        except ValueError:
            assert x == lines[-1][:40]  # the cut line stays as it was, alone on its line
    assert sorted(parsed) == sorted(json.loads(x)["key"] for x in lines)  # only the cut one played again


def test_a_rerun_with_the_tasks_in_another_order_plays_nothing_again(run, tmp_path):
    # an episode's key names the tasks it is scored on as a set, and a goal-blind agent's one episode per world under
    # the group's first task by name: a run split by groups and merged with --tasks all finds every episode (the
    # composed pairs are named, as their default is consecutive pairs of --tasks)
    import shutil

    result, out = run
    again = tmp_path / "out"
    shutil.copytree(out, again)
    before = (again / "episodes.jsonl").read_text()
    r = evalapp(tmp_path / "inst", "evaluate-agents", "--tasks", ",".join(reversed(TASKS)), "--episodes", "1",
                "--steps", "5", "--refs-per-task", "1", "--ref-steps", "30", "--lambdas", "0", "--tv-steps", "5",
                "--compose", "collect_wood+collect_dirt,use_bow+set_fires", "--out", str(again), "--json")
    assert r.exit_code == 0, r.output
    assert (again / "episodes.jsonl").read_text() == before
    second = json.loads(r.stdout[r.stdout.index("{"):])
    assert second["claims"] == result["claims"] and second["tournament"] == result["tournament"]


def test_matrix_for_some_agents_only_plays_the_others_diagonal(run, tmp_path):
    # --matrix GROOT: STEVE-1(visual) plays only its task's own reference (what the tournament reads): here every
    # such episode is already in the full run's cache, so nothing is played and the tournament is the full run's
    import shutil

    result, out = run
    again = tmp_path / "out"
    shutil.copytree(out, again)
    before = (again / "episodes.jsonl").read_text()
    r = evalapp(tmp_path / "inst", "evaluate-agents", "--tasks", ",".join(TASKS), "--episodes", "1", "--steps", "5",
                "--refs-per-task", "1", "--ref-steps", "30", "--lambdas", "0", "--tv-steps", "5", "--out",
                str(again), "--matrix", "GROOT", "--json")
    assert r.exit_code == 0, r.output
    second = json.loads(r.stdout[r.stdout.index("{"):])
    assert set(second["goal_following"]) == {"GROOT"} and second["settings"]["matrix_agents"] == ["GROOT"]
    assert second["tournament"] == result["tournament"]
    assert (again / "episodes.jsonl").read_text() == before
    r = evalapp(tmp_path / "inst", "evaluate-agents", "--agents", "GROOT,VPT(bc)", "--matrix", "STEVE-1(visual)",
                "--episodes", "1")
    assert r.exit_code != 0 and "not among --agents" in r.output and "Traceback" not in r.output


def test_composition_without_groots_matrix_plays_the_single_references_it_compares(run, tmp_path):
    # --matrix without GROOT: GROOT plays its own reference only, so the composition's "given b alone, in a's
    # worlds" was missing (a KeyError); it plays those episodes itself, the same ones the full matrix plays
    result, _ = run
    r = evalapp(tmp_path / "inst", "evaluate-agents", "--tasks", ",".join(TASKS), "--episodes", "1", "--steps", "5",
                "--refs-per-task", "1", "--ref-steps", "30", "--lambdas", "0", "--tv-steps", "5", "--agents",
                "GROOT,scripted", "--matrix", "scripted", "--out", str(tmp_path / "out"), "--json")
    assert r.exit_code == 0 and "Traceback" not in r.output, r.output
    second = json.loads(r.stdout[r.stdout.index("{"):])
    assert "GROOT" not in second["goal_following"]
    assert second["composition"] == result["composition"]  # common random numbers: the very same episodes
