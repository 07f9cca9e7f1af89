"""The compiled core of style control (evalapp.ratings.style_kernel): its draw is the multinomial (the exact law on a
case small enough to list every outcome, the moments on a large one), its fits are a dense Newton's, each bootstrap
round is the refit of its own resample, and the rounds do not depend on the threads that ran them."""
import math
from collections import Counter

import numpy as np
from scipy import stats

from evalapp.ratings.bradley_terry import ALPHA
from evalapp.ratings.style import aggregate_style, bootstrap_style, fit_style, style_covariates
from evalapp.ratings.style_kernel import (Groups, Resampler, _newton, _resample, alias_table, newton_fit,
                                          poisson_tables, resample_counts)

L2 = 1e-3


def judgments(n, seed):
    rng = np.random.default_rng(seed)
    K = 5
    a = rng.integers(0, K, n)
    b = (a + rng.integers(1, K, n)) % K
    left = rng.random(n) < 0.5
    fa = np.where(rng.random(n) < 0.2, 20 * rng.integers(1, 30, n), 600)
    fb = np.where(rng.random(n) < 0.2, 20 * rng.integers(1, 30, n), 600)
    logit = 0.3 * (a - b) * 0.4 + 0.3 * np.where(left, 1.0, -1.0)
    s = np.where(rng.random(n) < 0.1, 0.5, (rng.random(n) < 1 / (1 + np.exp(-logit))).astype(float))
    return aggregate_style(a, b, s, K, style_covariates(n, left=left, frames_a=fa, frames_b=fb))


def dense_newton(sc, cnt, theta, iters=200):
    """The textbook fit: Newton on the dense design (+1 for i, -1 for j, then the covariates), same penalty."""
    K, U = sc.n_agents, sc.i.shape[0]
    X = np.zeros((U, K + sc.z.shape[1]))
    X[np.arange(U), sc.i] = 1.0
    X[np.arange(U), sc.j] -= 1.0
    X[:, K:] = sc.z
    reg = L2 * np.eye(X.shape[1])
    reg[:K, :K] += 1.0 / K
    for _ in range(iters):
        p = 1 / (1 + np.exp(-(X @ theta)))
        g = X.T @ (cnt * p - cnt * sc.score) + reg @ theta
        H = X.T @ (X * (cnt * p * (1 - p))[:, None]) + reg
        step = np.linalg.solve(H, g)
        theta = theta - step
        if np.abs(step).max() < 1e-13:
            break
    return theta


def test_the_draw_is_the_multinomial_on_a_case_listed_in_full():
    count = np.array([5.0, 3.0, 1.0, 1.0])  # N = 10 over 4 cells: 286 outcomes, the common ones tested
    rounds = 40_000
    x = resample_counts(count, np.random.default_rng(0), rounds)
    assert (x.sum(axis=1) == 10).all() and (x >= 0).all()
    p = count / count.sum()
    seen = Counter(map(tuple, x))
    chi2, cells = 0.0, 0
    for v, observed in seen.items():
        pmf = math.factorial(10) / math.prod(math.factorial(k) for k in v) * float(np.prod(p ** np.array(v)))
        if pmf * rounds >= 5:
            chi2 += (observed - pmf * rounds) ** 2 / (pmf * rounds)
            cells += 1
    assert stats.chi2.sf(chi2, cells - 1) > 0.001, (chi2, cells)


def test_the_draws_moments_on_many_cells():
    count = np.concatenate([np.full(50, 700.0), np.full(3000, 3.0), np.full(2000, 1.0)])
    N = count.sum()
    x = resample_counts(count, np.random.default_rng(1), 400).astype(float)
    assert (x.sum(axis=1) == N).all()
    p = count / N
    # a cell's count is Binomial(N, p): mean N p, variance N p (1 - p); the means of 400 rounds within 5 se
    for sl in (slice(0, 50), slice(50, 3050), slice(3050, None)):
        mean, var = x[:, sl].mean(), x[:, sl].var(axis=0).mean()
        expect = N * p[sl][0]
        assert abs(mean - expect) < 5 * math.sqrt(expect * (1 - p[sl][0]) / (400 * x[:, sl].shape[1]))
        assert abs(var / (expect * (1 - p[sl][0])) - 1) < 0.1


