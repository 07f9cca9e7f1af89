"""Long rollout checks (``pytest -m slow tests/rollout``): the demo set of `evalapp up`, and reference videos made
by the scripted expert in another biome."""
from __future__ import annotations

import pytest

from tests.helpers.rollout import evalapp, rollout_rows

pytestmark = pytest.mark.slow


def test_up_makes_real_demo_rollouts_where_scripted_beats_random_on_each_task(tmp_path):
    """The demo set: GROOT, scripted and random on collect_wood and collect_dirt, episodes 0 and 1 (world seeds
    ``world_seed(0, task, k)``, the same for every agent), 200 steps. On each of the two tasks the expert's mean
    rubric level over those two worlds is above the random agent's."""
    from evalapp.rollout.demo import DEMO_AGENTS, DEMO_EPISODES, DEMO_STEPS, DEMO_TASKS
    from evalapp.agents.seeds import world_seed
    from evalapp.store.db import Database

    folder = tmp_path / "instance"
    r = evalapp(folder, "up", "--no-serve")
    assert r.exit_code == 0, r.output
    n = len(DEMO_AGENTS) * len(DEMO_TASKS) * DEMO_EPISODES
    assert f"made {n} videos" in r.output and "/login/" in r.output
    assert "reference video collect_wood" in r.output and f"[{n}/{n}]" in r.output  # progress while it films
    db = Database(f"sqlite:///{folder / 'evalapp.db'}")
    rows = rollout_rows(db)
    assert len(rows) == len(DEMO_AGENTS) * len(DEMO_TASKS) * DEMO_EPISODES
    assert all(v["frames"] == DEMO_STEPS and v["level"] is not None for v in rows)
    assert {v["agent"] for v in rows} == set(DEMO_AGENTS)
    levels = {(v["agent"], v["task"], v["seed"]): v["level"] for v in rows}
    for task in DEMO_TASKS:
        seeds = [world_seed(0, task, k) for k in range(DEMO_EPISODES)]
        scripted = [levels[("scripted", task, s)] for s in seeds]  # a KeyError: not filmed in the same worlds
        rand = [levels[("random", task, s)] for s in seeds]
        assert sum(scripted) > sum(rand), (task, seeds, scripted, rand)
    from evalapp.arena.programmatic import programmatic_report

    anchor = programmatic_report(db)["leaderboard"]["anchor"]  # the first leaderboard: the paper's anchor, no note
    assert anchor["agent"] == "VPT(bc)" and anchor["note"] is None
    r = evalapp(folder, "up", "--no-serve")
    assert "making demo" not in r.output
    db.dispose()


def test_reference_made_by_the_expert_in_another_biome(tmp_path):
    from evalapp.agents.references import FRAMES, References
    from evalapp.media.writer import read_frames

    refs = References(tmp_path / "refs", size=(320, 180))
    entry = refs.make("collect_wood")
    assert entry["origin"] == "generated" and entry["biome"] == "forest" and entry["level"] > 0
    assert read_frames(refs.path("collect_wood")).shape == (FRAMES, 180, 320, 3)
    bias = refs.make("bias")
    assert bias["frames"] == FRAMES
    assert {r["key"] for r in refs.list()} == {"collect_wood", "bias"}


SCREEN_TASKS = ("craft_the_crafting_table", "craft_ladders", "enchant_sword", "smelt_food", "cut_stone",
                "explore_the_treasure")


def test_screen_tasks_references_and_dataset_reach_the_top_rung(tmp_path):
    """The six screen tasks in the two expert-made products; smelt_food's success is its rung 3 of 5, so both
    must play on past success to the cooked mutton taken out."""
    from evalapp.research.dataset import make_dataset
    from evalapp.agents.references import FRAMES, References
    from evalapp.media.writer import read_frames
    from evalapp.sim.tasks import TASKS

    refs = References(tmp_path / "refs", size=(128, 128))
    for t in SCREEN_TASKS:
        entry = refs.make(t)
        assert entry["level"] == TASKS[t].max_level, (t, entry)
        assert read_frames(refs.path(t)).shape == (FRAMES, 128, 128, 3)
    summary = make_dataset(tmp_path / "data", tasks=list(SCREEN_TASKS), episodes_per_task=1, steps=300,
                           travel=0, random_episodes=1, workers=1, size=32)
    for t in SCREEN_TASKS:
        assert summary["per_task"][t]["mean_level"] == TASKS[t].max_level, (t, summary["per_task"][t])
    assert summary["per_task"]["random"]["episodes"] == 1
