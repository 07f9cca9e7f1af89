"""The Davidson ties model: hand-checked cases, an independent likelihood check, recovery of nu and the ratings from
100,000 judgments drawn from the model, the bootstrap, and the leaderboard's ``ties="davidson"``."""
import numpy as np
import pytest

from evalapp.ratings.bradley_terry import ALPHA, PairCounts, aggregate_pairs, bt_with_intervals, fit_bt
from evalapp.ratings.davidson import (bootstrap_davidson, davidson_log_likelihood, davidson_probabilities,
                                      fit_davidson)
from evalapp.ratings.leaderboard import build_leaderboard, format_leaderboard


def draw_davidson(strength, nu, n, rng):
    K = len(strength)
    a = rng.integers(0, K, n)
    b = (a + rng.integers(1, K, n)) % K
    pw, pt, _ = davidson_probabilities(ALPHA * (strength[a] - strength[b]), nu)
    u = rng.random(n)
    s = np.where(u < pw, 1.0, np.where(u < pw + pt, 0.5, 0.0))
    return a, b, s


def test_probabilities_by_hand():
    # equal agents: 1 / (2 + nu) each way, nu / (2 + nu) a tie
    pw, pt, pl = davidson_probabilities(np.array([0.0]), 1.0)
    np.testing.assert_allclose([pw[0], pt[0], pl[0]], [1 / 3, 1 / 3, 1 / 3])
    # d = 2 ln 2 -> e^(d/2) = 2, e^(-d/2) = 1/2; nu = 0.5: D = 3
    d = np.array([2 * np.log(2.0)])
    pw, pt, pl = davidson_probabilities(d, 0.5)
    np.testing.assert_allclose([pw[0], pt[0], pl[0]], [2 / 3, 1 / 6, 1 / 6])
    # nu = 0 is BT: P(i wins) = 1 / (1 + e^-d); huge d stays finite
    pw, pt, _ = davidson_probabilities(np.array([1.3, 800.0]), 0.0)
    np.testing.assert_allclose(pw, [1 / (1 + np.exp(-1.3)), 1.0])
    assert pt[0] == 0.0


def test_two_agents_closed_form():
    # w wins, t ties, n_l losses: the score equations give P = (w, t, n_l) / n, so d_hat = ln(w / n_l) and
    # nu_hat = t / sqrt(w n_l)
    w, t, n_l = 30, 20, 10
    a = [0] * (w + t + n_l)
    b = [1] * (w + t + n_l)
    s = [1.0] * w + [0.5] * t + [0.0] * n_l
    r, h, nu = fit_davidson(aggregate_pairs(a, b, s, 2), l2=0.0)
    assert h is None
    assert abs(ALPHA * (r[0] - r[1]) - np.log(w / n_l)) < 1e-8
    assert abs(nu - t / np.sqrt(w * n_l)) < 1e-8
    assert abs(r.sum()) < 1e-9
    # BT (tie = half a win) shrinks the same difference: 40 points of 60 -> ln 2
    rb, _ = fit_bt(aggregate_pairs(a, b, s, 2), l2=0.0)
    assert abs(ALPHA * (rb[0] - rb[1]) - np.log(2.0)) < 1e-6


def test_optimum_checked_by_an_independent_likelihood():
    rng = np.random.default_rng(3)
    a, b, s = draw_davidson(np.array([1500.0, 1420.0, 1610.0, 1550.0]), 0.6, 400, rng)
    pc = aggregate_pairs(a, b, s, 4)
    r, _, nu = fit_davidson(pc, l2=0.0)

    def ll(x, v):  # straight from the judgments, no aggregation
        e = np.exp(ALPHA * (x[a] - x[b]) / 2)
        D = e + 1 / e + v
        return float(np.sum(np.where(s == 1.0, np.log(e / D), np.where(s == 0.5, np.log(v / D), np.log(1 / e / D)))))

    assert abs(ll(r, nu) - davidson_log_likelihood(r, nu, pc)) < 1e-8
    for k in range(4):  # every coordinate move lowers the likelihood
        for eps in (-0.5, 0.5):
            x = r.copy()
            x[k] += eps
            assert ll(x, nu) < ll(r, nu)
    for f in (0.98, 1.02):
        assert ll(r, nu * f) < ll(r, nu)


