"""groot.experiments.goal_probe: the BC loss by step under a segment's own goal, another same-task episode's and another task's."""
from __future__ import annotations

import math

import pytest
import torch

from groot.data import make_synthetic_episodes
from groot.experiments.goal_probe import goal_probe, task_of
from groot.model import Groot


@pytest.fixture(scope="module")
def two_tasks(tmp_path_factory):
    """6 synthetic episodes of 3 skills, renamed <skill>_<k> as the dataset names its episode folders."""
    root = make_synthetic_episodes(tmp_path_factory.mktemp("probe") / "eps", n_episodes=6, length=40, size=32)
    for i, folder in enumerate(sorted(p for p in root.iterdir() if p.is_dir())):
        folder.rename(root / f"skill{i % 3}_{i // 3:03d}")
    return root


def test_task_of_strips_the_episode_number():
    assert task_of("/d/shared_collect_wood_003") == "shared_collect_wood"
    assert task_of("travel_000") == "travel"


def test_a_goal_the_policy_ignores_gives_the_same_loss_whatever_goal(tiny_config, two_tasks):
    torch.manual_seed(0)
    model = Groot(tiny_config)  # gates at exactly 0: the policy is unconditioned, whatever the goal
    r = goal_probe(model, two_tasks, buckets=((0, 4), (4, 40)))
    assert r["episodes"] == 6 and r["tasks"] == 3
    assert r["own"] == r["same_task"] == r["other_task"]
    assert all(math.isfinite(x) and x > 0 for x in r["own"])


def test_a_goal_the_policy_uses_changes_the_loss_with_the_goal(tiny_config, two_tasks, open_gates):
    torch.manual_seed(0)
    model = Groot(tiny_config)
    open_gates(model)
    r = goal_probe(model, two_tasks, buckets=((0, 4), (4, 40)))
    # another skill's episode (another colour) moves the loss further off the own goal's than another episode of
    # the same skill (the same colour, a little brighter or darker)
    off = {k: sum(abs(a - b) for a, b in zip(r[k], r["own"])) for k in ("same_task", "other_task")}
    assert off["other_task"] > max(off["same_task"], 1e-3)


def test_an_unconditioned_model_is_scored_without_a_goal(tiny_config, two_tasks):
    from dataclasses import replace

    torch.manual_seed(0)
    model = Groot(replace(tiny_config, conditioning="none"))
    r = goal_probe(model, two_tasks, buckets=((0, 4),))
    assert set(r) == {"own", "buckets", "episodes", "tasks"}
