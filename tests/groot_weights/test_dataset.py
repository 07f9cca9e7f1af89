"""The training-data maker: world seeds outside every evaluation seed, and episodes groot's loader reads."""
from __future__ import annotations

import json

import pytest


def test_dataset_seeds_never_equal_an_evaluation_or_reference_seed(tmp_path):
    from evalapp.rollout.dataset import SEED_OFFSET, _eval_seeds, plan_dataset
    from evalapp.rollout.references import reference_seed
    from evalapp.rollout.runner import world_seed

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
