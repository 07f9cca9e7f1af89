"""Issue 13's claims, rerun on a smaller sample than the issue's (4 shared-start tasks, 2 worlds each, 150 steps)
with the bundled agents (``pytest -m slow tests/research/test_evaluate_slow.py``, minutes on 2 cores). Each test checks
a claim at the issue's own threshold. Each passed on this sample with the agents bundled 2026-12-18, and held on the
issue's full sample too (10 tasks x 10 worlds x 300 steps). The agents bundled since 2026-12-24 are measured on issue
31's rule (all 30 tasks, held-out worlds: groot/weights/README.md); here they keep issue 13's win rate and diagonals
but not its condition-scale claim (strict xfail below: it fails the day that claim holds again)."""
from __future__ import annotations

import pytest

pytestmark = pytest.mark.slow

TASKS = ("collect_wood", "collect_dirt", "hunt_animals", "build_pillar")


@pytest.fixture(scope="module")
def result():
    import torch

    from evalapp.research.evaluate import AGENTS, Settings, evaluate, resolve_specs

    torch.set_num_threads(1)
    return evaluate(resolve_specs(AGENTS), Settings(TASKS, episodes=2, steps=150, refs_per_task=2, regime="shared-start"))


def test_groot_wins_70_percent_against_vpt(result):
    # met on this sample (4 tasks x 2 worlds) by the agents bundled 2026-12-18 and 2026-12-24; the first won 73.5 % on
    # the 10 tasks x 10 worlds x 300 steps
    assert result["tournament"]["win_rates"]["GROOT"]["VPT(bc)"] >= 0.70


def test_diagonal_is_the_largest_cell_of_most_columns(result):
    # met on this sample's 4 tasks and on the 10, where 8 of 10 diagonals are their column's largest
    # (2026-12-18; 8 needed)
    c = result["claims"]["diagonal"]
    assert c["value"] >= c["threshold"] == 3  # 75 % of 4 tasks, as 6 of 8 in the issue


@pytest.mark.xfail(strict=True, reason="issue 13's claim of the files bundled 2026-12-18; the files bundled 2026-12-24 "
                   "score 1.75 at their best lambda > 0 against 1.875 at lambda 0 on this sample")
def test_a_positive_condition_scale_beats_none(result):
    sweep = result["lambda_sweep"]
    assert max(v["mean"] for k, v in sweep.items() if float(k) > 0) > sweep["0.0"]["mean"]


def test_vpt_is_the_anchor_and_ignores_the_reference(result):
    import numpy as np

    assert result["tournament"]["anchor"]["agent"] == "VPT(bc)" and result["tournament"]["elo"]["VPT(bc)"] == 1500
    cells = np.asarray(result["goal_following"]["VPT(bc)"]["cells"])
    assert (cells == cells[0]).all() and result["goal_tv"]["VPT(bc)"]["tv"] == 0.0
