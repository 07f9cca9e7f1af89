"""Schedulers (uniform, balanced, active) and the live incremental ratings they read."""
import numpy as np
import pytest

from evalapp.ratings.bradley_terry import aggregate_pairs, fit_bt
from evalapp.ratings.elo import online_elo
from evalapp.ratings.live import LiveRatings
from evalapp.ratings.scheduling import SchedulerState, choose_pairs, get_rule as get_scheduler
from evalapp.ratings.trueskill_rating import trueskill_ratings

TRUTH = np.linspace(1800, 1420, 7)


def answer(left, right, rng):
    p = 1 / (1 + 10 ** ((TRUTH[right] - TRUTH[left]) / 400))
    return float(rng.random() < p)


def test_uniform_only_offers_agents_with_videos_for_the_task():
    rng = np.random.default_rng(0)
    hv = np.ones((6, 4), dtype=bool)
    hv[0, :3] = False  # task 0: only agent 3 -> never offered
    hv[1, 0] = False
    state = SchedulerState(hv)
    picks = choose_pairs(state, 3000, rng, "uniform")
    tasks = np.array([t for t, _, _ in picks])
    assert 0 not in tasks
    for t, i, j in picks:
        assert i != j and hv[t, i] and hv[t, j]
    counts = np.bincount(tasks, minlength=6)[1:]
    assert counts.min() > 500 and counts.max() < 700  # a uniformly random task
    assert not any(t == 1 and 0 in (i, j) for t, i, j in picks)


def test_balanced_covers_pairs_tasks_groups_and_sides_evenly():
    rng = np.random.default_rng(1)
    state = SchedulerState(np.ones((30, 7), dtype=bool), np.arange(30) % 6)
    picks = choose_pairs(state, 21 * 6, rng, "balanced")
    for t, left, right in picks:
        state.record(t, left, right, 1.0)
    counts = state.pair_counts
    assert counts.min() == counts.max() == 6
    for i, j in state.pairs:
        groups = {int(state.task_group[t]) for t in np.flatnonzero(state.pair_task[i, j])}
        assert len(groups) == 6  # the 6 judgments of a pair fall in 6 different task groups
        assert state.pair_left[i, j] == state.pair_left[j, i] == 3  # counterbalanced sides


def run(scheduler, n, rng, state=None, batch=10, **kw):
    state = state or SchedulerState(np.ones((12, 7), dtype=bool), np.arange(12) % 6, refit_every=batch)
    mins = []
    while state.live.n < n:
        for t, left, right in choose_pairs(state, batch, rng, scheduler, **kw) if kw else choose_pairs(state, batch, rng, scheduler):
            state.record(t, left, right, answer(left, right, rng))
        c = state.pair_counts
        mins.append(c.min() / c.mean())
    return state, np.array(mins)


def test_active_keeps_every_pair_covered_and_sides_balanced():
    rng = np.random.default_rng(2)
    state, mins = run("active", 2000, rng)
    c = state.pair_counts
    assert c.sum() == 2000
    assert mins[10:].min() >= 0.09  # the exploration floor (10% of the mean pair count) holds throughout
    assert c.max() > 2 * c.mean() * 0.9 or c.std() > 0.3 * c.mean()  # ... and it does concentrate
    # adjacent pairs (in the true order) get more than far ones
    near = np.mean([state.pair_task[i, i + 1].sum() for i in range(6)])
    far = np.mean([state.pair_task[i, j].sum() for i in range(7) for j in range(i + 3, 7)])
    assert near > 2 * far
    left = state.pair_left
    assert np.abs(left - left.T).max() <= 1
    tasks = state.pair_task.sum(axis=(0, 1)) // 2
    assert tasks.min() > 0.8 * tasks.mean()  # tasks (and so task groups) stay covered


