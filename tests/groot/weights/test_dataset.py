"""The training-data maker: world seeds outside every evaluation seed, and episodes groot's loader reads."""
from __future__ import annotations

import json

import numpy as np
import pytest


def test_dataset_seeds_never_equal_an_evaluation_or_reference_seed(tmp_path):
    from evalapp.agents.seeds import SEED_OFFSET
    from evalapp.agents.seeds import eval_seeds as _eval_seeds
    from evalapp.research.dataset import plan_dataset
    from evalapp.agents.seeds import reference_seed
    from evalapp.agents.seeds import world_seed

    jobs = plan_dataset(tmp_path, ["collect_wood", "build_pillar"], 50, 100, 0, travel=5, random_episodes=5)
    seeds = [j.seed for j in jobs]
    assert len(jobs) == 110 and len(set(seeds)) == len(seeds)
    taken = _eval_seeds()
    assert world_seed(0, "collect_wood", 3) in taken and reference_seed("build_pillar") in taken
    assert all(s >= SEED_OFFSET and s not in taken for s in seeds)
    assert {j.kind for j in jobs} == {"expert", "travel", "random"}


@pytest.mark.slow
def test_dataset_command_writes_episodes_groot_trains_on(tmp_path):
    from click.testing import CliRunner

    from evalapp.cli import main
    from groot.data import EpisodeDataset

    out = tmp_path / "data"
    r = CliRunner().invoke(main, ["dataset", "--out", str(out), "--tasks", "collect_dirt", "--episodes-per-task", "2",
                                  "--steps", "40", "--travel", "1", "--random", "1", "--workers", "2"])
    assert r.exit_code == 0, r.output
    summary = json.loads(r.output.strip().splitlines()[-1])
    assert summary["episodes"] == 4
    ds = EpisodeDataset(out, 128, 128)
    assert len(ds.episodes) == 4
    item = ds[0]
    assert item["frames"].shape == (128, 128, 128, 3) and item["mask"].sum() > 0
    meta = json.loads((out / "collect_dirt_000" / "meta.json").read_text())
    assert meta["task"] == "collect_dirt" and meta["frames"] <= 40
    bad = CliRunner().invoke(main, ["dataset", "--out", str(out), "--tasks", "colect_dirt"])
    assert bad.exit_code != 0 and "did you mean 'collect_dirt'" in bad.output


def test_shared_start_regime_gives_every_task_the_same_world_seed_per_episode(tmp_path):
    from evalapp.agents.seeds import eval_seeds as _eval_seeds
    from evalapp.research.dataset import plan_dataset
    from evalapp.sim.tasks.shared import SHARED_BIOME, SHARED_START_TASKS

    tasks = ["collect_wood", "build_pillar", "collect_seagrass", "hunt_animals"]  # seagrass has no shared start
    jobs = plan_dataset(tmp_path, tasks, 3, 100, 0, travel=2, random_episodes=1, regime="shared-start")
    experts = [j for j in jobs if j.kind == "expert"]
    assert {j.task for j in experts} == {"collect_wood", "build_pillar", "hunt_animals"} <= set(SHARED_START_TASKS)
    assert all(j.regime == "shared-start" and j.biome == SHARED_BIOME for j in jobs)
    for k in range(3):
        seeds = {j.seed for j in jobs if j.index == k}
        assert len(seeds) == 1  # the experts of every task and the travel/random episode k start identically
    assert len({j.seed for j in experts}) == 3 and not {j.seed for j in jobs} & _eval_seeds()
    both = plan_dataset(tmp_path, tasks, 3, 100, 0, travel=2, random_episodes=1, regime="both")
    assert len(both) == len(jobs) + 4 * 3 + 2 + 1  # plus the per-task episodes and their travel/random
    assert len({j.folder for j in both}) == len(both)
    with pytest.raises(ValueError, match="regime"):
        plan_dataset(tmp_path, tasks, 1, 100, 0, 0, 0, regime="shared")


def test_shared_start_episode_is_written_with_its_regime(tmp_path):
    from evalapp.research.dataset import make_dataset
    from groot.data import EpisodeDataset

    summary = make_dataset(tmp_path / "d", ["lead_animals"], 1, 30, 0, travel=1, random_episodes=0, workers=1,
                           size=32, regime="shared-start")
    assert summary["episodes"] == 2 and summary["regime"] == "shared-start"
    meta = json.loads((tmp_path / "d" / "shared_lead_animals_000" / "meta.json").read_text())
    assert meta["regime"] == "shared-start" and meta["level"] >= 1 and meta["biome"] == "forest_edge"
    travel = json.loads((tmp_path / "d" / "shared_travel_000" / "meta.json").read_text())
    assert travel["task"] is None and travel["seed"] == meta["seed"] and travel["frames"] == 30
    assert len(EpisodeDataset(tmp_path / "d", 32, 16).episodes) == 2


