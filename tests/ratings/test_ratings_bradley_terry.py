"""Bradley-Terry: closed forms, an independent likelihood check, recovery within its intervals (anchored round by
round), rank intervals from the rounds, the position term. The coverage of the anchored intervals over many data
sets: test_ratings_anchored_coverage.py."""
from collections import Counter

import numpy as np

from evalapp.ratings.bradley_terry import (ALPHA, PairCounts, aggregate_pairs, bootstrap_bt, bt_log_likelihood,
                                           bt_with_intervals, count_matrices, fit_bt, fit_bt_matrix,
                                           observed_win_matrix, predicted_win_matrix, replicate_ranks)


def draw(strength, n, rng, tie_rate=0.0, left_adv=0.0):
    K = len(strength)
    a = rng.integers(0, K, n)
    b = (a + rng.integers(1, K, n)) % K
    p = 1.0 / (1.0 + 10.0 ** ((strength[b] - strength[a] - left_adv) / 400.0))  # a is on the left
    s = (rng.random(n) < p).astype(float)
    s[rng.random(n) < tie_rate] = 0.5
    return a, b, s


def test_two_agents_closed_form_and_tie_as_half_a_win():
    # 7 wins, 3 losses: R_0 - R_1 = 400 log10(7/3)
    a, b, s = [0] * 10, [1] * 10, [1.0] * 7 + [0.0] * 3
    r, _ = fit_bt(aggregate_pairs(a, b, s, 2), l2=0.0)
    assert abs((r[0] - r[1]) - 400 * np.log10(7 / 3)) < 1e-6
    assert abs(r.sum()) < 1e-9  # mean-zero gauge
    # 1 win + 2 ties = 2 points of 3 -> the same as 2 wins and 1 loss
    r2, _ = fit_bt(aggregate_pairs([0, 1, 0], [1, 0, 1], [1.0, 0.5, 0.5], 2), l2=0.0)
    assert abs((r2[0] - r2[1]) - 400 * np.log10(2.0)) < 1e-6
    # only ties -> equal ratings
    r3, _ = fit_bt(aggregate_pairs([0, 1], [1, 0], [0.5, 0.5], 2), l2=0.0)
    assert abs(r3[0] - r3[1]) < 1e-9


def test_three_agents_exact_counts_recover_exact_ratings():
    # counts proportional to the model's own probabilities: the score equations hold at exactly these ratings
    true = np.array([0.0, 100.0, 250.0])
    i, j = np.array([0, 0, 1]), np.array([1, 2, 2])
    n = 1000.0
    p = 1.0 / (1.0 + 10.0 ** ((true[j] - true[i]) / 400.0))
    pc = PairCounts(np.repeat(i, 2), np.repeat(j, 2), np.tile([2, 0], 3), np.ravel(np.stack([n * p, n * (1 - p)], 1)),
                    3, False)
    r, _ = fit_bt(pc, l2=0.0)
    np.testing.assert_allclose(r - r[0], true, atol=1e-6)


def test_optimum_checked_by_an_independent_likelihood_evaluation():
    rng = np.random.default_rng(1)
    a, b, s = draw(np.array([1500.0, 1450.0, 1600.0]), 300, rng, tie_rate=0.2)
    pc = aggregate_pairs(a, b, s, 3)
    r, _ = fit_bt(pc, l2=0.0)

    def ll(x):  # straight from the judgments, no aggregation: tie = half a win, base 10, scale 400
        p = 1.0 / (1.0 + 10.0 ** ((x[b] - x[a]) / 400.0))
        return float(np.sum(s * np.log(p) + (1 - s) * np.log(1 - p)))

    assert abs(ll(r) - bt_log_likelihood(r, pc)) < 1e-8
    for k in range(3):
        for h in (-1.0, 1.0):
            e = np.zeros(3)
            e[k] = h
            assert ll(r + e) < ll(r)
    grad = np.array([(ll(r + 1e-4 * np.eye(3)[k]) - ll(r - 1e-4 * np.eye(3)[k])) / 2e-4 for k in range(3)])
    assert np.abs(grad).max() < 1e-6


def test_aggregation_matches_a_plain_count():
    rng = np.random.default_rng(2)
    a, b, s = draw(np.linspace(1400, 1600, 5), 2000, rng, tie_rate=0.1)
    pc = aggregate_pairs(a, b, s, 5)
    expect = Counter()
    for x, y, z in zip(a, b, s):
        if x > y:
            x, y, z = y, x, 1 - z
        expect[(x, y, int(2 * z))] += 1
    got = {(int(i), int(j), int(o)): c for i, j, o, c in zip(pc.i, pc.j, pc.outcome, pc.count)}
    assert got == dict(expect)
    left = rng.random(2000) < 0.5
    sided = aggregate_pairs(a, b, s, 5, left=left)
    assert sided.sided and sided.total == 2000


def test_newton_matrix_fit_and_lbfgs_agree():
    rng = np.random.default_rng(3)
    a, b, s = draw(np.linspace(1300, 1700, 6), 3000, rng, tie_rate=0.1)
    r1, _ = fit_bt(aggregate_pairs(a, b, s, 6))
    r2, cov = fit_bt_matrix(*count_matrices(a, b, s, 6))
    np.testing.assert_allclose(r1, r2, atol=1e-6)
    assert cov.shape == (6, 6) and np.all(np.diag(cov) > 0)
    # zero rounds with the unresampled counts: the batched Newton reproduces the point fit
    pc = aggregate_pairs(a, b, s, 6)
    boot = bootstrap_bt(pc, 50, np.random.default_rng(0), point=r1)
    assert boot.shape == (50, 6) and np.allclose(boot.sum(axis=1), 0.0, atol=1e-6)
    assert 0.5 * np.ptp(boot, axis=0).mean() < 60  # spread is a few tens of points at 3000 judgments


