"""Anchored intervals mean what they say: 7 agents at known strengths, 400 synthetic data sets, the real
``bt_with_intervals`` with an honest bootstrap (200 rounds a data set); the anchored 95% intervals hold the anchored
truth for 93-97% of the non-anchor agents. The same rounds shifted by the point estimate's anchor instead (the rule
before) hold it far less often, which is what the anchored rule fixes. About 2 s; the figures are printed (-s).
"""
import numpy as np
import pytest

from evalapp.ratings.bradley_terry import bt_with_intervals

# the paper's seven, in its order, VPT(bc) at 1500 as its anchor
NAMES = ["HUMAN", "GROOT", "STEVE-1(visual)", "STEVE-1(text)", "VPT(bc)", "VPT(fd)", "VPT(rl)"]
TRUTH = np.array([1900.0, 1700.0, 1640.0, 1560.0, 1500.0, 1460.0, 1400.0])
ANCHOR = 4
DATA_SETS, JUDGMENTS, ROUNDS = 400, 2000, 200


def one_data_set(rng):
    """Forced-choice judgments of uniformly drawn pairs, outcomes from the BT model at TRUTH."""
    a = rng.integers(0, 7, JUDGMENTS)
    b = (a + rng.integers(1, 7, JUDGMENTS)) % 7
    p = 1.0 / (1.0 + 10.0 ** ((TRUTH[b] - TRUTH[a]) / 400.0))
    return a, b, (rng.random(JUDGMENTS) < p).astype(float)


def test_anchored_95_percent_intervals_cover_the_anchored_truth():
    rng = np.random.default_rng(2026)
    truth = TRUTH - TRUTH[ANCHOR] + 1500.0  # anchored truth (here TRUTH itself: VPT(bc) is at 1500)
    others = np.arange(7) != ANCHOR
    anchored, shifted = [], []
    for _ in range(DATA_SETS):
        a, b, s = one_data_set(rng)
        res = bt_with_intervals(a, b, s, 7, rng=rng, rounds=ROUNDS, anchor_index=ANCHOR, anchor_value=1500.0)
        assert res.ci_low[ANCHOR] == res.ci_high[ANCHOR] == res.ratings[ANCHOR] == 1500.0
        anchored.append(((res.ci_low <= truth) & (truth <= res.ci_high))[others])
        # the rule before: every round in the mean-zero gauge (the rounds are mean zero, so an anchored round minus
        # its mean is that round), shifted by ONE constant, the point estimate's anchor
        rounds = res.boot - res.boot.mean(axis=1, keepdims=True) + res.ratings.mean()
        lo, hi = np.quantile(rounds, [0.025, 0.975], axis=0, method="weibull")
        shifted.append(((lo <= truth) & (truth <= hi))[others])
    anchored, shifted = np.array(anchored), np.array(shifted)
    cover, per_agent = anchored.mean(), anchored.mean(axis=0)
    print(f"\nanchored 95% intervals, {DATA_SETS} data sets x {JUDGMENTS} judgments, {ROUNDS} rounds: "
          f"{cover:.2%} of {anchored.size} non-anchor intervals hold the anchored truth; per agent "
          + ", ".join(f"{n} {c:.1%}" for n, c in zip(np.array(NAMES)[others], per_agent))
          + f"; shifted by the point anchor: {shifted.mean():.2%}")
    assert 0.93 <= cover <= 0.97
    assert per_agent.min() >= 0.90  # no agent's interval is off on its own (400 intervals each: sd ~1.1 points)
    assert shifted.mean() < 0.90  # the old rule's intervals are of another quantity


@pytest.mark.slow
def test_weibull_percentiles_cover_closer_to_95_than_linear_at_200_rounds():
    """Why the percentiles are NumPy's "weibull" ((R+1)q order statistics): the same anchored rounds, read with the
    default linear rule, cover less at 200 rounds (three seeds, 400 data sets of 20,000 judgments each)."""
    others = np.arange(7) != ANCHOR
    figures = []
    for seed in (0, 1, 2):
        rng = np.random.default_rng([14, seed])
        held = {"weibull": [], "linear": []}
        for _ in range(DATA_SETS):
            a = rng.integers(0, 7, 20_000)
            b = (a + rng.integers(1, 7, 20_000)) % 7
            s = (rng.random(20_000) < 1.0 / (1.0 + 10.0 ** ((TRUTH[b] - TRUTH[a]) / 400.0))).astype(float)
            res = bt_with_intervals(a, b, s, 7, rng=rng, rounds=ROUNDS, anchor_index=ANCHOR)
            for method in held:
                lo, hi = np.quantile(res.boot, [0.025, 0.975], axis=0, method=method)
                held[method].append(((lo <= TRUTH) & (TRUTH <= hi))[others])
        figures.append({m: float(np.mean(v)) for m, v in held.items()})
        print(f"seed {seed}: weibull {figures[-1]['weibull']:.2%}, linear {figures[-1]['linear']:.2%}")
    for f in figures:
        assert f["weibull"] >= f["linear"]  # the (R+1)q rule is never inside the linear one
    assert abs(np.mean([f["weibull"] for f in figures]) - 0.95) < abs(np.mean([f["linear"] for f in figures]) - 0.95)
