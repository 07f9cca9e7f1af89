"""Why the minimums of evalapp/ratings/minimums.py are where they are, measured (slow: ~1 minute; the figures are
printed with -s and quoted in docs/ratings.md and minimums.py).

- Position effect: with no true left advantage, how often the bootstrap interval holds 0, and how large the
  estimate is, at 3 to 50 judgments with sides.
- An agent's interval: how often the anchored interval of an agent with n games (among well-measured others)
  holds the anchored truth, and how wide it is.
"""
import numpy as np
import pytest

from evalapp.ratings.bradley_terry import bt_with_intervals
from evalapp.ratings.minimums import MIN_AGENT_JUDGMENTS, MIN_POSITION_JUDGMENTS

TRUTH = np.array([1650.0, 1500.0, 1900.0, 1560.0, 1600.0])
ROUNDS = 200


def position_figures(n, data_sets=200):
    rng = np.random.default_rng([14, n])
    held, size = [], []
    for _ in range(data_sets):
        a = rng.integers(0, 4, n)
        b = (a + rng.integers(1, 4, n)) % 4
        left = rng.random(n) < 0.5  # sides at random, no left advantage
        s = (rng.random(n) < 1.0 / (1.0 + 10.0 ** ((TRUTH[b] - TRUTH[a]) / 400.0))).astype(float)
        res = bt_with_intervals(a, b, s, 4, rng=rng, rounds=ROUNDS, anchor_index=1, left=left)
        held.append(res.position_ci[0] <= 0.0 <= res.position_ci[1])
        size.append(abs(res.position_effect))
    return float(np.mean(held)), float(np.median(size)), float(np.quantile(size, 0.9))


def agent_figures(n, data_sets=300):
    rng = np.random.default_rng([15, n])
    truth = TRUTH - TRUTH[1] + 1500.0
    held, width = [], []
    for _ in range(data_sets):
        a = rng.integers(0, 4, 2000)
        b = (a + rng.integers(1, 4, 2000)) % 4
        a, b = np.r_[a, np.full(n, 4)], np.r_[b, rng.integers(0, 4, n)]  # agent 4 plays n games
        s = (rng.random(a.size) < 1.0 / (1.0 + 10.0 ** ((TRUTH[b] - TRUTH[a]) / 400.0))).astype(float)
        res = bt_with_intervals(a, b, s, 5, rng=rng, rounds=ROUNDS, anchor_index=1)
        held.append(res.ci_low[4] <= truth[4] <= res.ci_high[4])
        width.append(res.ci_high[4] - res.ci_low[4])
    return float(np.mean(held)), float(np.median(width))


@pytest.mark.slow
def test_position_effect_needs_30_judgments_with_sides():
    figs = {n: position_figures(n) for n in (3, 10, 20, MIN_POSITION_JUDGMENTS, 50)}
    for n, (held, med, p90) in figs.items():
        print(f"position effect, {n} judgments with sides: interval holds 0 in {held:.1%}; |estimate| median "
              f"{med:.0f}, 90th percentile {p90:.0f} Elo")
    assert figs[3][0] < 0.85  # three judgments: not a 95% interval
    assert figs[MIN_POSITION_JUDGMENTS][0] >= 0.90 and figs[50][0] >= 0.90
    # below the minimum one data set in ten reports hundreds of Elo of left advantage that is not there
    assert min(figs[10][2], figs[20][2]) > 3 * figs[MIN_POSITION_JUDGMENTS][2]


@pytest.mark.slow
def test_an_agents_interval_needs_10_judgments():
    figs = {n: agent_figures(n) for n in (2, 5, MIN_AGENT_JUDGMENTS, 20)}
    for n, (held, width) in figs.items():
        print(f"agent with {n} games: anchored interval holds the anchored truth in {held:.1%}, median width "
              f"{width:.0f} Elo")
    assert figs[2][0] < 0.88
    assert figs[MIN_AGENT_JUDGMENTS][0] >= 0.90 and figs[20][0] >= 0.90
    assert figs[MIN_AGENT_JUDGMENTS][1] < figs[5][1] / 2  # at 5 games the ends are where the ridge stops the fit