def test_recovers_known_strengths_within_its_intervals_anchored_round_by_round():
    truth = np.array([1800.0, 1700.0, 1640.0, 1560.0, 1500.0, 1420.0])
    rng = np.random.default_rng(4)
    # no ties here: ties drawn regardless of strength are not BT data (they shrink every difference by ~ the tie rate)
    a, b, s = draw(truth, 20000, rng)
    res = bt_with_intervals(a, b, s, 6, rng=np.random.default_rng(5), rounds=1000, anchor_index=4)
    # the anchor is exact, in the point fit, in its interval and in every round
    assert res.ratings[4] == res.ci_low[4] == res.ci_high[4] == 1500.0 and np.all(res.boot[:, 4] == 1500.0)
    aligned = truth - truth[4] + 1500.0
    covered = (res.ci_low <= aligned) & (aligned <= res.ci_high)
    assert covered.sum() >= 5
    assert np.abs(res.ratings - aligned).max() < 25
    assert list(res.rank_low) == [1, 2, 3, 4, 5, 6] and list(res.rank_high) == [1, 2, 3, 4, 5, 6]
    others = np.arange(6) != 4
    assert np.all(res.ci_low[others] < res.ratings[others]) and np.all(res.ratings[others] < res.ci_high[others])
    # each other interval is the interval of the gap to the anchor: the rounds' percentiles of (agent - anchor)
    mz = bt_with_intervals(a, b, s, 6, rng=np.random.default_rng(5), rounds=1000, anchor_index=None, anchor_value=0)
    gap = mz.boot - mz.boot[:, [4]]
    np.testing.assert_allclose(res.ci_low - 1500.0, np.quantile(gap, 0.025, axis=0, method="weibull"), atol=1e-6)
    # and it is wider than the mean-gauge interval, which leaves out the anchor's own uncertainty
    assert np.all((res.ci_high - res.ci_low)[others] > (mz.ci_high - mz.ci_low)[others])


def test_position_effect_is_recovered():
    truth = np.array([1600.0, 1500.0, 1450.0, 1550.0])
    rng = np.random.default_rng(6)
    a, b, s = draw(truth, 20000, rng, left_adv=60.0)  # a always on the left here
    res = bt_with_intervals(a, b, s, 4, rng=np.random.default_rng(7), rounds=300, anchor_index=1,
                            left=np.ones(20000, dtype=bool))
    lo, hi = res.position_ci
    assert lo < 60.0 < hi and lo > 0
    assert abs(res.position_effect - 60.0) < 15
    np.testing.assert_allclose(res.ratings - res.ratings[1], truth - truth[1], atol=25)


def test_rank_intervals_from_the_rounds_by_hand():
    boot = np.array([[3.0, 2.0, 1.0],   # ranks 1 2 3
                     [2.0, 3.0, 1.0],   # ranks 2 1 3
                     [3.0, 2.0, 1.0],   # ranks 1 2 3
                     [1.0, 2.0, 3.0]])  # ranks 3 2 1
    # inverted-CDF quartiles of each agent's ranks: agent 0 {1,1,2,3}, agent 1 {1,2,2,2}, agent 2 {1,3,3,3}
    lo, hi = replicate_ranks(boot, level=0.5)
    assert list(lo) == [1, 1, 1] and list(hi) == [2, 2, 3]
    lo, hi = replicate_ranks(boot, level=0.95)
    assert list(lo) == [1, 1, 1] and list(hi) == [3, 2, 3]
    # equal ratings share the better rank; an agent outside ``played`` takes no rank and gives none
    lo, hi = replicate_ranks(np.array([[2.0, 2.0, 9.0]]), played=np.array([True, True, False]))
    assert list(lo) == [1, 1, 0] and list(hi) == [1, 1, 0]
    # ranks do not depend on a shift of a round (the anchor)
    shifted = boot + np.array([[10.0], [-3.0], [0.5], [100.0]])
    assert [list(x) for x in replicate_ranks(shifted, 0.5)] == [[1, 1, 1], [2, 2, 3]]


def test_win_rate_matrices_by_hand():
    rate, games = observed_win_matrix([0, 0, 1, 2], [1, 1, 0, 0], [1.0, 0.5, 1.0, 0.0], 3)
    # 0 vs 1: 0 won, tie, 1 won -> 1.5 of 3 for 0; 0 vs 2: 0 won once
    assert rate[0, 1] == 0.5 and rate[1, 0] == 0.5 and rate[0, 2] == 1.0 and rate[2, 0] == 0.0
    assert np.isnan(rate[1, 2]) and games[0, 1] == 3 and games[1, 2] == 0
    pred = predicted_win_matrix([1600.0, 1500.0])
    assert abs(pred[0, 1] - 1 / (1 + 10 ** (-100 / 400))) < 1e-12 and abs(pred[0, 1] + pred[1, 0] - 1) < 1e-12
    assert np.isnan(pred[0, 0])


def test_separation_stays_finite():
    r, _ = fit_bt(aggregate_pairs([0, 0, 0], [1, 1, 1], [1.0, 1.0, 1.0], 2))
    assert np.all(np.isfinite(r)) and r[0] > r[1]


def test_alpha_is_the_elo_scale():
    assert abs(ALPHA - np.log(10) / 400) < 1e-15
