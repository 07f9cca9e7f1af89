"""Agreement statistics equal statsmodels (and Krippendorff's alpha the ``krippendorff`` package) within 1e-9 on a
planted data set."""
import itertools

import numpy as np
import pytest
from statsmodels.stats.inter_rater import aggregate_raters
from statsmodels.stats.inter_rater import cohens_kappa as sm_cohen
from statsmodels.stats.inter_rater import fleiss_kappa as sm_fleiss
from statsmodels.stats.proportion import proportion_confint

from evalapp.ratings.agreement import (binomial_interval, cohens_kappa, fleiss_kappa, gold_accuracy,
                                       krippendorff_alpha_nominal, krippendorff_alpha_pairs, per_annotator_gold, position_bias, raw_agreement,
                                       ratings_table)


@pytest.fixture
def planted():
    """300 pairs with a true answer (0 b better, 1 tie, 2 a better); 5 annotators who answer right with 85%, 75%,
    65%, 55%, 45%, else at random."""
    rng = np.random.default_rng(42)
    truth = rng.choice(3, 300, p=[0.45, 0.1, 0.45])
    acc = [0.85, 0.75, 0.65, 0.55, 0.45]
    R = np.stack([np.where(rng.random(300) < p, truth, rng.integers(0, 3, 300)) for p in acc], axis=1)
    return truth, R


def test_cohen_and_raw_agreement(planted):
    _, R = planted
    for x, y in itertools.combinations(range(5), 2):
        table = np.bincount(R[:, x] * 3 + R[:, y], minlength=9).reshape(3, 3)
        assert abs(cohens_kappa(R[:, x], R[:, y], 3) - sm_cohen(table).kappa) < 1e-9
        assert raw_agreement(R[:, x], R[:, y]) == np.trace(table) / 300
    assert cohens_kappa(R[:, 0], R[:, 1]) > cohens_kappa(R[:, 3], R[:, 4])  # better annotators agree more


def test_fleiss(planted):
    _, R = planted
    table, _ = aggregate_raters(R, n_cat=3)
    assert abs(fleiss_kappa(table) - sm_fleiss(table, method="fleiss")) < 1e-9
    long_item = np.repeat(np.arange(300), 5)
    np.testing.assert_array_equal(ratings_table(long_item, R.ravel(), 3), table)
    with pytest.raises(ValueError):
        fleiss_kappa(np.array([[2, 0], [1, 0]]))


def _alpha_by_pairs(units):
    """Krippendorff's alpha (nominal) the slow way: every ordered pair of values within a unit, weight 1/(m_u - 1)."""
    values = sorted({v for u in units for v in u})
    idx = {v: i for i, v in enumerate(values)}
    o = np.zeros((len(values), len(values)))
    for u in units:
        if len(u) < 2:
            continue
        for p, q in itertools.permutations(range(len(u)), 2):
            o[idx[u[p]], idx[u[q]]] += 1.0 / (len(u) - 1)
    n_c = o.sum(axis=1)
    n = n_c.sum()
    d_o = (n - np.trace(o)) / n
    d_e = (n * n - (n_c ** 2).sum()) / (n * (n - 1))
    return 1 - d_o / d_e


def test_krippendorff_with_missing_ratings(planted):
    _, R = planted
    rng = np.random.default_rng(0)
    keep = rng.random(R.shape) < 0.7
    units = [list(R[i][keep[i]]) for i in range(300)]
    table = np.array([np.bincount(u, minlength=3) if u else np.zeros(3, int) for u in units])
    assert abs(krippendorff_alpha_nominal(table) - _alpha_by_pairs(units)) < 1e-9
    # with complete data alpha ~ Fleiss' kappa (they differ by O(1/N))
    full, _ = aggregate_raters(R, n_cat=3)
    assert abs(krippendorff_alpha_nominal(full) - fleiss_kappa(full)) < 0.01


def test_krippendorff_equals_the_reference_package(planted):
    krippendorff = pytest.importorskip("krippendorff")  # the test extra installs it; a reference, not our code
    _, R = planted
    rng = np.random.default_rng(1)
    keep = rng.random(R.shape) < 0.6
    # the package takes raters x units with NaN for a missing rating
    data = np.where(keep, R, np.nan).T.astype(float)
    table = np.array([np.bincount(R[i][keep[i]], minlength=3) for i in range(300)])
    ref = krippendorff.alpha(reliability_data=data, level_of_measurement="nominal", value_domain=[0, 1, 2])
    assert abs(krippendorff_alpha_nominal(table) - ref) < 1e-9
    # two raters, complete: the pairs form the leaderboards use (a judgment and its repeat)
    for x, y in itertools.combinations(range(5), 2):
        ref = krippendorff.alpha(reliability_data=R[:, [x, y]].T.astype(float), level_of_measurement="nominal",
                                 value_domain=[0, 1, 2])
        assert abs(krippendorff_alpha_pairs(R[:, x], R[:, y], 3) - ref) < 1e-9
    # by hand: 4 items, one disagreement (0 vs 2): D_o = 2 / 8, D_e = (8^2 - 7^2 - 1^2) / (8 * 7)
    a = krippendorff_alpha_pairs([0, 0, 0, 2], [0, 0, 0, 0], 3)
    n, n0, n2 = 8, 7, 1
    assert abs(a - (1 - (2 / n) / ((n * n - n0 * n0 - n2 * n2) / (n * (n - 1))))) < 1e-12
    assert np.isnan(krippendorff_alpha_pairs([1, 1], [1, 1], 3))  # one category only: undefined


def test_binomial_intervals_equal_statsmodels():
    for k, n in [(0, 10), (3, 10), (37, 80), (80, 80), (512, 1000)]:
        for ours, theirs in [("wilson", "wilson"), ("clopper-pearson", "beta")]:
            lo, hi = binomial_interval(k, n, 0.95, ours)
            slo, shi = proportion_confint(k, n, alpha=0.05, method=theirs)
            assert abs(lo - slo) < 1e-9 and abs(hi - shi) < 1e-9


def test_position_bias_detected_and_gold_accuracy(planted):
    rng = np.random.default_rng(1)
    biased = np.where(rng.random(2000) < 0.2, 1.0, (rng.random(2000) < 0.5).astype(float))  # 60% left
    biased[:100] = 0.5  # ties are left out
    pb = position_bias(biased)
    assert pb["decided"] == 1900 and pb["biased"] and pb["ci_low"] > 0.55
    fair = position_bias((rng.random(2000) < 0.5).astype(float))
    assert fair["ci_low"] < 0.5 < fair["ci_high"] and not fair["biased"]
    truth, R = planted
    assert gold_accuracy(R[:, 0], truth) > gold_accuracy(R[:, 4], truth)
    names = np.repeat(["ann0", "ann4"], 300)
    per = per_annotator_gold(names, np.concatenate([R[:, 0], R[:, 4]]), np.concatenate([truth, truth]))
    assert per["ann0"]["gold"] == 300 and per["ann0"]["accuracy"] == gold_accuracy(R[:, 0], truth)
    assert per["ann0"]["ci_low"] < per["ann0"]["accuracy"] < per["ann0"]["ci_high"]


def test_time_per_judgment():
    from evalapp.ratings.agreement import time_per_judgment

    out = time_per_judgment([10.0, 40.0, 50.0, np.nan, 60.0, 20.0])
    assert out["n"] == 5 and out["median"] == 40.0 and out["too_fast"] == 0.4
    assert time_per_judgment([np.nan])["median"] is None
