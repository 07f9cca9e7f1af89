"""No rung for doing nothing: rubric levels reward progress from the spawn, not a state the spawn already has.

The evaluation worlds are the rollout's (``evalapp.agents.seeds.world_seed(0, task, k)``, k = 0..9: the worlds
``evalapp rollout`` films with its default base seed). The all-task check plays the noop agent for 600 steps in
each of them and is slow:  pytest -m slow tests/sim/test_rungs_from_spawn.py
The rollouts play each task from its group start; the same checks run there too.
"""
from __future__ import annotations

import numpy as np
import pytest

from evalapp.agents.seeds import world_seed
from evalapp.sim.env import make_env
from evalapp.agents.episodes import play
from evalapp.sim.tasks import TASKS
from evalapp.sim.tasks.base import log_columns
from evalapp.sim.tasks.collect import APPROACH_GAIN, TRUNK_SEARCH
from tests.helpers.sim import place_player

SIZE = (8, 8)


def eval_worlds(task: str, n: int = 10) -> list[int]:
    return [world_seed(0, task, k) for k in range(n)]


def noop_levels(task: str, steps: int, start: str = "task") -> list[int]:
    return [play(task, "noop", seed=s, steps=steps, render_size=SIZE, start=start).level for s in eval_worlds(task)]


# collect_wood gave its rung 1 at the spawn in 7 of these 10 worlds before "approach" meant getting nearer
@pytest.mark.parametrize("task", ["collect_wood", "climb_the_mountain", "collect_seagrass"])
def test_noop_gets_no_rung_in_the_evaluation_worlds(task):
    levels = noop_levels(task, steps=20)
    assert sum(lv >= 1 for lv in levels) <= 1, levels


@pytest.mark.slow
@pytest.mark.parametrize("task", sorted(TASKS))
def test_noop_reaches_rung_1_in_at_most_1_of_10_evaluation_worlds(task):
    levels = noop_levels(task, steps=600)
    assert sum(lv >= 1 for lv in levels) <= 1, levels


# the rollouts play every task from its group start (evalapp.agents.filming.ARENA_START): no rung there either
@pytest.mark.parametrize("task", ["collect_wood", "climb_the_mountain", "travel_by_boat", "use_shield"])
def test_noop_gets_no_rung_from_the_group_starts(task):
    levels = noop_levels(task, steps=20, start="group")
    assert sum(lv >= 1 for lv in levels) <= 1, levels


@pytest.mark.slow
@pytest.mark.parametrize("task", sorted(TASKS))
def test_noop_reaches_rung_1_in_at_most_1_of_10_group_start_worlds(task):
    levels = noop_levels(task, steps=600, start="group")
    assert sum(lv >= 1 for lv in levels) <= 1, levels


def test_approaching_a_tree_means_coming_nearer_than_at_the_spawn():
    env = make_env("collect_wood", seed=world_seed(0, "collect_wood", 1), render_size=SIZE)
    env.reset()
    x0, y0, z0 = env.start_pos
    trunks = log_columns(env.world, env.start_pos, TRUNK_SEARCH)
    d0 = np.hypot(trunks[:, 0] - x0, trunks[:, 1] - z0)
    near = trunks[np.argmin(d0)]
    assert d0.min() <= 3.0               # the old rule's "within 3 blocks of a log": true at the spawn
    for _ in range(5):
        env.step({})
    assert env.scorer.level == 0
    # a step towards the tree beside the spawn is not approaching it
    u = (near - (x0, z0)) / d0.min()
    place_player(env, x0 + u[0] * (APPROACH_GAIN - 0.5), y0, z0 + u[1] * (APPROACH_GAIN - 0.5))
    assert env.scorer.level == 0
    # coming right up to its trunk is
    stop = d0.min() - 0.8
    place_player(env, x0 + u[0] * stop, y0, z0 + u[1] * stop)
    assert env.scorer.level == 1
