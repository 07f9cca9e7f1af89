"""Issue 13's fast test: does the bundled GROOT's action distribution depend on its goal? Over 100 steps in one
shared-start world, the mean total variation between its button distributions under two tasks' references
(evaluate.goal_tv), against VPT(bc)'s, which has no goal input and must give exactly 0."""
from __future__ import annotations

import pytest

TASKS = ("collect_wood", "collect_dirt")


@pytest.fixture(scope="module")
def refs():
    from evalapp.research.evaluate import FAST
    from evalapp.agents.references import make_bias, make_shared_start_reference

    return [make_shared_start_reference(t, 0, FAST)[0] for t in TASKS], make_bias(FAST)[0]


def _tv(agent_name, refs):
    from evalapp.agents.registry import builtin_spec
    from evalapp.agents.policies import groot_agent
    from evalapp.agents.seeds import evaluation_seed
    from evalapp.research.evaluate import goal_tv

    (a, b), bias = refs
    spec = builtin_spec(agent_name)
    lam = float(spec.settings["cond_scale"])
    return goal_tv(groot_agent(spec), a, b, evaluation_seed(0, 0), 100, bias if lam > 0 else None, lam)


def test_bundled_groot_actions_depend_on_the_reference(refs):
    # issue 31's rule asks 0.1 of the files it ships; measured 0.391 for them (2026-12-24, at their lambda 0.5), 0.184
    # for the shared-start GROOT before them, 1.4e-6 for the first wave's, whose goal had collapsed
    assert _tv("GROOT", refs) >= 0.1


def test_bundled_vpt_actions_do_not_depend_on_the_reference(refs):
    assert _tv("VPT(bc)", refs) == 0.0