def test_active_recovers_from_a_planted_wrong_order():
    """BASALT's greedy rule can freeze a wrong order; here the study starts from 140 misleading judgments in which
    the weakest agent beat everyone and the strongest lost to everyone, and active must still find the truth."""
    rng = np.random.default_rng(3)
    state = SchedulerState(np.ones((6, 7), dtype=bool), refit_every=10)
    for rep in range(10):
        for i in range(7):
            for j in range(i + 1, 7):
                state.record(rep % 6, j, i, 1.0 if (i == 0 or j == 6) else answer(j, i, rng))
    assert np.argmax(state.live.bt) != 0
    state, _ = run("active", 140 + 3000, rng, state=state)
    est = state.live.bt
    assert list(np.argsort(-est)) == list(range(7))


def test_active_batch_is_spread_by_fantasy_updates():
    rng = np.random.default_rng(4)
    state, _ = run("balanced", 210, rng)
    picks = choose_pairs(state, 10, rng, "active")
    assert len({(min(left, right), max(left, right)) for _, left, right in picks}) >= 2  # not ten copies of one pair
    assert all(isinstance(x, int) for p in picks for x in p)


def test_unknown_scheduler_says_did_you_mean():
    with pytest.raises(ValueError, match="did you mean 'active'"):
        get_scheduler("activ")


def test_no_task_with_two_agents_is_an_error():
    with pytest.raises(ValueError, match="no task"):
        SchedulerState(np.eye(3, dtype=bool))


def random_judgments(rng, n, K):
    """n random judgments among K agents (never an agent against itself); a win, a loss and a tie equally likely."""
    a = rng.integers(0, K, n)
    b = (a + rng.integers(1, K, n)) % K
    return a, b, rng.choice([0.0, 0.5, 1.0], n)


def test_live_ratings_equal_the_batch_raters():
    n = 600
    a, b, s = random_judgments(np.random.default_rng(5), n, 5)
    live = LiveRatings.from_judgments(a, b, s, 5, left=np.ones(n, dtype=bool), refit_every=50)
    np.testing.assert_allclose(live.elo, online_elo(a, b, s, 5), atol=1e-9)
    mu, sig = trueskill_ratings(a, b, s, 5, method="library")
    np.testing.assert_allclose(live.ts_mu, mu, atol=1e-9)
    np.testing.assert_allclose(live.ts_sigma, sig, atol=1e-9)
    live.refit()
    np.testing.assert_allclose(live.bt, fit_bt(aggregate_pairs(a, b, s, 5))[0], atol=1e-6)
    assert live.left_games == n and abs(live.left_wins - s.sum()) < 1e-9
    with pytest.raises(ValueError):
        live.add(0, 0, 1.0)


def _live_state(live):
    return (live.elo, live.ts_mu, live.ts_sigma, live.points, live.games, live.n, live.left_games, live.left_wins)


def test_replay_is_add_one_at_a_time():
    rng = np.random.default_rng(8)
    n = 400
    a, b, s = random_judgments(rng, n, 6)
    lf = rng.random(n) < 0.5
    one, many = LiveRatings(6), LiveRatings(6)
    for t in range(150):  # replay on top of a state that already holds judgments
        one.add(int(a[t]), int(b[t]), float(s[t]), bool(lf[t]))
        many.add(int(a[t]), int(b[t]), float(s[t]), bool(lf[t]))
    for t in range(150, n):
        one.add(int(a[t]), int(b[t]), float(s[t]), bool(lf[t]))
    many.replay(a[150:], b[150:], s[150:], left=lf[150:])
    for x, y in zip(_live_state(one), _live_state(many)):
        np.testing.assert_array_equal(x, y)
    before = [np.copy(x) for x in _live_state(many)]
    for bad in [dict(a=[0, 1], b=[1, 1], score=[1.0, 1.0]), dict(a=[0], b=[1], score=[0.3]),
                dict(a=[0, 1], b=[1, 2], score=[1.0, 0.0], left=[True])]:
        with pytest.raises(ValueError):
            many.replay(**bad)
    for x, y in zip(before, _live_state(many)):  # a refused batch changes nothing
        np.testing.assert_array_equal(x, y)


