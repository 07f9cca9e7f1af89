"""Fixtures for the embedded-world tests: small frames (fast), a flat world to stage mechanics on
(the staging helpers, ``give``/``place_player``/``run``, are in tests/helpers/sim.py)."""
from __future__ import annotations

import pytest

from evalapp.sim import make_env


@pytest.fixture
def flat():
    """A flat grass world (surface y = 33, the player stands at y = 33) with a 64x64 render."""
    env = make_env(None, seed=0, biome="flat", render_size=(64, 64))
    env.reset()
    return env
