"""The shared start (issue 13): one world, spawn, inventory and set of animals from which each of the
shared-start tasks' scripted experts reaches a positive rubric level; identical starts for every task."""
from __future__ import annotations

import numpy as np
import pytest

from evalapp.sim.env import SimEnv
from evalapp.sim.experts.shared import make_shared_start_expert
from evalapp.sim.tasks import TASKS
from evalapp.sim.tasks.shared import SHARED_BIOME, SHARED_START_TASKS, shared_start_task


def _play(task, seed, steps, size=32):
    env = SimEnv(shared_start_task(task), seed=seed, render_size=(size, size), max_steps=steps)
    obs, info = env.reset()
    expert = make_shared_start_expert(task)
    expert.reset(env)
    level = 0
    for _ in range(steps):
        obs, _, _, trunc, info = env.step(expert(obs, env))
        level = max(level, info["level"])
        if trunc or info["success"]:
            break
    return level, env


def test_at_least_eight_tasks_share_one_start():
    assert len(SHARED_START_TASKS) >= 8 and all(t in TASKS for t in SHARED_START_TASKS)
    starts = []
    for task in SHARED_START_TASKS:
        env = SimEnv(shared_start_task(task), seed=123, render_size=(32, 32))
        obs, _ = env.reset()
        inv = env.player.inventory
        starts.append((obs["pov"], [None if s is None else (s.item, s.count) for s in inv.slots], inv.selected,
                       sorted((type(e).__name__, tuple(np.round(e.pos, 3))) for e in env.entities)))
        assert env.world.biome == SHARED_BIOME and env.scorer.task.id == task
    first = starts[0]
    for s in starts[1:]:
        assert np.array_equal(s[0], first[0]) and s[1:] == first[1:]  # same frame, inventory, animals
    with pytest.raises(ValueError, match="shared start"):
        shared_start_task("collect_seagrass")


# a step budget per task that its expert needs on the seeds tried while building the shared start
_BUDGET = {"collect_grass": 80, "run_and_explore": 260, "build_pillar": 60, "set_fires": 60}


@pytest.mark.parametrize("task", SHARED_START_TASKS)
def test_each_expert_reaches_a_positive_level_from_the_shared_start(task):
    level, _ = _play(task, seed=1, steps=_BUDGET.get(task, 40))
    assert level >= 1, f"{task}: level {level}"


@pytest.mark.slow
@pytest.mark.parametrize("task", SHARED_START_TASKS)
def test_each_expert_succeeds_from_most_shared_starts(task):
    levels = [_play(task, seed, 300)[0] for seed in range(10, 18)]
    assert sum(lv >= 1 for lv in levels) >= 7, levels
