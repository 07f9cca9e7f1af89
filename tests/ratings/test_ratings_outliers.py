"""The outlier check: a stated false-positive rate for annotators who judge like the others, and the crowd
simulation (through `evalapp simulate`) in which 20% of annotators vote at random."""
from __future__ import annotations

import json

import numpy as np
from click.testing import CliRunner

from evalapp.cli.ratings import simulate_cmd
from evalapp.ratings.elo import elo_win_probability
from evalapp.ratings.outliers import consensus_outliers, shared_pair_agreement


def test_honest_annotators_are_flagged_at_most_at_the_stated_rate():
    rng = np.random.default_rng(7)
    s = np.linspace(2000, 1400, 10)
    U, m = 200, 40
    who = np.repeat(np.arange(U), m)
    a = rng.integers(0, 10, who.size)
    b = (a + rng.integers(1, 10, who.size)) % 10
    score = (rng.random(who.size) < elo_win_probability(s[a], s[b])).astype(float)
    res = consensus_outliers(a, b, score, who, 10, U, alpha=0.05)
    assert res["flagged"].mean() <= 0.05 + 2 * np.sqrt(0.05 * 0.95 / U)  # alpha, within sampling error
    assert np.all(res["decided"] == m) and np.all(res["expected_agreement"] > 0.5)


def test_a_contrarian_is_flagged_and_ties_are_left_out():
    rng = np.random.default_rng(1)
    s = np.linspace(2000, 1400, 6)
    who = np.repeat(np.arange(11), 30)
    a = rng.integers(0, 6, who.size)
    b = (a + rng.integers(1, 6, who.size)) % 6
    score = (rng.random(who.size) < elo_win_probability(s[a], s[b])).astype(float)
    score[who == 10] = (s[a] < s[b])[who == 10].astype(float)  # always the weaker agent
    score[(who == 9) & (np.arange(who.size) % 2 == 0)] = 0.5
    res = consensus_outliers(a, b, score, who, 6, 11)
    assert res["flagged"][10] and not res["flagged"][:9].any()
    assert res["decided"][9] == 15 and res["agreement"][10] == 0.0


def test_shared_pair_agreement_counts_only_items_others_judged():
    shared, agree = shared_pair_agreement([0, 0, 0, 1, 2, 2], [2, 2, 0, 2, 0, 0], [0, 1, 2, 0, 1, 2], 3)
    assert shared.tolist() == [1, 2, 2]
    assert agree.tolist() == [0.5, 0.75, 0.5]


def test_simulate_with_20_percent_random_voters():
    """evalapp simulate --agents 16 --top 2000 --bottom 1400 --annotators 50 --random-annotators 0.2
    --judgments 4000 --studies 10: the documented run (docs/ratings.md)."""
    r = CliRunner().invoke(simulate_cmd, ["--agents", "16", "--top", "2000", "--bottom", "1400", "--annotators", "50",
                                          "--random-annotators", "0.2", "--judgments", "4000", "--studies", "10",
                                          "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["random"] == 100 and out["honest"] == 400
    assert out["random_flagged_share"] >= 0.8
    assert out["false_flag_share"] <= 0.05
    assert out["tau_judged"] < out["tau_clean"]  # the random voters did harm the ranking
    assert abs(out["tau_clean"] - out["tau_excluded"]) <= 0.02
