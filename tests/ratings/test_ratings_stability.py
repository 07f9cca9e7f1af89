"""The stability rule (provisional agents) by hand and on the leaderboard's surfaces, its check in the simulator,
and `evalapp simulate --compare` (several schedulers on the same studies in one call)."""
import csv
import io
import json

import numpy as np
from click.testing import CliRunner

from evalapp.cli.ratings import simulate_cmd
from evalapp.ratings.leaderboard import build_leaderboard, format_leaderboard
from evalapp.ratings.minimums import PROVISIONAL_JUDGMENTS, PROVISIONAL_WIDTH, provisional
from evalapp.ratings.simulate import SimConfig, run_studies, stability, strengths_between


def test_rule_by_hand():
    N, W = PROVISIONAL_JUDGMENTS, PROVISIONAL_WIDTH
    assert provisional(N - 1, 1500.0, 1501.0)  # too few, however narrow
    assert not provisional(N, 1500.0, 1500.0 + W - 0.1)
    assert provisional(N, 1500.0, 1500.0 + W)  # "narrower than W": W itself is still provisional
    assert provisional(N + 100, None, None)  # no interval
    assert not provisional(N, 1500.0, 1500.0, is_anchor=True) and provisional(N - 1, 1500.0, 1500.0, is_anchor=True)
    assert not provisional(5, 0.0, 10.0, judgments=5, width=20.0)


def test_leaderboard_marks_provisional_agents_on_every_surface():
    rng = np.random.default_rng(0)
    # A and B: many judgments; C: a newcomer with 12
    a = np.r_[np.zeros(1500, int), np.full(6, 2), np.zeros(6, int)]
    b = np.r_[np.full(1500, 1), np.zeros(6, int), np.full(6, 2)]
    s = np.r_[(rng.random(1500) < 0.6).astype(float), np.ones(6), np.zeros(6)]
    board = build_leaderboard(["A", "VPT(bc)", "C"], a, b, s, bootstrap=200, elo_orders=0)
    rows = {r["name"]: r for r in board["agents"]}
    assert rows["C"]["provisional"] and not rows["A"]["provisional"] and not rows["VPT(bc)"]["provisional"]
    assert rows["A"]["bt_ci_high"] - rows["A"]["bt_ci_low"] < PROVISIONAL_WIDTH
    assert json.loads(format_leaderboard(board, "json"))["agents"][0]["provisional"] in (True, False)
    csv_rows = {r["name"]: r for r in csv.DictReader(io.StringIO(format_leaderboard(board, "csv")))}
    assert csv_rows["C"]["provisional"] == "true" and csv_rows["A"]["provisional"] == "false"
    table = format_leaderboard(board, "table")
    assert f"Provisional (fewer than {PROVISIONAL_JUDGMENTS} judgments, or a BT interval" in table
    assert table.rstrip().splitlines()[-1] != "" and "wide or wider): C\n" in table


def test_simulator_checks_the_rule():
    cfg = SimConfig(strengths=strengths_between(1700, 1500, 4), judgments=600, scheduler="uniform", bootstrap=100)
    res = run_studies(cfg, 3, seed=1)
    st = stability(res, 30, 10_000.0)  # any interval is narrow enough: only the count decides
    assert st["provisional_share"] == 0.0 and st["stable_agents"] == 9
    assert 0.0 <= st["stable_coverage"] <= 1.0
    assert stability(res, 10_000, 150.0)["provisional_share"] == 1.0
    out = CliRunner().invoke(simulate_cmd, ["--agents", "4", "--judgments", "300", "--studies", "2", "--bootstrap",
                                            "50", "--provisional-width", "400"])
    assert out.exit_code == 0, out.output
    assert "stability rule (provisional below 30 judgments or with an interval >= 400 Elo)" in out.output


def test_simulate_compare_runs_the_schedulers_on_the_same_studies():
    args = ["--agents", "5", "--judgments", "400", "--studies", "4", "--bootstrap", "0"]
    r = CliRunner().invoke(simulate_cmd, [*args, "--compare", "uniform,balanced,active", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)["schedulers"]
    assert list(out) == ["uniform", "balanced", "active"]
    for name in ("balanced", "active"):
        assert "ratio_median" in out[name] and "ratio_p90" in out[name]
        if out[name]["needed_median"] is not None and out["uniform"]["needed_median"]:
            assert abs(out[name]["ratio_median"] - out[name]["needed_median"] / out["uniform"]["needed_median"]) < 1e-9
    # the same studies as one run per scheduler
    single = CliRunner().invoke(simulate_cmd, [*args, "--scheduler", "active", "--json"])
    assert json.loads(single.output)["needed"] == out["active"]["needed"]
    text = CliRunner().invoke(simulate_cmd, [*args, "--compare", "uniform,active"]).output
    assert "scheduler" in text and "ratio median" in text and "active" in text
    bad = CliRunner().invoke(simulate_cmd, [*args, "--compare", "uniform,greedy"])
    assert bad.exit_code == 2 and "unknown scheduler 'greedy'" in bad.output
