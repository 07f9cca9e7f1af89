"""Slow (``pytest -m slow tests/groot/weights``, ~10 s on a quiet 2-core machine): the bundled checkpoint records how it
was trained, predicts fresh expert episodes far better than an untrained model of its own config that the test
builds, and plays in the world through the rollout registry's default GROOT agent."""
from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.slow


def test_bundled_checkpoint_records_its_training(bundled_path):
    from groot.checkpoint import read_checkpoint

    ckpt = read_checkpoint(bundled_path)
    ta = ckpt["train_args"]
    assert (ta["preset"], ta["bc_weight"], ta["kl_weight"]) == ("small", 1.0, 0.01)  # the paper's loss weights
    assert ta["warmup"] >= 1 and ta["drop_null"] is True
    assert 0 < ckpt["step"] <= ta["steps"]
    assert ckpt["has_prior"] is True  # so it can be trained further (groot train --resume needs the prior)
    rec = ckpt["skillforge"]  # what it says about its quality is measured, not read, by the test below
    assert rec["data_command"].startswith("evalapp dataset") and rec["git_commit"]


def test_bundled_predicts_fresh_expert_episodes_better_than_an_untrained_model_of_its_config(bundled_path, tmp_path):
    """Both models score the same episodes: the scripted expert on collect_wood and collect_dirt in worlds of their
    own (base seed 777: neither training data nor evaluation episodes). The untrained model is the checkpoint's
    config initialised with a fixed seed here, not a number from the checkpoint's record."""
    import torch

    from evalapp.research.dataset import make_dataset
    from evalapp.research.weights_eval import heldout_bc
    from groot.config import GrootConfig
    from groot.model import Groot
    from groot.checkpoint import load_checkpoint

    trained, ckpt = load_checkpoint(bundled_path)
    torch.manual_seed(0)
    untrained = Groot(GrootConfig.from_dict(ckpt["config"])).eval()
    assert untrained.config == trained.config
    shapes = {k: v.shape for k, v in trained.state_dict().items()}
    assert {k: v.shape for k, v in untrained.state_dict().items()} == shapes
    assert not all(torch.equal(a, b) for a, b in zip(trained.parameters(), untrained.parameters()))

    make_dataset(tmp_path, ["collect_wood", "collect_dirt"], episodes_per_task=1, steps=160, seed=777, travel=0,
                 random_episodes=0, workers=1)
    got = {name: heldout_bc(model, tmp_path) for name, model in (("trained", trained), ("untrained", untrained))}
    assert got["trained"]["episodes"] == got["untrained"]["episodes"] == 2
    assert got["trained"]["segments"] == got["untrained"]["segments"] > 0
    assert got["trained"]["bc"] < got["untrained"]["bc"] - 1.0, got


def test_default_groot_agent_uses_the_bundled_checkpoint_and_plays(bundled_path):
    from evalapp.agents.registry import make_spec
    from evalapp.agents.registry import make_policy
    from evalapp.agents.seeds import world_seed
    from evalapp.agents.filming import EpisodeSpec
    from evalapp.sim.env import make_env

    spec = make_spec("GROOT", "groot", {"batch": 2})
    assert spec.settings["checkpoint"] == str(bundled_path)

    class Refs:  # reference videos as the rollout passes them (any frames will do for "it plays")
        def frames(self, key):
            return np.random.default_rng(len(key)).integers(0, 256, (32, 128, 128, 3), dtype=np.uint8)

    policy = make_policy(spec, Refs())
    eps = [EpisodeSpec("GROOT", "collect_wood", k, world_seed(0, "collect_wood", k), 40) for k in range(2)]
    envs = [make_env(e.task, seed=e.seed, render_size=(128, 128), max_steps=e.steps) for e in eps]
    obs = [env.reset()[0] for env in envs]
    policy.reset(envs, eps)
    moved = 0
    for _ in range(40):
        acts = policy.act(obs, envs)
        for i, (env, a) in enumerate(zip(envs, acts)):
            obs[i], *_ = env.step(a)  # the world accepts every action (it raises on a malformed one)
            moved += int(any(int(v) for k, v in a.items() if k != "camera"))
    assert moved > 0  # a trained policy does not just stand still
