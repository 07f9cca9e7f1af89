"""The group starts: within each SkillForge group the five tasks start from one state (world, hotbar, inventory,
animals), in a biome none of the group's own starts (where the references are recorded) uses, and each task's
scripted expert reaches its top rung from there."""
from __future__ import annotations

import numpy as np
import pytest

from evalapp.sim.env import make_env
from evalapp.sim.experts.shared import make_start_expert
from evalapp.sim.tasks import SIM_TASK_IDS, TASKS
from evalapp.sim.tasks.base import SIM_GROUPS, finished
from evalapp.sim.tasks.groups import GROUP_STARTS, group_tasks

FAST_SEED = 7001         # a world no other check plays
SLOW_SEEDS = range(7100, 7110)


def _play(task, seed, steps=600, size=32):
    env = make_env(task, seed=seed, render_size=(size, size), max_steps=steps, start="group")
    obs, info = env.reset()
    expert = make_start_expert(env.task)
    expert.reset(env)
    for _ in range(steps):
        obs, _, _, _, info = env.step(expert(obs, env))
        if finished(info):
            break
    return info


def test_every_task_has_its_groups_start_and_the_groups_are_the_papers_six():
    assert tuple(GROUP_STARTS) == SIM_GROUPS
    assert sorted(t for g in SIM_GROUPS for t in group_tasks(g)) == sorted(SIM_TASK_IDS)
    assert all(len(group_tasks(g)) == 5 for g in SIM_GROUPS)


@pytest.mark.parametrize("group", SIM_GROUPS)
def test_a_groups_tasks_start_from_the_same_observation_in_another_biome_than_their_references(group):
    firsts = []
    for task in group_tasks(group):
        env = make_env(task, seed=FAST_SEED, render_size=(48, 48), start="group")
        obs, info = env.reset()
        assert env.task.id == task and info["task"] == task and info["level"] == 0
        assert env.world.biome == GROUP_STARTS[group].biome != TASKS[task].precondition.biome
        firsts.append(obs)
    for obs in firsts[1:]:
        assert np.array_equal(obs["pov"], firsts[0]["pov"])
        assert obs["inventory"] == firsts[0]["inventory"] and obs["equipped_items"] == firsts[0]["equipped_items"]
    own = [make_env(t, seed=FAST_SEED, render_size=(48, 48)).reset()[0] for t in group_tasks(group)]
    assert any(not np.array_equal(o["pov"], own[0]["pov"]) or o["inventory"] != own[0]["inventory"] for o in own[1:])


def test_no_reference_video_is_recorded_in_its_tasks_group_start_biome():
    from evalapp.agents.references import ALT_BIOME

    for task in SIM_TASK_IDS:
        own = TASKS[task].precondition.biome           # references: the task's own start, or ALT_BIOME's variant
        assert GROUP_STARTS[TASKS[task].spec.group].biome not in {own, ALT_BIOME.get(own)}, task


def test_an_unknown_start_is_refused():
    with pytest.raises(ValueError, match="unknown start 'grup'; starts: task, group"):
        make_env("collect_wood", start="grup")


@pytest.mark.parametrize("task", SIM_TASK_IDS)
def test_each_expert_reaches_its_top_rung_from_its_group_start(task):
    info = _play(task, FAST_SEED)
    assert info["level"] == info["max_level"], info


@pytest.mark.slow
@pytest.mark.parametrize("task", SIM_TASK_IDS)
def test_each_expert_reaches_its_top_rung_from_most_group_starts(task):
    tops = sum(int(_play(task, s)["level"] == TASKS[task].max_level) for s in SLOW_SEEDS)
    assert tops >= 8, f"{task}: top rung in {tops} of {len(SLOW_SEEDS)} worlds"
