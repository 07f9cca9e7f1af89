"""The Gymnasium environments: every task passes check_env, seeds reproduce, reward/terminated/truncated/info mean
what docs/sim.md says, AsyncVectorEnv with 2 workers runs 1,000 steps, and the docs' code runs as written."""
from __future__ import annotations

import functools
import re
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import evalapp.sim.gym as skillforge_gym
from evalapp.sim.tasks import SIM_TASK_IDS
from evalapp.sim.tasks.groups import GROUP_STARTS, group_tasks

ROOT = Path(__file__).resolve().parents[2]
SMALL = (32, 32)  # the checks are about the interface, not the pictures
# Gymnasium's advice to normalise Box actions into [-1, 1]: MineRL's camera is in degrees, on purpose
CAMERA_ADVICE = "we recommend using a symmetric and normalized space"


def test_every_task_is_registered():
    assert len(SIM_TASK_IDS) == 30
    assert skillforge_gym.ENV_IDS == [f"SkillForge/{t}-v0" for t in SIM_TASK_IDS]
    assert all(i in gymnasium.registry for i in skillforge_gym.ENV_IDS)
    assert skillforge_gym.register_all() == skillforge_gym.ENV_IDS  # again: nothing changes, no warning


# check_env on one task of each group by default (the interface is one class; a group's tasks share a start), on all
# 30 in the slow suite
ONE_PER_GROUP = {group_tasks(g)[0] for g in GROUP_STARTS}


@pytest.mark.parametrize("task", [t if t in ONE_PER_GROUP else pytest.param(t, marks=pytest.mark.slow)
                                  for t in SIM_TASK_IDS])
def test_check_env_passes_and_a_few_steps_stay_in_the_spaces(task):
    env = gymnasium.make(f"SkillForge/{task}-v0", size=SMALL, seed=11)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    # ResourceWarnings are the garbage collector's about files of earlier tests, not check_env's findings
    others = [str(w.message) for w in caught
              if CAMERA_ADVICE not in str(w.message) and not issubclass(w.category, ResourceWarning)]
    assert not others, others
    obs, info = env.reset(seed=5)
    assert obs in env.observation_space and info["level"] == 0 and info["task"] == task
    env.action_space.seed(0)
    for _ in range(4):
        before = info["level"]
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert obs in env.observation_space
        assert reward == info["level"] - before and isinstance(info["events"], list)
        assert not truncated
    env.close()


def test_reset_with_a_seed_gives_the_same_first_observation_twice():
    env = gymnasium.make("SkillForge/collect_wood-v0", size=(64, 64))
    first, _ = env.reset(seed=7)
    env.step(env.action_space.sample())
    again, _ = env.reset(seed=7)
    other, _ = env.reset(seed=8)
    assert data_equivalence(first, again, exact=True)
    assert not np.array_equal(first["pov"], other["pov"])
    # the seed given to make is the first reset's world; later resets draw new worlds, reproducibly
    a = gymnasium.make("SkillForge/collect_wood-v0", size=(64, 64), seed=7)
    b = gymnasium.make("SkillForge/collect_wood-v0", size=(64, 64), seed=7)
    assert data_equivalence(a.reset()[0], first, exact=True)
    b.reset()
    assert data_equivalence(a.reset()[0], b.reset()[0], exact=True)


def test_truncated_at_the_step_limit_and_terminated_at_the_top_rung():
    env = gymnasium.make("SkillForge/collect_dirt-v0", size=SMALL, max_steps=5)
    env.reset(seed=0)
    flags = [env.step({})[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]

    # the world's own expert digs dirt to the top rung: the episode terminates there, its return is that level
    from evalapp.sim.experts import make_expert

    env = gymnasium.make("SkillForge/collect_dirt-v0", size=SMALL)
    obs, info = env.reset(seed=0)
    sim = env.unwrapped.sim
    expert = make_expert("collect_dirt")
    expert.reset(sim)
    total, terminated, truncated = 0.0, False, False
    raw = sim._obs()
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(expert(raw, sim))
        raw = {**obs, "inventory": {k: int(v[0]) for k, v in obs["inventory"].items()}}
        total += reward
    assert terminated and not truncated, info
    assert info["level"] == info["max_level"] and info["success"] and total == info["level"]
    assert info["step"] < sim.max_steps


def test_async_vector_env_of_two_workers_steps_1000_times():
    envs = gymnasium.vector.AsyncVectorEnv(
        [functools.partial(gymnasium.make, "evalapp.sim.gym:SkillForge/collect_wood-v0", size=(64, 64), seed=i,
                           max_steps=300) for i in range(2)], context="spawn")
    try:
        obs, infos = envs.reset(seed=[0, 1])
        assert obs["pov"].shape == (2, 64, 64, 3)
        envs.action_space.seed(0)
        ends = 0
        for _ in range(1000):
            obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())
            ends += int(np.sum(terminated | truncated))
        assert obs["pov"].shape == (2, 64, 64, 3) and obs["pov"].dtype == np.uint8
        assert ends >= 6  # 300-step episodes: each worker ended (and reset) three times
        assert set(infos["level"].tolist()) <= set(range(10))
    finally:
        envs.close()


def _python_blocks(doc: Path, heading: str) -> list[str]:
    text = doc.read_text()
    section = text[text.index(heading):]
    section = section[:section.index("\n## ", 1)]
    return re.findall(r"```python\n(.*?)```", section, re.S)


def test_the_gymnasium_code_in_docs_sim_md_runs(tmp_path):
    blocks = _python_blocks(ROOT / "docs" / "sim.md", "## Gymnasium")
    assert len(blocks) == 2
    outputs = []
    for i, code in enumerate(blocks):
        script = tmp_path / f"block{i}.py"
        script.write_text(code)
        r = subprocess.run([sys.executable, str(script)], cwd=ROOT, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr[-3000:]
        outputs.append(r.stdout)
    assert re.search(r"episode 0: level \d of \d .*pov \(360, 640, 3\)", outputs[0]), outputs[0]
    assert "episode 1:" in outputs[0]
    assert "pov (2, 128, 128, 3)" in outputs[1], outputs[1]


def test_a_vector_env_stacks_the_gui_info_whatever_its_entries_hold():
    # the gui dict's entries change type (the carried stack is None or a dict); as a dict a vector env failed to
    # stack it (AttributeError in gymnasium's _add_info, seen with random actions); as JSON text it stacks
    import json

    from gymnasium.vector import SyncVectorEnv

    from evalapp.sim.gym import _info

    envs = SyncVectorEnv([lambda: gymnasium.make("evalapp.sim.gym:SkillForge/collect_wood-v0", size=(32, 32))] * 2)
    empty = {"screen": "inventory", "cursor": [0.5, 0.5], "carried": None}
    holding = {"screen": "inventory", "cursor": [0.4, 0.6], "carried": {"item": "oak_log", "count": 1}}
    merged = envs._add_info({}, _info({"step": 1, "gui": empty}), 0)
    merged = envs._add_info(merged, _info({"step": 1, "gui": holding}), 1)
    assert [json.loads(g) for g in merged["gui"]] == [empty, holding] and list(merged["_gui"]) == [True, True]
    merged = envs._add_info({}, _info({"step": 2, "gui": None}), 0)
    assert "gui" not in merged
    envs.close()
