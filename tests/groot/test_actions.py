"""VPT's action space: every joint index round-trips; the camera follows the mu-law formula."""
from __future__ import annotations

import math

import numpy as np
import pytest

from groot import actions as A


def test_sizes_and_null():
    assert A.N_BUTTONS == 8641 and A.N_CAMERA == 121 and A.NULL_CAMERA == 60
    null = A.null_action()
    assert set(null) == set(A.MINERL_KEYS)
    assert all(v == 0 for k, v in null.items() if k != "camera")
    assert np.allclose(null["camera"], 0.0)
    assert A.env_to_agent(null) == (0, 60)
    assert A.is_null({}) and not A.is_null({"attack": 1})


def _non_null_camera_for(button: int) -> int:
    return 60 if not A.BUTTON_CAMERA_ON[button] else (button * 7) % 121 if (button * 7) % 121 != 60 else 61


def test_every_button_index_round_trips():
    for button in range(A.N_BUTTONS):
        camera = _non_null_camera_for(button)
        env = A.agent_to_env(button, camera)
        assert A.env_to_agent(env) == (button, camera), button
    # the batched path agrees with the scalar one
    buttons = np.arange(A.N_BUTTONS)
    cameras = np.array([_non_null_camera_for(b) for b in buttons])
    envs = A.agent_to_env_batch(buttons, cameras)
    back_b, back_c = A.env_to_agent_batch(envs)
    assert np.array_equal(back_b, buttons) and np.array_equal(back_c, cameras)


def test_every_camera_index_round_trips():
    camera_on_button = A.env_to_agent({"attack": 1, "camera": [3.0, 0.0]})[0]
    for camera in range(A.N_CAMERA):
        if camera == A.NULL_CAMERA:
            continue
        assert A.env_to_agent(A.agent_to_env(camera_on_button, camera)) == (camera_on_button, camera)


def _mu_law_bin(x: float) -> int:
    x = max(-10.0, min(10.0, x)) / 10.0
    v = math.copysign(math.log(1 + 10 * abs(x)) / math.log(11), x) * 10
    return int(np.round((v + 10) / 2))


def test_camera_quantisation_matches_formula_on_a_grid():
    grid = np.linspace(-15, 15, 601)  # includes clipping beyond +-10 and exact bin edges
    bins = A.camera_to_bins(np.stack([grid, grid[::-1]], -1))
    assert bins[:, 0].tolist() == [_mu_law_bin(x) for x in grid]
    assert bins[:, 1].tolist() == [_mu_law_bin(x) for x in grid[::-1]]
    assert bins.min() == 0 and bins.max() == 10 and A.camera_to_bins([0.0, 0.0]).tolist() == [5, 5]
    for b in range(11):  # the inverse lands on the bin centre and quantises back to the same bin
        v = (2 * b - 10) / 10
        expect = math.copysign((11 ** abs(v) - 1) / 10 * 10, v)
        deg = A.bins_to_camera([b, b])
        assert deg[0] == pytest.approx(expect, abs=1e-9)
        assert A.camera_to_bins(deg).tolist() == [b, b]


def test_vpt_group_rules():
    fb = A.agent_to_env(*A.env_to_agent({"forward": 1, "back": 1, "jump": 1}))
    assert fb["forward"] == 0 and fb["back"] == 0 and fb["jump"] == 1
    lr = A.agent_to_env(*A.env_to_agent({"left": 1, "right": 1}))
    assert lr["left"] == 0 and lr["right"] == 0
    hb = A.agent_to_env(*A.env_to_agent({"hotbar.1": 1, "hotbar.2": 1}))
    assert hb["hotbar.2"] == 1 and hb["hotbar.1"] == 0  # the later key wins
    inv = A.env_to_agent({"inventory": 1, "attack": 1, "camera": [5.0, 5.0]})
    assert inv == (A.N_BUTTONS - 1, 60)  # inventory excludes everything, camera included
    b, c = A.env_to_agent({"attack": 1})
    env = A.agent_to_env(b, 0)  # camera-meta off: the camera head's choice is ignored
    assert np.allclose(env["camera"], 0.0)


def test_bad_indices_are_clear_errors():
    with pytest.raises(ValueError, match="button index 8641"):
        A.agent_to_env(8641, 60)
    with pytest.raises(ValueError, match="camera index -1"):
        A.agent_to_env(0, -1)
