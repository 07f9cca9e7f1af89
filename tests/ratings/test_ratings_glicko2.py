"""Glicko-2 against the worked example of Glickman's paper, and hand-checked properties of the rater.

Source of the example: Mark E. Glickman, "Example of the Glicko-2 system", Boston University (glicko.net/glicko/
glicko2.pdf), section "Example calculation": a player rated 1500, RD 200, volatility 0.06, tau = 0.5, plays
opponents rated 1400 (RD 30), 1550 (RD 100) and 1700 (RD 300) in one rating period, winning the first game and
losing the other two. The note prints v = 1.7785, Delta = -0.4834, sigma' = 0.05999, mu' = -0.2069,
phi' = 0.8722, and the result r' = 1464.06, RD' = 151.52.
"""
import numpy as np
import pytest

from evalapp.ratings.glicko2 import GLICKO_SCALE, _new_volatility, glicko2_period, glicko2_ratings


def test_glickmans_worked_example_to_the_printed_precision():
    rating = np.array([1500.0, 1400.0, 1550.0, 1700.0])
    rd = np.array([200.0, 30.0, 100.0, 300.0])
    vol = np.full(4, 0.06)
    # rate only player 0 in this period (the opponents' own updates are not part of the example)
    r, d, s = glicko2_period(rating, rd, vol, [0, 0, 0], [1, 2, 3], [1.0, 0.0, 0.0], tau=0.5)
    mu_new = (r[0] - 1500) / GLICKO_SCALE
    phi_new = d[0] / GLICKO_SCALE
    assert round(mu_new, 4) == -0.2069
    assert round(phi_new, 4) == 0.8722
    # sigma' = 0.0599960...: the note prints its first five decimals, 0.05999
    assert np.floor(s[0] * 1e5) / 1e5 == 0.05999 and abs(s[0] - 0.05999) < 1e-5
    # step 8 of the note converts its printed (4-decimal) mu' and phi': 173.7178 * -0.2069 + 1500 = 1464.06,
    # 173.7178 * 0.8722 = 151.52. Unrounded, r' = 1464.0507, which the note's rounding turns into 1464.06.
    assert round(173.7178 * round(mu_new, 4) + 1500, 2) == 1464.06
    assert round(173.7178 * round(phi_new, 4), 2) == 151.52
    assert round(d[0], 2) == 151.52
    assert abs(r[0] - 1464.06) < 0.01


def test_example_intermediate_values_v_and_delta():
    # the note's table: g(phi_j) = 0.9955, 0.9531, 0.7242 and E = 0.639, 0.432, 0.303; its v = 1.7785 and
    # Delta = -0.4834 are computed from those rounded entries (unrounded: v = 1.77898, Delta = -0.48413)
    mu = (np.array([1400.0, 1550.0, 1700.0]) - 1500) / GLICKO_SCALE
    phi = np.array([30.0, 100.0, 300.0]) / GLICKO_SCALE
    g = 1 / np.sqrt(1 + 3 * phi ** 2 / np.pi ** 2)
    E = 1 / (1 + np.exp(-g * (0.0 - mu)))
    np.testing.assert_array_equal(np.round(g, 4), [0.9955, 0.9531, 0.7242])
    np.testing.assert_array_equal(np.round(E, 3), [0.639, 0.432, 0.303])
    gr, Er = np.round(g, 4), np.round(E, 3)
    v_printed = 1 / np.sum(gr ** 2 * Er * (1 - Er))
    assert round(v_printed, 4) == 1.7785
    assert round(1.7785 * np.sum(gr * (np.array([1.0, 0.0, 0.0]) - Er)), 4) == -0.4834
    v = 1 / np.sum(g ** 2 * E * (1 - E))
    delta = v * np.sum(g * (np.array([1.0, 0.0, 0.0]) - E))
    assert abs(v - 1.7785) < 1e-3 and abs(delta + 0.4834) < 1e-3
    sig = _new_volatility(np.array([0.06]), np.array([200 / GLICKO_SCALE]), np.array([v]), np.array([delta]), 0.5)
    assert np.floor(sig[0] * 1e5) / 1e5 == 0.05999


def test_idle_agent_only_gains_deviation():
    r, d, s = glicko2_period([1500.0, 1600.0, 1700.0], [50.0, 80.0, 100.0], [0.06] * 3, [0, 1], [1, 0], [1.0, 0.0])
    assert r[2] == 1700.0 and s[2] == 0.06
    assert d[2] == pytest.approx(np.sqrt(100.0 ** 2 + (0.06 * GLICKO_SCALE) ** 2))


def test_symmetric_game_moves_both_by_the_same_amount():
    res = glicko2_ratings([0], [1], [1.0], 2)
    assert res.rating[0] - 1500 == pytest.approx(1500 - res.rating[1])
    assert res.rd[0] == pytest.approx(res.rd[1]) and res.rd[0] < 350
    tie = glicko2_ratings([0], [1], [0.5], 2)
    np.testing.assert_allclose(tie.rating, 1500.0)


def test_orders_agents_by_strength_and_rd_shrinks():
    rng = np.random.default_rng(0)
    truth = np.array([1800.0, 1650.0, 1500.0, 1350.0])
    a = rng.integers(0, 4, 4000)
    b = (a + rng.integers(1, 4, 4000)) % 4
    s = (rng.random(4000) < 1 / (1 + 10 ** ((truth[b] - truth[a]) / 400))).astype(float)
    res = glicko2_ratings(a, b, s, 4, period_size=40)
    assert res.periods == 100
    assert list(np.argsort(-res.rating)) == [0, 1, 2, 3]
    assert np.all(res.rd < 60)
    assert np.all((res.volatility > 0.03) & (res.volatility < 0.09))
    # an explicit period array with the same blocks gives the same numbers
    same = glicko2_ratings(a, b, s, 4, period=np.arange(4000) // 40)
    np.testing.assert_array_equal(same.rating, res.rating)


def test_bad_periods_are_refused():
    with pytest.raises(ValueError, match="non-decreasing"):
        glicko2_ratings([0, 1], [1, 0], [1.0, 1.0], 2, period=[1, 0])
    with pytest.raises(ValueError, match="one entry per judgment"):
        glicko2_ratings([0, 1], [1, 0], [1.0, 1.0], 2, period=[0])


def test_leaderboard_rows_carry_glicko2_anchored():
    from evalapp.ratings.leaderboard import build_leaderboard

    rng = np.random.default_rng(1)
    a = rng.integers(0, 3, 600)
    b = (a + rng.integers(1, 3, 600)) % 3
    truth = np.array([1650.0, 1500.0, 1400.0])
    s = (rng.random(600) < 1 / (1 + 10 ** ((truth[b] - truth[a]) / 400))).astype(float)
    board = build_leaderboard(["A", "VPT(bc)", "C"], a, b, s, bootstrap=0, elo_orders=0)
    rows = {r["name"]: r for r in board["agents"]}
    direct = glicko2_ratings(a, b, s, 3)
    assert rows["VPT(bc)"]["glicko2"] == 1500.0  # shifted like Elo and BT: the anchor at its value
    assert rows["A"]["glicko2"] == pytest.approx(direct.rating[0] - direct.rating[1] + 1500, abs=0.01)
    assert rows["C"]["glicko2_rd"] == pytest.approx(direct.rd[2], abs=0.01) and rows["C"]["glicko2_volatility"] > 0
