"""Online Elo exactly as the paper, checked by hand; bootstrap Elo over orders and its summary (median, 95% range),
checked by hand and shown to move less than the online value when the judgments are shuffled; the exact anchor."""
import numpy as np
import pytest

from evalapp.ratings.elo import (anchor_shift, bootstrap_elo, elo_history, elo_over_orders, elo_win_probability,
                                 online_elo, online_elo_reference, order_seeds, shuffled_order)


def paper_win(ra, rb, k=8.0):
    """The paper's update for a win of A: K / (1 + 10^((R_A - R_B)/400))."""
    return k / (1.0 + 10.0 ** ((ra - rb) / 400.0))


def test_hand_computed_sequence_with_a_tie():
    # agents 0, 1, 2 start at 1000; five judgments, the fourth a tie, the fifth an upset
    a = [0, 0, 1, 2, 2]
    b = [1, 2, 2, 0, 1]
    s = [1.0, 1.0, 0.0, 0.5, 1.0]
    r = [1000.0, 1000.0, 1000.0]
    # 1: 0 beats 1 at equal ratings -> +4 / -4
    assert paper_win(1000, 1000) == 4.0
    r = [1004.0, 996.0, 1000.0]
    # 2: 0 (1004) beats 2 (1000)
    d = 8.0 / (1.0 + 10.0 ** (4.0 / 400.0))
    r = [1004.0 + d, 996.0, 1000.0 - d]
    # 3: 2 beats 1 (score 0 means b won)
    d3 = 8.0 / (1.0 + 10.0 ** ((r[2] - r[1]) / 400.0))
    r = [r[0], r[1] - d3, r[2] + d3]
    # 4: tie between 2 and 0: each scores 0.5; 2 gains 8 * (0.5 - E_2)
    e2 = 1.0 / (1.0 + 10.0 ** ((r[0] - r[2]) / 400.0))
    d4 = 8.0 * (0.5 - e2)
    r = [r[0] - d4, r[1], r[2] + d4]
    assert d4 > 0  # the lower-rated side gains from a tie
    # 5: 2 beats 1
    d5 = 8.0 / (1.0 + 10.0 ** ((r[2] - r[1]) / 400.0))
    r = [r[0], r[1] - d5, r[2] + d5]
    got = online_elo(a, b, s, 3)
    np.testing.assert_allclose(got, r, rtol=0, atol=1e-10)
    np.testing.assert_allclose(online_elo_reference(a, b, s, 3), r, rtol=0, atol=1e-10)
    assert abs(got.sum() - 3000.0) < 1e-9  # zero-sum


def test_tie_between_equals_changes_nothing_and_k_scales():
    np.testing.assert_array_equal(online_elo([0], [1], [0.5], 2), [1000.0, 1000.0])
    np.testing.assert_allclose(online_elo([0], [1], [1.0], 2, k=32.0), [1016.0, 984.0])


def test_kernel_equals_reference_on_random_data():
    rng = np.random.default_rng(3)
    n, K = 5000, 9
    a = rng.integers(0, K, n)
    b = (a + rng.integers(1, K, n)) % K
    s = rng.choice([0.0, 0.5, 1.0], n)
    np.testing.assert_allclose(online_elo(a, b, s, K), online_elo_reference(a, b, s, K), atol=1e-9)
    h = elo_history(a, b, s, K)
    assert h.shape == (n, K)
    np.testing.assert_allclose(h[-1], online_elo(a, b, s, K))
    np.testing.assert_allclose(h[9], online_elo(a[:10], b[:10], s[:10], K))


def test_order_matters_and_bootstrap_reruns_shuffled_orders():
    a = np.array([0, 0, 0, 1, 1, 2] * 20)
    b = np.array([1, 2, 3, 2, 3, 3] * 20)
    s = np.tile([1.0, 1.0, 0.0, 0.5, 1.0, 0.0], 20)
    boot = bootstrap_elo(a, b, s, 4, rounds=7, rng=np.random.default_rng(5))
    assert boot.shape == (7, 4)
    # each round is online Elo over one permutation, seeded by the seeded generator
    seeds = order_seeds(np.random.default_rng(5), 7)
    for r in range(7):
        o = shuffled_order(a.size, seeds[r])
        assert sorted(o.tolist()) == list(range(a.size))  # a permutation: the same judgments, each once
        np.testing.assert_allclose(boot[r], online_elo(a[o], b[o], s[o], 4), atol=1e-9)
    assert np.ptp(boot[:, 0]) > 0  # different orders give different ratings
    np.testing.assert_array_equal(bootstrap_elo(a, b, s, 4, rounds=7, rng=np.random.default_rng(5)), boot)


def paper_sequence(wins):
    """Online Elo of agents 0 and 1 (from 1000) after a sequence of 'W' (0 beat 1) and 'L', by the paper's rule."""
    r0 = r1 = 1000.0
    for w in wins:
        if w == "W":
            d = paper_win(r0, r1)
            r0, r1 = r0 + d, r1 - d
        else:
            d = paper_win(r1, r0)
            r0, r1 = r0 - d, r1 + d
    return r0, r1


