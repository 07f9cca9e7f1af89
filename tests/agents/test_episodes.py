"""run_episodes is the one episode loop: what it plays is what a plain ``env.step`` loop plays (same frames, same
stopping step), in lockstep a world that ends early leaves the others as they would be alone, and the random
policy's two parameterisations draw what their callers drew."""
from __future__ import annotations

import numpy as np

from evalapp.agents.episodes import Step, play, run_episodes, run_players
from evalapp.agents.policies import RandomPolicy, kind_random, make_player
from evalapp.agents.registry import SETTINGS, make_spec
from evalapp.sim.actions import BUTTONS
from evalapp.sim.env import make_env
from evalapp.sim.experts import make_expert
from evalapp.sim.tasks.base import finished

SIZE = (64, 36)


def plain_expert_loop(task, seed, steps):
    """The loop `evalapp sim record` ran before run_episodes: frames until truncation or the top rung."""
    env = make_env(task, seed=seed, render_size=SIZE, max_steps=steps)
    obs, info = env.reset()
    expert = make_expert(task)
    expert.reset(env)
    frames = [obs["pov"]]
    for _ in range(steps):
        obs, _, _, truncated, info = env.step(expert(obs, env))
        frames.append(obs["pov"])
        if truncated or finished(info):
            break
    return np.stack(frames), info


def test_play_is_the_plain_loop():
    want, info = plain_expert_loop("collect_wood", 3, 60)
    got = []
    ep = play("collect_wood", "scripted", 3, 60, SIZE, on_frame=got.append, until_top=True)
    assert np.array_equal(np.stack(got), want)
    assert ep.steps == len(want) - 1 < 60 and ep.success and ep.level == info["level"] == ep.max_level


def test_a_world_that_ends_leaves_the_others_as_alone():
    def world(seed):
        env = make_env("collect_dirt", seed=seed, render_size=SIZE, max_steps=30)
        obs, info = env.reset()
        return env, obs, info

    def expert_for(env):
        ex = make_expert("collect_dirt")
        ex.reset(env)
        return ex

    alone_env, obs, info = world(5)
    alone = []
    run_players([alone_env], [expert_for(alone_env)], 30, [obs], [info],
                lambda s: alone.append(s.obs["pov"]) or False)
    worlds = [world(4), world(5)]
    envs = [w[0] for w in worlds]
    experts = [expert_for(e) for e in envs]
    seen: dict[int, list] = {0: [], 1: []}
    live = []

    def act(t, obs, infos):  # world 0 stops acting at step 10 (a failed agent): its None ends it unstepped
        return [None if (i == 0 and t == 10) else ex(o, env) for i, (ex, o, env) in enumerate(zip(experts, obs, envs))]

    def after(s: Step) -> bool:
        seen[s.i].append(s.obs["pov"])
        return False

    run_episodes(envs, act, 30, [w[1] for w in worlds], [w[2] for w in worlds], after, on_step=live.append)
    assert len(seen[0]) == 10 and len(seen[1]) == 30 and live == [2] * 10 + [1] * 20
    assert np.array_equal(np.stack(seen[1]), np.stack(alone))


def test_episodes_over_before_the_first_step_are_never_stepped():
    env = make_env("collect_dirt", seed=1, render_size=SIZE, max_steps=5)
    obs, info = env.reset()
    calls = []
    run_episodes([env], lambda t, o, i: calls.append(t) or [{}], 5, [obs], [info], ended=[0])
    assert calls == [] and env.steps == 0


class Ep:
    def __init__(self, task, seed):
        self.task, self.seed = task, seed


def test_the_random_kind_draws_what_it_drew():
    """The ``random`` kind's draw, written out: forward, the eight buttons, a uniform camera, then the screen keys
    from their own stream, seeded by agent, task and world."""
    from evalapp.agents.seeds import stable_int

    s = {k: v[1] for k, v in SETTINGS["random"].items()}
    pol = RandomPolicy(make_spec("random", "random"))
    pol.reset([None], [Ep("craft_ladders", 7)])
    seed = stable_int("random", "craft_ladders", 7)
    rng, srng = np.random.default_rng([seed]), np.random.default_rng([seed, 1])
    for _ in range(50):
        a = pol.act([{}], [None])[0]
        want = {"forward": int(rng.random() < s["p_forward"])}
        for b in ("attack", "back", "jump", "left", "right", "sneak", "sprint", "use"):
            want[b] = int(rng.random() < s["p_button"])
        camera = rng.uniform(-s["camera_deg"], s["camera_deg"], 2)
        want["inventory"], want["ESC"] = int(srng.random() < s["p_inventory"]), int(srng.random() < s["p_esc"])
        assert {k: a[k] for k in want} == want and np.array_equal(a["camera"], camera)
        assert sum(v for k, v in a.items() if k not in want and k != "camera") == 0
    assert kind_random(s) == pol.actions


def test_sim_records_random_player_draws_what_it_drew():
    """`evalapp sim record --policy random`: every other button at 0.15 in the world's order, camera N(0, 5)
    clipped to 20, the screen keys at 0.01 and 0.03 from their own stream."""
    player = make_player("random", "craft_ladders", 9)
    rng, srng = np.random.default_rng([9, 99]), np.random.default_rng([9, 98])
    for _ in range(50):
        a = player({}, None)
        want = {k: int(rng.random() < 0.15) for k in BUTTONS if k not in ("ESC", "inventory")}
        camera = np.clip(rng.normal(0, 5, 2), -20, 20)
        want["inventory"], want["ESC"] = int(srng.random() < 0.01), int(srng.random() < 0.03)
        assert {k: a[k] for k in want} == want and np.array_equal(a["camera"], camera)
        assert set(a) == set(BUTTONS) | {"camera"}