def test_tool_slips_are_recorded_as_null_and_followed_by_the_experts_own_key(tmp_path):
    from evalapp.research.dataset import make_dataset
    from evalapp.sim.tasks.shared import SHARED_HOTBAR
    from groot.data import Episode

    key = {None: "hotbar.1", **{item: f"hotbar.{i + 2}" for i, (item, _) in enumerate(SHARED_HOTBAR)}}
    summary = make_dataset(tmp_path / "d", ["collect_wood", "collect_dirt"], 1, 60, 0, travel=0, random_episodes=0,
                           workers=1, size=32, regime="shared-start", slips=3)
    assert summary["slips"] == 3
    for task, tool in (("collect_wood", "iron_axe"), ("collect_dirt", None)):
        folder = tmp_path / "d" / f"shared_{task}_000"
        meta = json.loads((folder / "meta.json").read_text())
        acts = [json.loads(line) for line in (folder / "actions.jsonl").read_text().splitlines()]
        assert len(meta["slipped_at"]) == 3 and meta["level"] >= 1
        for t in meta["slipped_at"]:
            assert not any(v for k, v in acts[t].items() if k != "camera") and acts[t]["camera"] == [0.0, 0.0]
            # the expert's next action selects its tool again: the task's own key, whatever the slip pressed
            assert [k for k, v in acts[t + 1].items() if k.startswith("hotbar") and v] == [key[tool]]
        kept = set(Episode.open(folder).keep.tolist())
        assert not kept & set(meta["slipped_at"]) and {t + 1 for t in meta["slipped_at"]} <= kept  # training drops
        # the slips and keeps the recoveries
    with pytest.raises(ValueError, match="shared-start"):
        make_dataset(tmp_path / "e", ["collect_wood"], 1, 30, 0, 0, 0, workers=1, size=32, slips=1)


def test_a_slip_before_the_tool_is_chosen_leaves_nothing_to_restore():
    from evalapp.sim.env import SimEnv
    from evalapp.sim.experts.shared import make_shared_start_expert
    from evalapp.sim.tasks.shared import shared_start_task

    env = SimEnv(shared_start_task("hunt_animals"), seed=3, render_size=(32, 32), max_steps=10)
    obs = env.reset()[0]
    expert = make_shared_start_expert("hunt_animals")
    expert.reset(env)
    expert.slipped(0)
    assert expert.restore is None  # the first key press picks the sword from any slot
    a = expert(obs, env)
    assert a["hotbar.3"] == 1
    obs = env.step(a)[0]
    expert(obs, env)  # ready now: the sword is in hand
    expert.slipped(2)
    assert expert.restore == 2


def test_groups_regime_plays_every_task_from_its_group_start_with_one_seed_per_group_and_episode(tmp_path):
    from evalapp.agents.seeds import eval_seeds as _eval_seeds
    from evalapp.research.dataset import plan_dataset
    from evalapp.sim.tasks import SIM_TASK_IDS, SPECS
    from evalapp.sim.tasks.groups import GROUP_STARTS

    jobs = plan_dataset(tmp_path, list(SIM_TASK_IDS), 2, 100, 0, travel=12, random_episodes=6, regime="groups")
    experts = [j for j in jobs if j.kind == "expert"]
    assert len(experts) == 60 and {j.task for j in experts} == set(SIM_TASK_IDS)
    assert all(j.regime == "groups" and j.biome == GROUP_STARTS[j.group].biome for j in jobs)
    for k in range(2):
        by_group = {}
        for j in experts:
            if j.index == k:
                assert j.group == SPECS[j.task].group
                by_group.setdefault(j.group, set()).add(j.seed)
        assert all(len(v) == 1 for v in by_group.values()) and len(set().union(*by_group.values())) == 6
    assert [j.group for j in jobs if j.kind == "travel"] == list(GROUP_STARTS) * 2   # every start in turn
    seeds = [j.seed for j in jobs]
    assert not set(seeds) & _eval_seeds() and len({j.folder for j in jobs}) == len(jobs)


def test_groups_regime_episodes_are_written_resumably_from_the_group_start(tmp_path):
    from evalapp.research.dataset import make_dataset
    from groot.data import EpisodeDataset

    first = make_dataset(tmp_path / "d", ["use_bow", "lead_animals"], 1, 60, 0, travel=1, random_episodes=1,
                         workers=1, size=32, regime="groups")
    assert first["episodes"] == 4 and first["regime"] == "groups"
    meta = json.loads((tmp_path / "d" / "groups_use_bow_000" / "meta.json").read_text())
    assert meta["biome"] == "forest_edge" and meta["group"] == "tool" and meta["level"] == meta["max_level"] == 2
    lead = json.loads((tmp_path / "d" / "groups_lead_animals_000" / "meta.json").read_text())
    assert lead["seed"] == meta["seed"] and lead["success"]
    travel = json.loads((tmp_path / "d" / "groups_travel_000" / "meta.json").read_text())
    assert travel["task"] is None and travel["group"] == "collect" and travel["biome"] == "coast"
    again = make_dataset(tmp_path / "d", ["use_bow", "lead_animals"], 1, 60, 0, travel=1, random_episodes=1,
                         workers=1, size=32, regime="groups")
    assert again["per_task"] == first["per_task"] and again["seconds"] < first["seconds"]  # nothing replayed
    assert len(EpisodeDataset(tmp_path / "d", 32, 16).episodes) == 4