def test_recovers_nu_and_ratings_from_100000_judgments():
    truth = np.array([1700.0, 1600.0, 1500.0, 1350.0])
    nu_true = 0.8  # 29% ties between equal agents
    a, b, s = draw_davidson(truth, nu_true, 100_000, np.random.default_rng(2026))
    res = bt_with_intervals(a, b, s, 4, rng=np.random.default_rng(1), rounds=200, anchor_index=2, ties="davidson")
    assert res.ties == "davidson"
    assert abs(res.nu / nu_true - 1.0) < 0.10
    np.testing.assert_array_less(np.abs(res.ratings - truth), 5.0)
    assert res.nu_ci[0] < nu_true < res.nu_ci[1]
    # "a tie is half a win" misses the same ratings by more than 5 Elo (ties shrink its differences)
    half = bt_with_intervals(a, b, s, 4, rng=np.random.default_rng(1), rounds=0, anchor_index=2)
    assert np.max(np.abs(half.ratings - truth)) > 5.0
    assert half.nu is None


def test_bootstrap_and_position_term():
    rng = np.random.default_rng(5)
    truth = np.array([1550.0, 1500.0, 1450.0])
    a, b, s = draw_davidson(truth, 0.5, 3000, rng)
    pc = aggregate_pairs(a, b, s, 3)
    r, _, nu = fit_davidson(pc)
    boot = bootstrap_davidson(pc, 300, np.random.default_rng(0), point=np.concatenate([r, [nu]]))
    assert boot.shape == (300, 4)
    np.testing.assert_allclose(boot[:, :3].sum(axis=1), 0.0, atol=1e-6)  # each round mean zero
    assert abs(np.median(boot[:, 3]) - nu) < 0.05
    sd = boot[:, :3].std(axis=0)
    assert np.all((sd > 3) & (sd < 30))
    # the position term: a shown on the left with a planted 60-point edge
    left = rng.random(20_000) < 0.5
    K = 3
    aa = rng.integers(0, K, 20_000)
    bb = (aa + rng.integers(1, K, 20_000)) % K
    edge = np.where(left, 60.0, -60.0)
    pw, pt, _ = davidson_probabilities(ALPHA * (truth[aa] - truth[bb] + edge), 0.5)
    u = rng.random(20_000)
    ss = np.where(u < pw, 1.0, np.where(u < pw + pt, 0.5, 0.0))
    _, h, _ = fit_davidson(aggregate_pairs(aa, bb, ss, K, left=left), position=True)
    assert abs(h - 60.0) < 12.0


def test_no_ties_gives_bt_and_nu_near_zero():
    rng = np.random.default_rng(4)
    a = rng.integers(0, 3, 500)
    b = (a + rng.integers(1, 3, 500)) % 3
    s = (rng.random(500) < 0.6).astype(float)
    r, _, nu = fit_davidson(aggregate_pairs(a, b, s, 3))
    rb, _ = fit_bt(aggregate_pairs(a, b, s, 3))
    assert nu < 1e-6
    np.testing.assert_allclose(r, rb, atol=1e-3)


def test_unknown_ties_model_is_refused():
    with pytest.raises(ValueError, match="davidson"):
        bt_with_intervals([0], [1], [1.0], 2, ties="thirds")


def test_leaderboard_reports_nu():
    a, b, s = draw_davidson(np.array([1600.0, 1500.0, 1400.0]), 0.7, 2000, np.random.default_rng(8))
    board = build_leaderboard(["A", "B", "VPT(bc)"], a, b, s, anchor="VPT(bc)", bootstrap=100, elo_orders=0,
                              ties="davidson")
    assert board["ties"] == "davidson"
    assert 0.5 < board["nu"] < 0.9
    assert board["nu_ci_low"] < board["nu"] < board["nu_ci_high"]
    assert "Davidson" in format_leaderboard(board, "table")
    plain = build_leaderboard(["A", "B", "VPT(bc)"], a, b, s, bootstrap=0, elo_orders=0)
    assert plain["ties"] == "half" and plain["nu"] is None
    # the same PairCounts type feeds both models
    assert isinstance(aggregate_pairs(a, b, s, 3), PairCounts)


def test_ratings_command_ties_davidson(tmp_path):
    import json

    from click.testing import CliRunner

    from evalapp.cli.ratings import ratings_cmd

    a, b, s = draw_davidson(np.array([1600.0, 1500.0, 1400.0]), 0.7, 600, np.random.default_rng(9))
    names = ["GROOT", "VPT(bc)", "random"]
    out = {1.0: "a", 0.5: "tie", 0.0: "b"}
    f = tmp_path / "j.csv"
    f.write_text("agent_a,agent_b,outcome\n" + "".join(f"{names[x]},{names[y]},{out[z]}\n" for x, y, z in zip(a, b, s)))
    r = CliRunner().invoke(ratings_cmd, [str(f), "--ties", "davidson", "--bootstrap", "50", "--elo-orders", "0",
                                         "--format", "json"])
    assert r.exit_code == 0, r.output
    board = json.loads(r.output)
    assert board["ties"] == "davidson" and board["nu"] > 0.3
    r = CliRunner().invoke(ratings_cmd, [str(f), "--ties", "thirds"])
    assert r.exit_code == 2 and "davidson" in r.output
