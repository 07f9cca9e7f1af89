"""Style control (BT with covariates): hand-checked cases, recovery of planted side and length effects with interval
coverage over many simulated data sets, and a ranking that plain BT gets wrong and the controlled fit gets right."""
import os

import numpy as np
import pytest

from evalapp.ratings.bradley_terry import ALPHA, aggregate_pairs, bt_with_intervals, fit_bt
from evalapp.ratings.style import aggregate_style, fit_style, style_covariates, style_with_intervals

LEFT, LENGTH = 0.3, 0.8  # planted effects, natural logits


def draw_styled(strength, n, rng, short_share, left=LEFT, length=LENGTH):
    """n judgments among agents of Elo ``strength``; agent k's video ended early (uniform 60..600 of 600 frames)
    with probability short_share[k]; a is on the left half of the time."""
    K = len(strength)
    a = rng.integers(0, K, n)
    b = (a + rng.integers(1, K, n)) % K
    a_left = rng.random(n) < 0.5
    short = np.asarray(short_share)
    fa = np.where(rng.random(n) < short[a], rng.integers(60, 600, n), 600).astype(float)
    fb = np.where(rng.random(n) < short[b], rng.integers(60, 600, n), 600).astype(float)
    z = style_covariates(n, left=a_left, frames_a=fa, frames_b=fb)
    logit = ALPHA * (strength[a] - strength[b]) + left * z["left"] + length * z["length"]
    s = (rng.random(n) < 1.0 / (1.0 + np.exp(-logit))).astype(float)
    return a, b, s, a_left, fa, fb


def test_covariates_by_hand():
    z = style_covariates(3, left=[True, False, True], frames_a=[600, 300, np.nan], frames_b=[200, 300, 100])
    np.testing.assert_allclose(z["left"], [1, -1, 1])
    np.testing.assert_allclose(z["length"], [0.5, 0.0, 0.0])  # (600 - 200) / 800; equal; unknown -> 0
    np.testing.assert_allclose(z["ended_early"], [-1, 0, 0])  # b's video is the shorter one in the first
    assert set(z) == {"left", "length", "ended_early"}
    d = style_covariates(2, difficulty_a=[2.0, np.nan], difficulty_b=[0.5, 1.0])
    np.testing.assert_allclose(d["difficulty"], [1.5, 0.0])


def test_aggregation_flips_pairs_and_drops_constant_covariates():
    # (1 vs 0, a on the left, a won) is the same cell as (0 vs 1, b on the left, b won)
    sc = aggregate_style([1, 0], [0, 1], [1.0, 0.0], 2, {"left": [1.0, -1.0], "length": [0.0, 0.0]})
    assert sc.count.tolist() == [2.0]
    assert sc.i.tolist() == [0] and sc.j.tolist() == [1]
    assert sc.score.tolist() == [0.0] and sc.z.tolist() == [[-1.0]]
    assert sc.names == ("left",) and "length" in sc.not_fitted
    with pytest.raises(ValueError, match="one entry per judgment"):
        aggregate_style([0], [1], [1.0], 2, {"left": [1.0, 1.0]})


def test_without_covariates_it_is_bt_and_the_side_term_is_bts_position_effect():
    rng = np.random.default_rng(1)
    a, b, s, a_left, fa, fb = draw_styled(np.array([1600.0, 1500.0, 1450.0]), 3000, rng, [0, 0, 0], length=0.0)
    r, coef = fit_style(aggregate_style(a, b, s, 3, {}))
    rb, _ = fit_bt(aggregate_pairs(a, b, s, 3))
    np.testing.assert_allclose(r, rb, atol=1e-6)
    assert coef.size == 0
    # with the side only, the fit is BT's position model: same ratings, h = beta / ALPHA
    r2, c2 = fit_style(aggregate_style(a, b, s, 3, {"left": np.where(a_left, 1.0, -1.0)}))
    rp, h = fit_bt(aggregate_pairs(a, b, s, 3, left=a_left), position=True)
    np.testing.assert_allclose(r2, rp, atol=1e-4)
    assert abs(c2[0] / ALPHA - h) < 1e-3


def _recovery(n_sets, n, rounds, seed):
    rng = np.random.default_rng(seed)
    truth = np.array([1560.0, 1530.0, 1500.0, 1470.0, 1440.0])
    est, cover = [], []
    for _ in range(n_sets):
        a, b, s, a_left, fa, fb = draw_styled(truth, n, rng, [0.6, 0.4, 0.7, 0.5, 0.6])
        res = style_with_intervals(a, b, s, 5, style_covariates(n, a_left, fa, fb), rng=rng, rounds=rounds,
                                   anchor_index=2)
        c = dict(zip(res.names, res.coef))
        ci = dict(zip(res.names, res.coef_ci))
        est.append([c["left"], c["length"]])
        cover.append([ci["left"][0] <= LEFT <= ci["left"][1], ci["length"][0] <= LENGTH <= ci["length"][1]])
    est, cover = np.array(est), np.array(cover)
    err = est.mean(axis=0) - [LEFT, LENGTH]
    print(f"\nstyle recovery, {n_sets} data sets x {n}: mean error left {err[0]:+.4f}, length {err[1]:+.4f}; "
          f"coverage left {cover[:, 0].mean():.3f}, length {cover[:, 1].mean():.3f}")
    return err, cover.mean(axis=0)