def test_camera_noise_is_executed_not_recorded_and_the_expert_corrects_it(tmp_path):
    from evalapp.research.dataset import make_dataset
    from groot.data import Episode

    common = dict(travel=1, random_episodes=0, workers=1, size=32, regime="groups")
    tasks = ["craft_the_crafting_table", "collect_wood"]  # the mouse on a screen; the camera in the world
    clean = make_dataset(tmp_path / "clean", tasks, 1, 600, 0, **common)
    noisy = make_dataset(tmp_path / "noisy", tasks, 1, 600, 0, noise=3.0, **common)
    assert clean["noise"] == 0.0 and noisy["noise"] == 3.0
    for task in tasks:
        a, b = (Episode.open(tmp_path / d / f"groups_{task}_000") for d in ("clean", "noisy"))
        meta = json.loads((tmp_path / "noisy" / f"groups_{task}_000" / "meta.json").read_text())
        assert "noise" not in json.loads((tmp_path / "clean" / f"groups_{task}_000" / "meta.json").read_text())
        assert meta["noise"] == 3.0 and meta["noisy_steps"] > 5
        assert meta["success"] and meta["level"] == meta["max_level"]  # the expert still gets to its top rung
        fa, fb = a.frames(), b.frames()
        assert (fa[0] == fb[0]).all() and not all((x == y).all() for x, y in zip(fa, fb))  # the noise moved the view
        # what is recorded is the expert's answer to the drifted state: not the clean episode's actions
        acts_a = (tmp_path / "clean" / f"groups_{task}_000" / "actions.jsonl").read_text()
        acts_b = (tmp_path / "noisy" / f"groups_{task}_000" / "actions.jsonl").read_text()
        assert acts_a != acts_b
        # and never the noise itself: a step that clicks or presses a key is the expert's own, unperturbed one
    travel = json.loads((tmp_path / "noisy" / "groups_travel_000" / "meta.json").read_text())
    assert "noise" not in travel  # free travel and random play are not perturbed
    with pytest.raises(ValueError, match="camera noise"):
        make_dataset(tmp_path / "e", tasks, 1, 30, 0, noise=11.0, **common)


def test_reference_start_regime_plays_each_task_in_its_own_world_in_its_references_biome(tmp_path):
    from evalapp.agents.references import reference_biome
    from evalapp.agents.seeds import eval_seeds as _eval_seeds
    from evalapp.research.dataset import make_dataset, plan_dataset
    from evalapp.sim.env import make_env

    tasks = ["craft_ladders", "collect_wood", "collect_seagrass"]  # plains -> forest, forest -> plains, sea: none
    jobs = plan_dataset(tmp_path, tasks, 3, 100, 0, travel=1, random_episodes=0, regime="reference-start")
    experts = [j for j in jobs if j.kind == "expert"]
    assert [j.biome for j in experts[::3]] == ["forest", "plains", None]
    assert all(j.regime == "reference-start" for j in experts) and len({j.seed for j in jobs}) == len(jobs)
    assert not {j.seed for j in jobs} & _eval_seeds()
    per_task = {j.seed for j in plan_dataset(tmp_path, tasks, 3, 100, 0, 0, 0)}
    assert not per_task & {j.seed for j in experts}  # its own seed namespace, not the per-task regime's worlds
    with pytest.raises(ValueError, match="slips"):
        make_dataset(tmp_path / "x", tasks, 1, 30, 0, 0, 0, workers=1, size=32, regime="reference-start", slips=1)

    make_dataset(tmp_path / "d", ["craft_ladders"], 1, 30, 0, travel=0, random_episodes=0, workers=1, size=32,
                 regime="reference-start")
    folder = tmp_path / "d" / "refstart_craft_ladders_000"
    meta = json.loads((folder / "meta.json").read_text())
    assert meta["biome"] == reference_biome("craft_ladders") == "forest" and meta["task"] == "craft_ladders"
    first = np.load(folder / "frames.npy", mmap_mode="r")[0]

    def start_frame(biome):
        env = make_env("craft_ladders", seed=meta["seed"], render_size=(32, 32), max_steps=30)
        if biome:
            env.biome = biome
        return env.reset()[0]["pov"]

    assert (first == start_frame("forest")).all() and not (first == start_frame(None)).all()
    # where the expert gets nowhere in the variant biome, the episode is the task's own biome's, as its references
    make_dataset(tmp_path / "d", ["build_obsidian"], 1, 40, 0, travel=0, random_episodes=0, workers=1, size=32,
                 regime="reference-start")
    meta = json.loads((tmp_path / "d" / "refstart_build_obsidian_000" / "meta.json").read_text())
    assert meta["biome"] is None and meta["level"] >= 1
