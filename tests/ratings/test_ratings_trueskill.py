"""TrueSkill equals the trueskill library called directly; extreme upsets go through the mpmath backend."""
import math

import numpy as np
import pytest
import trueskill

from evalapp.ratings.trueskill_rating import trueskill_ratings, trueskill_ratings_detail, win_probability


def library_by_hand(a, b, s, n_agents, **env_kw):
    env = trueskill.TrueSkill(mu=25.0, sigma=25.0 / 3.0, draw_probability=0.10, **env_kw)
    r = [env.create_rating() for _ in range(n_agents)]
    for i, j, x in zip(a, b, s):
        if x == 1.0:
            r[i], r[j] = env.rate_1vs1(r[i], r[j])
        elif x == 0.0:
            r[j], r[i] = env.rate_1vs1(r[j], r[i])
        else:
            r[i], r[j] = env.rate_1vs1(r[i], r[j], drawn=True)
    return np.array([x.mu for x in r]), np.array([x.sigma for x in r])


@pytest.mark.parametrize("method", ["library", "fast", "auto"])
def test_small_sequence_equals_library(method):
    a = [0, 1, 2, 0, 2, 1]
    b = [1, 2, 0, 2, 1, 0]
    s = [1.0, 0.5, 0.0, 1.0, 0.5, 0.0]
    mu, sig = trueskill_ratings(a, b, s, 3, method=method)
    emu, esig = library_by_hand(a, b, s, 3)
    np.testing.assert_allclose(mu, emu, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sig, esig, rtol=0, atol=1e-9)


def test_first_judgment_by_hand():
    # one win from N(25, (25/3)^2): the library's documented numbers
    mu, sig = trueskill_ratings([0], [1], [1.0], 2)
    assert round(mu[0], 3) == 29.396 and round(mu[1], 3) == 20.604
    assert round(sig[0], 3) == 7.171 and round(sig[1], 3) == 7.171


def test_fast_path_equals_library_on_many_random_judgments():
    rng = np.random.default_rng(11)
    n, K = 3000, 8
    a = rng.integers(0, K, n)
    b = (a + rng.integers(1, K, n)) % K
    strength = np.linspace(30, 20, K)
    p = 1 / (1 + np.exp(-(strength[a] - strength[b]) / 3))
    s = np.where(rng.random(n) < 0.1, 0.5, (rng.random(n) < p).astype(float))
    lib = trueskill_ratings(a, b, s, K, method="library")
    fast = trueskill_ratings(a, b, s, K, method="fast")
    np.testing.assert_allclose(fast[0], lib[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast[1], lib[1], rtol=0, atol=1e-9)


@pytest.mark.parametrize("method", ["library", "fast"])
def test_extreme_upset_uses_mpmath_for_that_one_update(method):
    env = trueskill.TrueSkill(mu=25.0, sigma=25.0 / 3.0, draw_probability=0.10)
    weak, strong = env.create_rating(0.0, 1.0), env.create_rating(300.0, 1.0)
    with pytest.raises(FloatingPointError):
        env.rate_1vs1(weak, strong)  # the library's float path cannot rate this upset
    mp = trueskill.TrueSkill(mu=25.0, sigma=25.0 / 3.0, draw_probability=0.10, backend="mpmath")
    w1, l1 = mp.rate_1vs1(mp.create_rating(0.0, 1.0), mp.create_rating(300.0, 1.0))
    res = trueskill_ratings_detail([0, 0], [1, 1], [1.0, 0.0], 2, method=method,
                                   initial=([0.0, 300.0], [1.0, 1.0]))
    assert res.skipped.size == 0 and res.mpmath_used[0] == 0
    # the second judgment (now the expected result, still lopsided) is rated like the library would: float if the
    # float path can, otherwise mpmath again
    try:
        w2, l2 = env.rate_1vs1(env.create_rating(float(l1.mu), float(l1.sigma)),
                               env.create_rating(float(w1.mu), float(w1.sigma)))
        assert list(res.mpmath_used) == [0]
    except FloatingPointError:
        w2, l2 = mp.rate_1vs1(mp.create_rating(float(l1.mu), float(l1.sigma)), mp.create_rating(float(w1.mu), float(w1.sigma)))
        assert list(res.mpmath_used) == [0, 1]
    np.testing.assert_allclose(res.mu, [float(l2.mu), float(w2.mu)], atol=1e-9)
    np.testing.assert_allclose(res.sigma, [float(l2.sigma), float(w2.sigma)], atol=1e-9)
    assert 0.0 < res.mu[0] < res.mu[1] < 300.0


def test_win_probability_formula():
    beta = 25 / 6
    got = win_probability(30.0, 1.0, 25.0, 2.0, beta)
    expect = 0.5 * (1 + math.erf((5.0 / math.sqrt(2 * beta ** 2 + 1 + 4)) / math.sqrt(2)))
    assert abs(float(got) - expect) < 1e-12
    assert abs(float(win_probability(25, 3, 25, 3)) - 0.5) < 1e-15
    np.testing.assert_allclose(win_probability([30, 20], 1, 25, 1) + win_probability(25, 1, [30, 20], 1), 1.0)


def test_outcomes_other_than_win_loss_tie_are_refused():
    with pytest.raises(ValueError):
        trueskill_ratings([0], [1], [0.7], 2)
