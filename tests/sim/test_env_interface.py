"""The gymnasium/MineRL interface: observations, action validation, determinism."""
from __future__ import annotations

import numpy as np
import pytest

from evalapp.sim import agent_view, make_env, noop
from evalapp.sim.tasks import SIM_TASK_IDS, TASKS, get_task


def test_reset_and_step_return_minerl_observations():
    env = make_env("collect_wood", seed=1, render_size=(64, 36))
    obs, info = env.reset()
    assert obs["pov"].shape == (36, 64, 3) and obs["pov"].dtype == np.uint8
    assert obs["inventory"]["iron_axe"] == 1
    assert obs["equipped_items"]["mainhand"]["type"] == "iron_axe"
    assert obs["life_stats"]["life"] == 20.0
    assert set(obs["location_stats"]) >= {"xpos", "ypos", "zpos", "pitch", "yaw"}
    assert info["events"] == [] and info["level"] == 0 and info["max_level"] == 2
    obs, reward, terminated, truncated, info = env.step(noop())
    assert isinstance(reward, float) and terminated is False and truncated is False


def test_missing_keys_mean_noop_and_episode_truncates():
    env = make_env("collect_dirt", seed=0, render_size=(32, 32), max_steps=3)
    env.reset()
    start = env.player.pos.copy()
    for _ in range(3):
        _, _, _, truncated, _ = env.step({})
    assert truncated
    assert np.allclose(env.player.pos, start)


@pytest.mark.parametrize("action, needle", [
    ({"forwad": 1}, "unknown action key 'forwad'; did you mean 'forward'"),
    ({"attack": 2}, "'attack' must be 0 or 1"),
    ({"jump": "yes"}, "'jump' must be 0 or 1"),
    ({"camera": [1.0]}, "'camera' must have shape (2,)"),
    ({"camera": [float("nan"), 0]}, "'camera' must be finite"),
    ({"camera": [0, 500]}, "[-180, 180]"),
    ({"use": np.array([1, 0])}, "'use' must be 0 or 1"),
    ([1, 2, 3], "action must be a dict"),
])
def test_malformed_actions_are_rejected_with_the_key_named(action, needle):
    env = make_env(None, seed=0, biome="flat", render_size=(16, 16))
    env.reset()
    with pytest.raises(ValueError) as e:
        env.step(action)
    assert needle in str(e.value)


def test_numpy_and_bool_buttons_are_accepted():
    env = make_env(None, seed=0, biome="flat", render_size=(16, 16))
    env.reset()
    env.step({"forward": np.int64(1), "jump": True, "camera": np.array([0.5, -2.0], np.float32)})
    assert env.player.yaw == pytest.approx(358.0)


def _rollout(seed, n=60, size=(48, 32)):
    env = make_env("collect_wood", seed=seed, render_size=size)
    obs, _ = env.reset()
    rng = np.random.default_rng(5)
    frames, events = [obs["pov"]], []
    for _ in range(n):
        a = {k: int(rng.random() < 0.3) for k in ("forward", "jump", "attack", "left", "use")}
        a["camera"] = [float(rng.normal(0, 5)), float(rng.normal(0, 10))]
        obs, _, _, _, info = env.step(a)
        frames.append(obs["pov"])
        events.append(info["events"])
    return np.stack(frames), events, env.player.pos.copy()


def test_same_seed_and_actions_give_identical_frames_and_events():
    f1, e1, p1 = _rollout(3)
    f2, e2, p2 = _rollout(3)
    assert np.array_equal(f1, f2) and e1 == e2 and np.array_equal(p1, p2)
    f3, _, _ = _rollout(4)
    assert not np.array_equal(f1[0], f3[0])      # another seed is another world


def test_fast_path_and_agent_view():
    env = make_env("collect_wood", seed=0, render_size=(128, 128))
    obs, _ = env.reset()
    assert obs["pov"].shape == (128, 128, 3)
    big = env.render((640, 360))
    small = agent_view(big, (128, 128))
    assert small.shape == (128, 128, 3)
    # the directly rendered agent view looks like the resized full frame
    diff = np.abs(small.astype(int) - obs["pov"].astype(int)).mean()
    assert diff < 30, diff


def test_task_registry_lists_the_30_sim_tasks_and_says_did_you_mean():
    assert len(SIM_TASK_IDS) == 30 and set(SIM_TASK_IDS) <= set(TASKS)
    assert "explore_the_treasure" in SIM_TASK_IDS and "craft_ladders" in SIM_TASK_IDS
    assert {"collect_dirt", "collect_wood"} <= set(TASKS)
    with pytest.raises(ValueError, match="did you mean 'collect_wood'"):
        get_task("collect_woood")