def test_elo_over_orders_by_hand_three_judgments():
    # agent 0 beat agent 1 twice and lost once: three orders, each a third of the shuffles
    #   W W L: 1003.7260 / 996.2740 -> 0 at 1507.4519 with 1 anchored at 1500
    #   W L W: 1003.9100 / 996.0900 -> 1507.8201
    #   L W W: 1004.0900 / 995.9100 -> 1508.1799 (the last result weighs most)
    ends = {seq: paper_sequence(seq) for seq in ("WWL", "WLW", "LWW")}
    anchored = {seq: r0 - r1 + 1500.0 for seq, (r0, r1) in ends.items()}
    assert anchored["WWL"] == pytest.approx(1507.4519, abs=1e-4)
    assert anchored["LWW"] == pytest.approx(1508.1799, abs=1e-4)
    got = elo_over_orders([0, 0, 0], [1, 1, 1], [1.0, 1.0, 0.0], 2, np.random.default_rng(0), orders=100,
                          anchor_index=1, anchor_value=1500.0)
    assert got.orders == 100
    # 100 orders hold every sequence several times: the median is the middle one, the 95% range the two ends
    assert got.median[0] == pytest.approx(anchored["WLW"], abs=1e-9)
    assert got.low[0] == pytest.approx(anchored["WWL"], abs=1e-9)
    assert got.high[0] == pytest.approx(anchored["LWW"], abs=1e-9)
    assert got.median[1] == got.low[1] == got.high[1] == 1500.0  # the anchor, exactly, in every order


def test_elo_over_orders_of_identical_judgments_is_the_online_value():
    # the same judgment five times: every order is the same sequence, so median = range = online Elo
    a, b, s = [0] * 5, [1] * 5, [1.0] * 5
    got = elo_over_orders(a, b, s, 3, np.random.default_rng(3), orders=100, anchor_index=2)
    online = anchor_shift(online_elo(a, b, s, 3), 2)
    np.testing.assert_allclose(got.median, online, atol=1e-9)
    np.testing.assert_allclose(got.low, online, atol=1e-9)
    np.testing.assert_allclose(got.high, online, atol=1e-9)
    # zero orders: the summary is the online Elo in the order given
    none = elo_over_orders(a, b, s, 3, np.random.default_rng(3), orders=0, anchor_index=2)
    np.testing.assert_allclose(none.median, online, atol=1e-9)


def test_bootstrap_median_moves_less_than_online_elo_when_the_order_is_shuffled():
    # X (0) loses its first 30 judgments against Y (1) and wins its last 30; Y and the anchor Z (2) split 20.
    # Online Elo rewards X for winning late; the median over 100 random orders does not see the order.
    a = np.r_[np.zeros(30, int), np.ones(20, int), np.zeros(30, int)]
    b = np.r_[np.ones(30, int), np.full(20, 2), np.ones(30, int)]
    s = np.r_[np.zeros(30), np.tile([1.0, 0.0], 10), np.ones(30)]

    def both(p):
        online = anchor_shift(online_elo(a[p], b[p], s[p], 3), 2)
        return online, elo_over_orders(a[p], b[p], s[p], 3, np.random.default_rng(1), orders=100, anchor_index=2)

    online, orders = both(np.arange(a.size))
    # the paper's number in this order is outside what 95% of random orders give: the order made it
    assert not orders.low[0] <= online[0] <= orders.high[0]
    rng = np.random.default_rng(7)
    shuffles = [rng.permutation(a.size) for _ in range(5)] + [np.arange(a.size)[::-1]]
    for p in shuffles:
        online2, orders2 = both(p)
        moved_online = np.abs(online2 - online)[:2]
        moved_median = np.abs(orders2.median - orders.median)[:2]
        assert np.all(moved_online > 10.0)  # order matters here: a case that can fail
        assert np.all(moved_median < moved_online / 5)
        assert np.all(moved_median < 5.0)  # a median of 100 orders has a Monte Carlo spread of ~1.5 points


def test_anchor_is_exact():
    r = np.array([1003.123456789, 987.1, 1012.7])
    out = anchor_shift(r, 1, 1500.0)
    assert out[1] == 1500.0
    np.testing.assert_allclose(np.diff(out), np.diff(r))
    rows = anchor_shift(np.array([[1.0, 2.0], [10.0, 30.0]]), 0)
    assert np.all(rows[:, 0] == 1500.0) and list(rows[:, 1]) == [1501.0, 1520.0]


def test_win_probability_matches_paper_examples():
    # paper: 100 points -> 64%:36%, 200 points -> 76%:24%
    assert round(float(elo_win_probability(1600, 1500)), 2) == 0.64
    assert round(float(elo_win_probability(1700, 1500)), 2) == 0.76


@pytest.mark.parametrize("bad", [dict(a=[0], b=[0], s=[1.0]), dict(a=[0], b=[5], s=[1.0]),
                                 dict(a=[0, 1], b=[1], s=[1.0]), dict(a=[0], b=[1], s=[2.0])])
def test_bad_input_is_a_clear_value_error(bad):
    with pytest.raises(ValueError):
        online_elo(bad["a"], bad["b"], bad["s"], 3)
