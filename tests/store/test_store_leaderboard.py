"""Leaderboard from real judgment rows: Elo by hand, anchor at 1500, TrueSkill = the library, export order."""
from __future__ import annotations

import csv
import io
import json

import pytest
import trueskill
from tests.helpers.rows import add_judgments

from evalapp.arena.exports import ExportError, export_judgments
from evalapp.arena.leaderboards import LeaderboardError, elo_over_time, judgment_rows, leaderboard, leaderboard_arrays

G, S, V = "GROOT", "STEVE-1(visual)", "VPT(bc)"
# (left, right, outcome, task) in judging order; sides vary so that left/right -> a/b mapping is exercised
SEQ = [
    (V, G, "right", "collect_wood"),    # G beats V
    (S, V, "left", "collect_dirt"),     # S beats V
    (G, S, "tie", "build_pillar"),      # tie
    (G, V, "right", "collect_wood"),    # V beats G
    (S, G, "right", "build_pillar"),    # G beats S
    (V, S, "tie", "collect_dirt"),      # tie
]
# Hand computation (K = 8, all start at 1000, E_w = 1 / (1 + 10^((R_l - R_w)/400)), d = K (s - E_w)):
#  1 G>V  E=0.5       d=4.0       G 1004.0      S 1000.0      V 996.0
#  2 S>V  E=0.505756  d=3.95395   G 1004.0      S 1003.95395  V 992.04605
#  3 G=S  E=0.500066  d=-0.00053  G 1003.99947  S 1003.95448  V 992.04605
#  4 V>G  E=0.482804  d=4.137565  G 999.861905  S 1003.95448  V 996.183614
#  5 G>S  E=0.494111  d=4.047115  G 1003.909021 S 999.907365  V 996.183614
#  6 S=V  E=0.505359  d=-0.04287  G 1003.909021 S 999.864496  V 996.226484
# shift so that VPT(bc) = 1500: G 1507.682537, S 1503.638012, V 1500.0
EXPECTED_ELO = {G: 1507.682537, S: 1503.638012, V: 1500.0}


def test_elo_equals_hand_computed_sequence_and_anchor_is_exactly_1500(db):
    add_judgments(db, SEQ)
    board = leaderboard(db, bootstrap=0)
    elo = {r["name"]: r["elo"] for r in board["agents"]}
    for name, value in EXPECTED_ELO.items():
        assert elo[name] == pytest.approx(value, abs=0.01)
    assert elo[V] == 1500.0
    assert board["anchor"]["agent"] == V and board["anchor"]["rating"] == 1500.0 and board["anchor"]["note"] is None
    counts = {r["name"]: (r["games"], r["wins"], r["losses"], r["ties"]) for r in board["agents"]}
    assert counts == {G: (4, 2, 1, 1), S: (4, 1, 1, 2), V: (4, 1, 2, 1)}
    assert [r["name"] for r in board["agents"]] == [G, S, V]  # sorted by Elo
    # Elo after each judgment: the last row is the leaderboard, the anchor is held at 1500 throughout
    names, hist, used = elo_over_time(db)
    assert used == V and hist.shape == (6, 3)
    assert hist[:, names.index(V)] == pytest.approx([1500.0] * 6)
    assert hist[0, names.index(G)] == pytest.approx(1508.0)  # 1004 - 996 + 1500
    assert dict(zip(names, hist[-1])) == pytest.approx(EXPECTED_ELO, abs=1e-4)


def test_judging_order_matters_and_is_respected(db):
    add_judgments(db, SEQ[::-1])  # same judgments, reverse order: online Elo differs
    elo = {r["name"]: r["elo"] for r in leaderboard(db, bootstrap=0)["agents"]}
    assert elo[G] != pytest.approx(EXPECTED_ELO[G], abs=0.01)


