"""Simulated studies with known truth (the real scheduler and rating code).

Default suite: a smaller variant (30 studies, short horizon). The full check (spread wide and close, uniform
vs active, 500 studies of 7 agents per cell) is marked slow: `OMP_NUM_THREADS=1 .venv/bin/pytest tests/ratings -m slow
-s -q` (about 10 minutes on the 2-core machine, both cores); it prints the measured ratios - for all 500 studies and
for the first 100 alone - and writes them to $RATINGS_SIM_REPORT if set.

Why 500 and not 100: a cell's median ratio scatters with sd 0.073 between sets of 100 studies (23 sets measured,
docs/ratings.md), so at the rule's mean ratio (0.57) a 100-study cell lands above the 0.70 bar about one time in
twenty-five, and the four quantile checks together fail a sound rule more often than that. 500 studies cut the sd
to ~0.033. The first 100 studies are the 100-study check's own (same seeds [2026, m]); their figures are printed too.
Measured figures and how the active rule's settings were chosen (on other seeds): docs/ratings.md.
"""
import json
import os

import numpy as np
import pytest
from scipy.stats import kendalltau

from evalapp.ratings.simulate import (SimConfig, _tau_fast, compare_schedulers, needed_ratios, reach_and_hold,
                                      simulate_study, strengths_between)

WIDE = strengths_between(1800, 1420, 7)
CLOSE = strengths_between(1550, 1450, 7)


def test_fast_tau_equals_scipy():
    rng = np.random.default_rng(0)
    truth = np.linspace(1, 0, 7)
    iu, ju = np.triu_indices(7, 1)
    for _ in range(50):
        est = rng.normal(size=7)
        assert abs(_tau_fast(est, np.sign(truth[iu] - truth[ju]), iu, ju) - kendalltau(est, truth).statistic) < 1e-12


def test_reach_and_hold():
    cp = np.array([10, 20, 30, 40, 50])
    assert reach_and_hold(cp, [0.5, 0.95, 0.8, 0.9, 1.0]) == 40  # reached at 20, but only held from 40
    assert reach_and_hold(cp, [1, 1, 1, 1, 0.8]) is None
    assert reach_and_hold(cp, [1, 1, 1, 1, 1]) == 10


def test_noise_and_position_bias_enter_the_judgments():
    base = dict(strengths=WIDE, judgments=1000, scheduler="uniform", bootstrap=0)
    clean = simulate_study(SimConfig(**base), np.random.default_rng(1))
    biased = simulate_study(SimConfig(**base, position_bias=0.4), np.random.default_rng(1))
    noisy = simulate_study(SimConfig(**base, annotator_noise=0.9), np.random.default_rng(1))
    assert abs(clean.left_share - 0.5) < 0.05 and abs(biased.left_share - 0.7) < 0.05
    assert clean.final_tau > 0.9 and noisy.final_tau < clean.final_tau


def test_coverage_is_that_of_the_anchored_leaderboard():
    cfg = SimConfig(strengths=WIDE, judgments=1500, scheduler="uniform", bootstrap=200, anchor=5)
    r = simulate_study(cfg, np.random.default_rng(3))
    assert r.anchor == 5 and r.covered.shape == (6,)  # the non-anchor agents only
    assert r.bt[5] == r.ci_low[5] == r.ci_high[5] == 1500.0  # every bootstrap round anchored
    truth = WIDE - WIDE[5] + 1500.0  # the anchored truth
    assert list(r.covered) == list(np.delete((r.ci_low <= truth) & (truth <= r.ci_high), 5))
    assert simulate_study(SimConfig(strengths=WIDE, judgments=50, bootstrap=20), np.random.default_rng(3)).anchor == 3
    with pytest.raises(ValueError, match="anchor must be an agent index in 0..6"):
        simulate_study(SimConfig(strengths=WIDE, judgments=50, anchor=7), np.random.default_rng(3))


def _report(name, out):
    u, a = out["schedulers"]["uniform"], out["schedulers"]["active"]
    line = (f"{name}: uniform median {u['needed_median']} p90 {u['needed_p90']} (held in {u['reached_and_held']}"
            f"/{u['studies']}, coverage {u['coverage']:.3f}); active median {a['needed_median']} p90 {a['needed_p90']}"
            f" (held in {a['reached_and_held']}/{a['studies']}, coverage {a['coverage']:.3f}); ratio median "
            f"{a['ratio_median']}, p90 {a['ratio_p90']}; active failed where uniform held: "
            f"{a['fails_where_baseline_succeeds']}")
    print(line)
    path = os.environ.get("RATINGS_SIM_REPORT")
    if path:
        with open(path, "a") as f:
            f.write(json.dumps({"name": name, "summary": line,
                                "uniform": {k: v for k, v in u.items() if k != "config"},
                                "active": {k: v for k, v in a.items() if k != "config"}}) + "\n")
    return u, a


def test_small_study_active_beats_uniform_and_intervals_cover():
    out = compare_schedulers(WIDE, studies=30, judgments=1500, seed=7, bootstrap=300)
    u, a = _report("fast wide (30 studies, 1500 judgments)", out)
    assert u["coverage"] >= 0.88 and a["coverage"] >= 0.88
    assert a["fails_where_baseline_succeeds"] == 0
    assert a["ratio_median"] <= 0.8 and a["ratio_p90"] <= 0.85


@pytest.mark.slow
@pytest.mark.parametrize("name,strengths,horizon", [("wide 1800..1420", WIDE, 3000), ("close 1550..1450", CLOSE, 10000)])
def test_active_needs_at_most_70_percent_of_uniform(name, strengths, horizon):
    studies = 500
    # its own worker processes, unless pytest-xdist already spreads the tests over the cores (make test-slow)
    workers = 1 if os.environ.get("PYTEST_XDIST_WORKER") else min(2, os.cpu_count() or 1)
    out = compare_schedulers(strengths, studies=studies, judgments=horizon, seed=2026, bootstrap=1000,
                             workers=workers)
    u, a = _report(f"{name} ({studies} studies, horizon {horizon})", out)
    first = needed_ratios(u["needed"][:100], a["needed"][:100])
    print(f"{name}, its first 100 studies alone: ratio median {first['ratio_median']:.3f}, "
          f"p90 {first['ratio_p90']:.3f}, active failed where uniform held: {first['fails_where_baseline_succeeds']}")
    assert u["studies"] == a["studies"] == studies
    # anchored 95% BT intervals hold the anchored truth for >= 90% of the non-anchor agents
    assert u["coverage"] >= 0.90 and a["coverage"] >= 0.90
    assert a["coverage"] >= 0.92  # with margin: the stability weight removes the adaptive bias (docs/ratings.md)
    assert a["fails_where_baseline_succeeds"] == 0
    assert a["ratio_median"] is not None and a["ratio_median"] <= 0.70
    assert a["ratio_p90"] is not None and a["ratio_p90"] <= 0.70
