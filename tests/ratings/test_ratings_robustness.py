"""The robustness audit (judgments to drop to swap adjacent agents) against brute-force refits of every subset of up
to 3 judgments on small data sets, hand-checked cases, and the leaderboard's sentence."""
import itertools

import numpy as np

from evalapp.ratings.bradley_terry import PairCounts, aggregate_pairs, count_matrices, fit_bt, fit_bt_matrix
from evalapp.ratings.leaderboard import build_leaderboard, format_leaderboard
from evalapp.ratings.robustness import TIE, drop_to_swap, influence, ranking_robustness


def brute_force(a, b, s, K, above, below, max_size=3):
    """The fewest judgments (up to max_size) whose removal puts ``below`` at or above ``above``, by refitting every
    subset (with the K x K Newton fit, an implementation independent of the audit's); None if none does."""
    n = len(a)
    for size in range(1, max_size + 1):
        for drop in itertools.combinations(range(n), size):
            keep = np.ones(n, dtype=bool)
            keep[list(drop)] = False
            pts, games = count_matrices(a[keep], b[keep], s[keep], K)
            r, _ = fit_bt_matrix(pts, games, l2=1e-3, tol=1e-12)
            if r[below] >= r[above] - TIE:  # level counts as swapped, as in the audit
                return size
    return None


def small_sets():
    rng = np.random.default_rng(12)
    out = []
    while len(out) < 6:
        K = int(rng.integers(3, 5))
        n = int(rng.integers(14, 22))
        a = rng.integers(0, K, n)
        b = (a + rng.integers(1, K, n)) % K
        strength = rng.normal(0, 60, K)
        p = 1 / (1 + 10 ** ((strength[b] - strength[a]) / 400))
        s = np.where(rng.random(n) < 0.15, 0.5, (rng.random(n) < p).astype(float))
        out.append((a, b, s, K))
    return out


def test_agrees_with_brute_force_over_every_subset_up_to_size_3():
    within = 0
    for case, (a, b, s, K) in enumerate(small_sets()):
        audit = ranking_robustness(a, b, s, K)
        assert audit, "a ranking of at least two agents"
        pc = aggregate_pairs(a, b, s, K)
        for pair in audit:
            truth = brute_force(a, b, s, K, pair.above, pair.below)
            if truth is not None:
                within += 1
                assert pair.drop == truth, (case, pair, truth)
            else:
                assert pair.drop is None or pair.drop > 3
            if pair.drop is not None:  # the set found is confirmed by an exact refit
                removed = np.zeros(len(pc.count))
                for c, k in pair.cells:
                    removed[c] = k
                assert removed.sum() == pair.drop
                r, _ = fit_bt(PairCounts(pc.i, pc.j, pc.outcome, pc.count - removed, K, False))
                assert r[pair.below] >= r[pair.above] - TIE
    assert within >= 6  # most adjacent pairs of these small sets swap with at most 3 judgments dropped


def test_hand_checked_two_agents():
    # 6 wins to 4 for agent 0: dropping wins of 0 is what swaps; 2 wins dropped -> 4 : 4, equal ratings (a swap
    # under "at or above"); 1 dropped -> 5 : 4, still ahead
    a = np.zeros(10, dtype=int)
    b = np.ones(10, dtype=int)
    s = np.array([1.0] * 6 + [0.0] * 4)
    (pair,) = ranking_robustness(a, b, s, 2)
    assert (pair.above, pair.below, pair.drop) == (0, 1, 2)
    pc = aggregate_pairs(a, b, s, 2)
    assert [(int(pc.outcome[c]), k) for c, k in pair.cells] == [(2, 2)]  # two of agent 0's wins
    # the influence of dropping one of 0's wins is negative, one of its losses positive
    r, _ = fit_bt(pc)
    delta = influence(pc, r, 0, 1)
    assert delta[pc.outcome == 2][0] < 0 < delta[pc.outcome == 0][0]
    assert pair.estimate in (1, 2, 3)


def test_a_clear_gap_needs_many_and_a_clean_sweep_needs_all():
    rng = np.random.default_rng(0)
    n = 1500
    a = rng.integers(0, 3, n)
    b = (a + rng.integers(1, 3, n)) % 3
    truth = np.array([1700.0, 1500.0, 1480.0])
    s = (rng.random(n) < 1 / (1 + 10 ** ((truth[b] - truth[a]) / 400))).astype(float)
    top, close = ranking_robustness(a, b, s, 3)
    assert top.above == 0 and top.drop > 50
    assert close.drop < top.drop
    # the first-order estimate is given beside it; dropping a large share (here ~30%) is far from first order,
    # which is why the count shown is the refit's
    assert top.estimate is not None and top.estimate > 0
    # agent 0 won all 3 games against agent 1: only dropping all 3 levels them (no data: equal ratings)
    pc = aggregate_pairs([0, 0, 0], [1, 1, 1], [1.0, 1.0, 1.0], 2)
    assert drop_to_swap(pc, 0, 1).drop == 3


def test_leaderboard_says_how_many_judgments_hold_each_rank():
    rng = np.random.default_rng(4)
    n = 600
    a = rng.integers(0, 3, n)
    b = (a + rng.integers(1, 3, n)) % 3
    truth = np.array([1600.0, 1500.0, 1450.0])
    s = (rng.random(n) < 1 / (1 + 10 ** ((truth[b] - truth[a]) / 400))).astype(float)
    board = build_leaderboard(["GROOT", "VPT(bc)", "random"], a, b, s, bootstrap=50, elo_orders=0)
    rob = board["robustness"]
    assert [x["rank"] for x in rob] == [1, 2]
    assert rob[0]["above"] == "GROOT" and rob[0]["of"] == n and rob[0]["drop"] >= 1
    rows = {r["name"]: r for r in board["agents"]}
    assert rows["GROOT"]["holds_unless"] == rob[0]["drop"]
    assert rows["random"]["holds_unless"] is None  # the last has no one below it
    text = format_leaderboard(board, "table")
    assert f"rank 1 holds unless {rob[0]['drop']:,} of {n:,} judgments are dropped" in text