def test_trueskill_equals_the_library(db):
    add_judgments(db, SEQ)
    board = leaderboard(db, bootstrap=0)
    env = trueskill.TrueSkill(mu=25.0, sigma=25.0 / 3.0, draw_probability=0.10)
    r = {n: env.create_rating() for n in (G, S, V)}
    for left, right, outcome, _ in SEQ:
        if outcome == "tie":
            r[left], r[right] = env.rate_1vs1(r[left], r[right], drawn=True)
        else:
            w, lo = (left, right) if outcome == "left" else (right, left)
            r[w], r[lo] = env.rate_1vs1(r[w], r[lo])
    for row in board["agents"]:
        assert row["trueskill_mu"] == pytest.approx(r[row["name"]].mu, abs=1e-3)
        assert row["trueskill_sigma"] == pytest.approx(r[row["name"]].sigma, abs=1e-3)


def test_missing_anchor_is_reported(db):
    add_judgments(db, [(G, S, "left", "collect_wood"), (S, G, "left", "collect_wood")])
    board = leaderboard(db, anchor="VPT(bc)", bootstrap=0)
    assert board["anchor"]["agent"] == G and "VPT(bc)" in board["anchor"]["note"]
    assert {r["name"]: r["elo"] for r in board["agents"]}[G] == 1500.0


def test_filters_group_study_and_excluded_annotators(db):
    add_judgments(db, SEQ)
    add_judgments(db, [(V, G, "left", "collect_wood")] * 3, annotator="spammer", excluded=True)
    add_judgments(db, [(V, S, "left", "collect_dirt")], annotator="other", study="pilot")
    assert leaderboard(db, bootstrap=0)["judgments"] == 7  # excluded annotator left out
    assert leaderboard(db, bootstrap=0, include_excluded=True)["judgments"] == 10
    assert leaderboard(db, study="default", bootstrap=0)["judgments"] == 6
    assert leaderboard(db, study="pilot", bootstrap=0)["judgments"] == 1
    build = leaderboard(db, group="build", bootstrap=0)
    assert build["judgments"] == 2 and {r["name"] for r in build["agents"] if r["games"]} == {G, S}
    assert set(leaderboard(db, bootstrap=0)["groups"]) == {"collect", "build"}
    with pytest.raises(LeaderboardError, match="unknown study 'defualt'; did you mean 'default'"):
        leaderboard(db, study="defualt")
    with pytest.raises(LeaderboardError, match="unknown task group 'bild'; did you mean 'build'"):
        leaderboard(db, group="bild")


def test_arrays_map_sides_to_a_b(db):
    add_judgments(db, SEQ)
    arr = leaderboard_arrays(db)
    assert arr.agent_names == [G, S, V]
    assert arr.a.dtype.name == "int64" and arr.score.dtype.name == "float64"
    # judgment 1: left V, right G, right won -> a=G (sorts first), b=V, a won, a was on the right
    assert (arr.a[0], arr.b[0], arr.score[0], bool(arr.left[0])) == (0, 2, 1.0, False)
    assert list(arr.score) == [1.0, 1.0, 0.5, 0.0, 1.0, 0.5]
    assert list(arr.judgment_ids) == sorted(arr.judgment_ids)


def test_export_is_deblinded_and_in_judging_order(db):
    ids = add_judgments(db, SEQ)
    rows = list(csv.DictReader(io.StringIO(export_judgments(db, "csv"))))
    assert [int(r["judgment_id"]) for r in rows] == ids
    assert [(r["agent_left"], r["agent_right"], r["outcome"]) for r in rows] == [(lt, rt, o) for lt, rt, o, _ in SEQ]
    first = rows[0]
    assert first["winner"] == G and first["outcome_ab"] == "a" and first["agent_a"] == G and first["task"] == "collect_wood"
    assert first["task_group"] == "collect" and first["annotator"] == "ann" and first["study"] == "default"
    assert first["video_left_file"].endswith(".mp4") and first["left_watched_ms"] == "1000"
    assert first["served_at"].startswith("2026-01-01T00:00:00") and first["judged_at"].endswith("+00:00")
    lines = export_judgments(db, "jsonl").splitlines()
    recs = [json.loads(x) for x in lines]
    assert [r["judgment_id"] for r in recs] == ids and recs[2]["outcome"] == "tie" and recs[2]["score_a"] == 0.5
    assert judgment_rows(db)[3].winner == V
    with pytest.raises(ExportError):
        export_judgments(db, "xml")
