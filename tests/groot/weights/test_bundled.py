"""Fast: the shipped checkpoint loads, is the small preset, is small enough to ship, and acts validly."""
from __future__ import annotations

import numpy as np

from groot import actions as A


def test_bundled_checkpoint_is_the_small_preset_in_a_shippable_size(bundled_path):
    from groot.config import GrootConfig, get_preset
    from groot.checkpoint import read_checkpoint

    ckpt = read_checkpoint(bundled_path)
    # the small preset with its gates opened at 1.0: the recipe that keeps the goal in use (docs/groot.md)
    assert GrootConfig.from_dict(ckpt["config"]) == get_preset("small").replace(gate_init=1.0)
    assert ckpt["weights_dtype"] in ("bfloat16", "float16")
    assert "optimizer" not in ckpt and ckpt["step"] > 0
    assert bundled_path.stat().st_size <= 40e6


def test_bundled_agent_acts_with_valid_minerl_actions(bundled_path):
    from groot.agent import GrootAgent

    rng = np.random.default_rng(0)
    agent = GrootAgent.load(bundled_path, seed=0)
    ref = rng.integers(0, 256, (16, 128, 128, 3), dtype=np.uint8)
    bias = rng.integers(0, 256, (16, 128, 128, 3), dtype=np.uint8)
    agent.reset([ref, ref], bias_video=bias, cond_scale=1.5)
    for _ in range(4):
        obs = [{"pov": rng.integers(0, 256, (360, 640, 3), dtype=np.uint8)} for _ in range(2)]
        acts = agent.act(obs)
        assert len(acts) == 2
        for a in acts:
            assert set(a) == set(A.MINERL_KEYS)
            cam = np.asarray(a["camera"])
            assert cam.shape == (2,) and np.all(np.abs(cam) <= 10.0 + 1e-6)
            assert all(int(a[k]) in (0, 1) for k in a if k != "camera")
            b, c = A.env_to_agent(a)
            assert 0 <= b < A.N_BUTTONS and 0 <= c < A.N_CAMERA


def test_groot_agent_finds_the_bundled_checkpoint_by_name(bundled_path):
    from groot.agent import GrootAgent
    from groot.checkpoint import BUNDLED

    assert BUNDLED == bundled_path.resolve()
    agent = GrootAgent.load("bundled")
    assert agent.config.image_size == 128 and agent.config.d_model == 256
