"""The ``random`` agent's actions: the screen keys pressed now and then from their own stream."""
from __future__ import annotations

import numpy as np
import pytest

from evalapp.agents.registry import AgentError, make_spec
from evalapp.agents.policies import RandomPolicy


class Episode:
    def __init__(self, task, seed):
        self.task, self.seed = task, seed


def actions(settings, steps=2000):
    pol = RandomPolicy(make_spec("random", "random", settings))
    pol.reset([None], [Episode("craft_ladders", 7)])
    return [pol.act([{}], [None])[0] for _ in range(steps)]


def test_inventory_and_esc_are_pressed_at_their_rates():
    acts = actions({})
    inv = np.mean([a["inventory"] for a in acts])
    esc = np.mean([a["ESC"] for a in acts])
    assert 0.003 < inv < 0.02 and 0.018 < esc < 0.045, (inv, esc)   # defaults 0.01 and 0.03, 2000 draws
    assert not any(a["drop"] or a["hotbar.1"] for a in acts)          # the other keys stay untouched


def test_the_screen_keys_leave_the_other_draws_alone():
    with_keys, without = actions({}, 300), actions({"p_inventory": 0, "p_esc": 0}, 300)
    assert sum(a["inventory"] + a["ESC"] for a in without) == 0
    for a, b in zip(with_keys, without):
        assert {k: v for k, v in a.items() if k not in ("camera", "inventory", "ESC")} == \
               {k: v for k, v in b.items() if k not in ("camera", "inventory", "ESC")}
        assert np.array_equal(a["camera"], b["camera"])


@pytest.mark.parametrize("key", ["p_inventory", "p_esc"])
def test_a_screen_key_probability_outside_0_1_is_refused(key):
    with pytest.raises(AgentError, match=f"{key} must be between 0 and 1"):
        make_spec("r", "random", {key: 1.5})