def test_record_many_is_record_one_at_a_time():
    rng = np.random.default_rng(9)
    hv = np.ones((4, 5), dtype=bool)
    one, many = SchedulerState(hv, np.array([0, 0, 1, 1])), SchedulerState(hv, np.array([0, 0, 1, 1]))
    picks = choose_pairs(one, 120, rng, "uniform")
    score = rng.choice([0.0, 0.5, 1.0], len(picks))
    for (t, left, right), sc in zip(picks, score):
        one.record(t, left, right, float(sc))
    t, left, right = (np.array(x) for x in zip(*picks))
    many.record_many(t, left, right, score)
    np.testing.assert_array_equal(one.pair_task, many.pair_task)
    np.testing.assert_array_equal(one.pair_left, many.pair_left)
    for x, y in zip(_live_state(one.live), _live_state(many.live)):
        np.testing.assert_array_equal(x, y)
    with pytest.raises(ValueError, match="task indices"):
        many.record_many([4], [0], [1], [1.0])
    np.testing.assert_array_equal(one.pair_task, many.pair_task)


def test_live_bt_is_refitted_every_k_judgments():
    live = LiveRatings(3, refit_every=5, trueskill=False)
    live.add(0, 1, 1.0)
    first = live.bt.copy()  # first read fits
    for _ in range(3):
        live.add(0, 1, 1.0)
    np.testing.assert_array_equal(live.bt, first)  # 4 judgments since: still the old fit
    live.add(0, 2, 1.0)
    live.add(0, 2, 1.0)
    assert not np.array_equal(live.bt, first)


@pytest.mark.parametrize("criterion,kappa,stability", [("sign", 0.7, 0.02), ("sign", 1.0, 0.0), ("sign", 0.7, 5.0),
                                                      ("discordance", 1.0, 0.0)])
def test_compiled_active_rule_matches_the_numpy_criterion(criterion, kappa, stability):
    from evalapp.ratings.scheduling import _active_kernel, adjacent_in_order, expected_discordance_gain

    rng = np.random.default_rng(6)
    state, _ = run("balanced", 300, rng)
    live = state.live
    gain, _ = expected_discordance_gain(live.bt, live.bt_cov, state.pairs, kappa, criterion, stability)
    stab = stability * adjacent_in_order(live.bt, state.pairs)
    e = _active_kernel(live.bt, live.bt_cov, state.pairs[:, 0].copy(), state.pairs[:, 1].copy(), state.pair_counts,
                       1, 0.0, 0.0, kappa, criterion == "sign", stab, np.zeros(1))
    assert e[0] == int(np.argmax(gain))


def test_adjacent_in_order_follows_the_estimate_not_the_index():
    from evalapp.ratings.scheduling import adjacent_in_order

    pairs = np.array([[0, 1], [0, 2], [1, 2], [0, 3], [1, 3], [2, 3]])
    # estimated order 2 > 0 > 3 > 1: neighbours are (0, 2), (0, 3), (1, 3)
    assert adjacent_in_order(np.array([10.0, -30.0, 40.0, -5.0]), pairs).tolist() == [False, True, False, True,
                                                                                       True, False]


def test_stability_weight_keeps_feeding_a_neighbour_that_looks_decided():
    """Late in a study every neighbour looks decided and phi(z) alone chases the least decided one (z = 3 gets
    e^13.5 times the weight of z = 6), so a neighbour whose gap happens to look large is starved and its
    overestimated gap never corrected; the stability weight keeps it in the running."""
    from evalapp.ratings.scheduling import expected_discordance_gain

    ratings = np.array([120.0, 0.0, -60.0])  # neighbours (0, 1) at z = 6 and (1, 2) at z = 3 (sd 20)
    cov = np.array([[200.0, -100.0, -100.0], [-100.0, 200.0, -100.0], [-100.0, -100.0, 200.0]]) / 1.5
    pairs = np.array([[0, 1], [0, 2], [1, 2]])
    plain, _ = expected_discordance_gain(ratings, cov, pairs, 1.0, "sign", 0.0)
    steady, _ = expected_discordance_gain(ratings, cov, pairs, 1.0, "sign", 0.02)
    assert int(np.argmax(plain)) == 2 and plain[0] / plain[2] < 0.3
    assert steady[0] / steady[2] > 0.6