def test_the_rare_round_falls_back_to_conditional_binomials():
    count = np.array([400.0, 300.0, 200.0, 100.0])
    res = Resampler(count)
    n, s = np.empty(4), np.empty(4)
    u = np.full(res.per_round, 0.999999)  # every Poisson count in its far tail: their sum is above N
    _resample(u, np.uint32(3), *res.args(), np.arange(4), np.zeros(4), n, s)
    assert n.sum() == 1000 and (n > 0).all()


def test_poisson_tables_and_alias_table_by_hand():
    lo, start, size, cdf, guide = poisson_tables(np.array([0.0, 1.0, 400.0]))
    assert lo[0] == 0 and cdf[start[0]] == 1.0  # mean 0: always 0
    np.testing.assert_allclose(cdf[start[1]:start[1] + 3], [math.exp(-1), 2 * math.exp(-1), 2.5 * math.exp(-1)])
    k = np.arange(lo[2], lo[2] + size[2])
    np.testing.assert_allclose(cdf[start[2]:start[2] + size[2]], stats.poisson.cdf(k, 400.0), atol=1e-12)
    prob, alias = alias_table(np.array([0.5, 0.25, 0.125, 0.125]))
    # the mass each index ends up with: prob[i] / n of its own plus (1 - prob[j]) / n from each j aliased to it
    mass = prob / 4
    for j in range(4):
        mass[alias[j]] += (1 - prob[j]) / 4
    np.testing.assert_allclose(mass, [0.5, 0.25, 0.125, 0.125])


def test_the_point_fit_is_the_dense_newtons():
    sc = judgments(20_000, 2)
    r, c = fit_style(sc, L2)
    ref = dense_newton(sc, sc.count, np.zeros(sc.n_agents + sc.z.shape[1]))
    np.testing.assert_allclose(r * ALPHA, ref[:sc.n_agents], atol=1e-9)
    np.testing.assert_allclose(c, ref[sc.n_agents:], atol=1e-9)


def test_each_round_is_the_refit_of_its_own_resample():
    sc = judgments(5_000, 3)
    K, P = sc.n_agents, sc.n_agents + sc.z.shape[1]
    groups = Groups(sc.i, sc.j, sc.z, sc.score, sc.count)
    r, c = fit_style(sc, L2)
    boot = bootstrap_style(sc, 20, np.random.default_rng(4), L2, point=(r, c))
    # the same draws again, round by round, each refitted by Newton to 1e-12
    rng = np.random.default_rng(4)
    res = Resampler(groups.count)
    u = rng.random((20, res.per_round))
    seeds = rng.integers(0, 2**32, 20, dtype=np.uint32)
    theta0 = np.concatenate([r * ALPHA, c])
    n, s = np.empty(groups.gi.shape[0]), np.empty(groups.gi.shape[0])
    for k in range(20):
        _resample(u[k], seeds[k], *res.args(), groups.cell_group, groups.cell_score, n, s)
        assert n.sum() == sc.count.sum()
        th = theta0.copy()
        assert _newton(th, groups.gi, groups.gj, groups.z, n, s, K, L2, 100, 1e-12, 2.0)
        np.testing.assert_allclose(boot[k, :K], th[:K] / ALPHA, atol=1e-4)  # Elo points
        np.testing.assert_allclose(boot[k, K:], th[K:], atol=1e-6)
    assert boot.shape == (20, P) and np.ptp(boot[:, 0]) > 0  # the rounds differ


def test_the_rounds_do_not_depend_on_the_threads():
    sc = judgments(5_000, 5)
    serial = bootstrap_style(sc, 70, np.random.default_rng(6), L2)
    parallel = bootstrap_style(sc, 70, np.random.default_rng(6), L2, parallel=True)
    np.testing.assert_array_equal(serial, parallel)


def test_groups_sort_cells_by_group_and_pairs_into_segments():
    sc = judgments(3_000, 7)
    g = Groups(sc.i, sc.j, sc.z, sc.score, sc.count)
    assert (np.diff(g.cell_group) >= 0).all() and g.count.sum() == sc.count.sum()
    for t in range(g.seg.shape[0] - 1):
        a, b = g.seg[t], g.seg[t + 1]
        assert len({(int(i), int(j)) for i, j in zip(g.gi[a:b], g.gj[a:b])}) == 1
    theta = newton_fit(g, sc.n_agents, np.zeros(sc.n_agents + sc.z.shape[1]), L2)
    assert np.isfinite(theta).all()
