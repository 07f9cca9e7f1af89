"""Online Elo exactly as the paper, checked by hand; bootstrap over orders; the exact anchor."""
import numpy as np
import pytest

from evalapp.ratings.elo import (anchor_shift, bootstrap_elo, elo_history, elo_win_probability, online_elo,
                                 online_elo_reference)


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
    # each round is online Elo over one permutation drawn by the same seeded generator
    rng = np.random.default_rng(5)
    orders = rng.permuted(np.broadcast_to(np.arange(a.size), (7, a.size)), axis=1)
    for r in range(7):
        o = orders[r]
        np.testing.assert_allclose(boot[r], online_elo(a[o], b[o], s[o], 4), atol=1e-9)
    assert np.ptp(boot[:, 0]) > 0  # different orders give different ratings
    # chunking does not change the result
    small = bootstrap_elo(a, b, s, 4, rounds=7, rng=np.random.default_rng(5), chunk_bytes=1)
    np.testing.assert_allclose(small, boot)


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