def test_recovers_planted_side_and_length_effects_small():
    # the default suite's smaller check: 30 data sets of 3000 (the length coefficient's sd is ~0.2 a data set, so
    # the mean of 30 has sd ~0.04, and 30 intervals cover with a binomial spread of ~4 points)
    err, cov = _recovery(30, 3000, 100, seed=7)
    assert np.all(np.abs(err) < 0.1)
    assert np.all(cov >= 0.85)


@pytest.mark.slow
def test_recovers_planted_side_and_length_effects_over_200_data_sets():
    # the bar: mean error within +-0.05 and 95% intervals covering >= 93%, over 200 data sets of 10,000
    err, cov = _recovery(int(os.environ.get("STYLE_SETS", 200)), 10_000, 300, seed=2026)
    assert np.all(np.abs(err) < 0.05)
    assert np.all(cov >= 0.93)


def test_controlled_ranking_recovers_the_order_plain_bt_gets_wrong():
    # A is truly best by 30 Elo, but its videos end early (short) most of the time and annotators favour the
    # longer video: plain BT (with its position term) ranks A below B; the controlled fit puts A first
    rng = np.random.default_rng(11)
    truth = np.array([1530.0, 1500.0, 1450.0, 1400.0])
    a, b, s, a_left, fa, fb = draw_styled(truth, 20_000, rng, [0.9, 0.05, 0.1, 0.1])
    plain = bt_with_intervals(a, b, s, 4, rng=np.random.default_rng(0), rounds=200, anchor_index=1, left=a_left)
    ctrl = style_with_intervals(a, b, s, 4, style_covariates(len(a), a_left, fa, fb), rng=np.random.default_rng(0),
                                rounds=200, anchor_index=1)
    assert list(np.argsort(-plain.ratings)) != [0, 1, 2, 3]
    assert list(np.argsort(-ctrl.ratings)) == [0, 1, 2, 3]
    np.testing.assert_array_less(np.abs(ctrl.ratings - truth), 20.0)
    assert ctrl.ci_low[1] == ctrl.ci_high[1] == 1500.0  # anchored, round by round
    assert np.all((ctrl.ci_low <= truth) & (truth <= ctrl.ci_high))


def test_ratings_command_style_control_from_file_columns(tmp_path):
    import csv
    import json

    from click.testing import CliRunner

    from evalapp.cli.ratings import ratings_cmd

    truth = np.array([1530.0, 1500.0, 1450.0])
    a, b, s, a_left, fa, fb = draw_styled(truth, 1500, np.random.default_rng(3), [0.8, 0.1, 0.2])
    names = ["GROOT", "VPT(bc)", "random"]
    f = tmp_path / "j.csv"
    with open(f, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["agent_a", "agent_b", "outcome", "left", "frames_a", "frames_b", "seed"])
        for x, y, z, lf, p, q in zip(a, b, s, a_left, fa, fb):
            w.writerow([names[x], names[y], {1.0: "a", 0.0: "b"}[z], "a" if lf else "b", int(p), int(q), 7])
        w.writerow(["GROOT", "random", "a", "a", "long", 600, 7])  # a bad row: named, skipped
    r = CliRunner().invoke(ratings_cmd, [str(f), "--style-control", "--bootstrap", "100", "--elo-orders", "0",
                                         "--format", "json"])
    assert r.exit_code == 0, r.output
    board = json.loads(r.output)
    cov = board["style"]["covariates"]
    assert set(cov) == {"left", "length", "ended_early"}
    assert cov["left"]["ci_low"] < LEFT < cov["left"]["ci_high"]
    assert "difficulty" in board["style"]["not_fitted"]
    assert board["source"]["bad_rows"] == [{"line": 1502, "reason": "frames_a 'long' is not a number of frames"}]
    rows = {x["name"]: x for x in board["agents"]}
    assert rows["VPT(bc)"]["style_bt"] == 1500.0
    assert rows["GROOT"]["style_bt"] > rows["GROOT"]["bt"]  # its short videos cost it under plain BT
    r = CliRunner().invoke(ratings_cmd, [str(f), "--style-control", "--bootstrap", "20", "--elo-orders", "0"])
    assert "Style control (BT with covariates" in r.output and "BT style" in r.output
