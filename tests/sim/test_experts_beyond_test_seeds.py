"""Every scripted expert reaches its task's top rung in worlds its other tests never use (world seeds 100-109),
as it does on seeds 0-9. The table behind this is in docs/sim-tasks-a.md / -b.md, made by
``benchmarks/task_levels.py --policy scripted --seeds 0-9,100-109``. All tasks:
    pytest -m slow tests/sim/test_experts_beyond_test_seeds.py
"""
from __future__ import annotations

import pytest

from evalapp.agents.episodes import play
from evalapp.sim.tasks import TASKS

SIZE = (8, 8)


def expert_levels(task: str, seeds: range | list[int]) -> list[int]:
    return [play(task, "scripted", seed=s, steps=600, render_size=SIZE, until_top=True).level for s in seeds]


# set_fires' expert stopped short in these: a weed in front of the trunk hid the log's face (105); the fire
# burnt its chosen trunk before it struck (100)
@pytest.mark.parametrize("seed", [100, 105])
def test_set_fires_expert_gets_past_weeds_and_burnt_trunks(seed):
    assert expert_levels("set_fires", [seed]) == [TASKS["set_fires"].max_level]


@pytest.mark.slow
@pytest.mark.parametrize("task", sorted(TASKS))
def test_expert_at_the_top_in_9_of_10_worlds_of_seeds_100_to_109(task):
    levels = expert_levels(task, range(100, 110))
    assert sum(lv >= TASKS[task].max_level for lv in levels) >= 9, levels
