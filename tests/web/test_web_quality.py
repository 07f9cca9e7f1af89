"""Issue 6 in the app: the per-study queue, same-seed pairs, left/right counterbalancing, repeats with
sides swapped, gold pairs, the annotators page (figures = evalapp.ratings.agreement), BT in the downloads."""
from __future__ import annotations

import csv
import io
import json
from collections import Counter

import numpy as np
import pytest
from sqlalchemy import select, update

from evalapp.ratings import agreement as ag
from evalapp.arena import cache, serving
from evalapp.store import studies
from evalapp.store.models import Annotator, Assignment, Judgment, Study, Video
from tests.helpers.arena import AGENTS, bearer, signed_in


def serve_and_judge(arena, token, outcome_for, limit=100):
    """Judge until nothing is left (or ``limit``); ``outcome_for(assignment row) -> left|right``. Returns ids."""
    c = arena.app.test_client()
    ids = []
    for _ in range(limit):
        pair = c.get("/api/next", headers=bearer(token)).get_json()
        if pair["assignment"] is None:
            break
        with arena.db.session() as s:
            a = s.get(Assignment, pair["assignment"])
        r = c.post("/api/judgments", json={"assignment": a.id, "outcome": outcome_for(a)}, headers=bearer(token))
        assert r.status_code == 201, r.get_json()
        ids.append(a.id)
    return ids


def assignments(arena, ids=None):
    with arena.db.session() as s:
        q = select(Assignment).order_by(Assignment.id)
        rows = s.scalars(q).all()
        agent = {v.id: v.agent_id for v in s.scalars(select(Video))}
        seed = {v.id: v.seed for v in s.scalars(select(Video))}
    rows = [a for a in rows if ids is None or a.id in ids]
    return rows, agent, seed


def lower_id_wins(a):
    return "left" if a.left_video_id < a.right_video_id else "right"


@pytest.mark.parametrize("scheduler", ["balanced", "active"])
def test_queue_serves_each_pair_once_then_nothing(arena, scheduler):
    arena.set_study(scheduler=scheduler)
    _, token = arena.annotator("a")
    ids = serve_and_judge(arena, token, lower_id_wins)
    rows, agent, _ = assignments(arena)
    pairs = [frozenset((a.left_video_id, a.right_video_id)) for a in rows]
    assert len(ids) == 24 and len(set(pairs)) == 24  # 3 agents x 2 tasks x 2 videos: every pair once
    assert all(agent[a.left_video_id] != agent[a.right_video_id] for a in rows)
    with arena.db.session() as s:
        study_id = s.scalar(select(Study.id).where(Study.name == "default"))
    mem = cache.serving_cache(arena.db).schedulers[study_id]
    # served from the precomputed queue: far fewer scheduler runs than pairs; live ratings saw every judgment
    assert mem.fills < len(ids) and mem.state.live.n == 24
    # a restarted server warms the state from the database (bulk replay) before the first request
    cache.forget(arena.db)
    assert serving.warm_up(arena.db) == ["default"]
    warm = cache.serving_cache(arena.db).schedulers[study_id].state
    assert warm.live.n == 24 and (warm.pair_task == mem.state.pair_task).all()
    assert abs(warm.live.elo - mem.state.live.elo).max() < 1e-9


@pytest.mark.parametrize("scheduler", ["uniform", "balanced"])
def test_same_seed_pairs_are_served_first(arena, scheduler):
    arena.set_study(scheduler=scheduler)
    with arena.db.write() as s:  # each agent's two videos per task were made in worlds 1 and 2
        for vids in arena.videos.values():
            for seed, vid in enumerate(sorted(vids), start=1):
                s.execute(update(Video).where(Video.id == vid).values(seed=seed))
    _, token = arena.annotator("a")
    ids = serve_and_judge(arena, token, lower_id_wins)
    rows, _, seed = assignments(arena)
    same = [seed[a.left_video_id] == seed[a.right_video_id] for a in rows]
    # 3 agent pairs x 2 tasks x 2 seeds = 12 same-seed pairs out of 24: all of them come first
    assert len(ids) == 24 and same == [True] * 12 + [False] * 12


def test_left_right_is_counterbalanced_per_agent_pair(arena):
    tokens = [arena.annotator(f"a{i}")[1] for i in range(5)]
    for t in tokens:
        serve_and_judge(arena, t, lambda a: "left")
    rows, agent, _ = assignments(arena)
    assert len(rows) == 5 * 24
    lefts = Counter((agent[a.left_video_id], agent[a.right_video_id]) for a in rows)
    pairs = {frozenset(k) for k in lefts}
    assert len(pairs) == 3
    for p in pairs:
        x, y = sorted(p)
        assert abs(lefts[(x, y)] - lefts[(y, x)]) <= 1, lefts


def labels_from_db(arena):
    """Independent of the app's code: per repeater, the (original, repeat) answers as 'which video won'."""
    with arena.db.session() as s:
        rows = s.execute(select(Assignment, Judgment, Annotator.name)
                         .join(Judgment, Judgment.assignment_id == Assignment.id)
                         .join(Annotator, Annotator.id == Judgment.annotator_id)).all()
    by_id = {a.id: (a, j) for a, j, _ in rows}

    def won(a, j):
        return None if j.outcome == "tie" else (a.left_video_id if j.outcome == "left" else a.right_video_id)

    out = {}
    for a, j, name in rows:
        if a.repeat_of_id is None:
            continue
        oa, oj = by_id[a.repeat_of_id]
        first = oa.left_video_id

        def lab(w, first=first):
            return 1 if w is None else (2 if w == first else 0)

        r1, r2 = out.setdefault(name, ([], []))
        r1.append(lab(won(oa, oj)))
        r2.append(lab(won(a, j)))
    return out, rows


def test_repeats_come_back_swapped_and_the_annotators_page_shows_agreement(empty_arena, video_pool):
    arena = empty_arena
    arena.add_videos(video_pool, per=4)  # 3 agents x 2 tasks x 4 videos: 96 pairs, room for repeats
    arena.set_study(repeat_fraction=0.3)
    _, t_steady = arena.annotator("steady")  # always prefers the video with the lower id: repeats agree
    _, t_lefty = arena.annotator("lefty")  # always says left: repeats (swapped) disagree
    for _ in range(3):
        serve_and_judge(arena, t_steady, lower_id_wins, limit=15)
        serve_and_judge(arena, t_lefty, lambda a: "left", limit=15)
    rows, _, _ = assignments(arena)
    by_id = {a.id: a for a in rows}
    reps = [a for a in rows if a.repeat_of_id is not None]
    assert len(reps) >= 6
    for a in reps:  # served again with the sides swapped
        o = by_id[a.repeat_of_id]
        assert (a.left_video_id, a.right_video_id) == (o.right_video_id, o.left_video_id)
    assert len({(a.annotator_id, a.repeat_of_id) for a in reps}) == len(reps)  # each repeated once per annotator
    # normal pairs still never repeat for an annotator
    normal = Counter((a.annotator_id, frozenset((a.left_video_id, a.right_video_id))) for a in rows
                     if a.repeat_of_id is None)
    assert max(normal.values()) == 1

    _, admin = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, admin)
    q = {a["name"]: a for a in json.loads(c.get("/admin/annotators.json").data)["annotators"]}
    expected, jrows = labels_from_db(arena)
    assert set(expected) <= {"steady", "lefty"} and expected
    for name, (r1, r2) in expected.items():
        assert q[name]["repeats"] == len(r1)
        assert q[name]["agreement"] == pytest.approx(ag.raw_agreement(r1, r2), abs=1e-12)
        k = ag.cohens_kappa(r1, r2, n_categories=3) if len(set(r1) | set(r2)) > 1 else None
        assert (q[name]["kappa"] is None) if k is None else q[name]["kappa"] == pytest.approx(k, abs=1e-12)
        al = ag.krippendorff_alpha_pairs(r1, r2, 3)
        assert (q[name]["alpha"] is None) if not np.isfinite(al) else q[name]["alpha"] == pytest.approx(al, abs=1e-12)
    # position bias: lefty said left every time
    lefty = [j for a, j, n in jrows if n == "lefty"]
    pb = ag.position_bias([1.0 if j.outcome == "left" else 0.0 for j in lefty])
    assert q["lefty"]["left_share"] == 1.0 and q["lefty"]["position_biased"]
    assert q["lefty"]["left_ci_low"] == pytest.approx(pb["ci_low"], abs=1e-12)
    assert q["lefty"]["decided"] == len(lefty)
    secs = [(j.created_at - a.created_at).total_seconds() for a, j, n in jrows if n == "steady"]
    assert q["steady"]["median_seconds"] == pytest.approx(ag.time_per_judgment(secs)["median"], abs=1e-9)
    # and the page shows the same figures
    html = c.get("/admin/annotators").get_data(as_text=True)
    assert f"{100 * q['lefty']['left_ci_low']:.1f}%" in html and "<strong>biased</strong>" in html
    for name in expected:
        assert f"{100 * q[name]['agreement']:.1f}%" in html
    assert "Krippendorff's α" in html and 'class="alpha"' in html


def test_gold_pairs_served_unmarked_and_accuracy_on_a_planted_case(arena):
    _, admin = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, admin)
    vpt = sorted(arena.videos[("VPT(bc)", "collect_wood")])
    golem = arena.videos[("GROOT", "build_snow_golems")]
    g = arena.videos[("GROOT", "collect_wood")]
    s1 = arena.videos[("STEVE-1", "collect_wood")]
    # the judge always prefers the lower video id; plant 2 right, 2 wrong answers
    planted = [(g[0], s1[0], "a" if g[0] < s1[0] else "b"),   # right
               (g[1], vpt[0], "a" if g[1] < vpt[0] else "b"),  # right
               (s1[1], vpt[1], "b" if s1[1] < vpt[1] else "a"),  # wrong
               (g[0], vpt[1], "tie")]  # wrong: a forced-choice study never answers tie
    for a, b, e in planted:
        r = c.post("/admin/gold", data={"video_a": a, "video_b": b, "expected": e, "csrf_token": c.csrf})
        assert r.status_code == 201, r.get_data(as_text=True)
    # bad input: clear 400s, nothing stored
    for data, msg in (({"video_a": g[0], "video_b": golem[0], "expected": "a"}, "same task"),
                      ({"video_a": 99999, "video_b": g[0], "expected": "a"}, "no video 99999"),
                      ({"video_a": s1[0], "video_b": g[0], "expected": "a"}, "already gold pair"),
                      ({"video_a": "x", "video_b": g[0], "expected": "a"}, "whole number"),
                      ({"video_a": g[0], "video_b": s1[1], "expected": "left"}, "expected must be")):
        r = c.post("/admin/gold", data=dict(data, csrf_token=c.csrf))
        assert r.status_code == 400 and msg in r.get_data(as_text=True), msg
    assert c.post("/admin/gold", data={"video_a": g[0], "video_b": s1[1], "expected": "a"}).status_code == 400  # CSRF
    assert c.post("/admin/studies/default/quality", data={"gold_fraction": "2", "csrf_token": c.csrf}).status_code == 400
    assert c.post("/admin/studies/nope/quality", data={"gold_fraction": "0.5", "csrf_token": c.csrf}).status_code == 404
    studies.ensure_default_study(arena.db)
    r = c.post("/admin/studies/default/quality", data={"gold_fraction": "0.5", "csrf_token": c.csrf})
    assert r.status_code == 302

    _, token = arena.annotator("judge")
    cj = arena.app.test_client()
    served = []
    for _ in range(30):
        pair = cj.get("/api/next", headers=bearer(token)).get_json()
        if pair["assignment"] is None:
            break
        served.append(pair)
        with arena.db.session() as s:
            a = s.get(Assignment, pair["assignment"])
        cj.post("/api/judgments", json={"assignment": a.id, "outcome": lower_id_wins(a)}, headers=bearer(token))
    assert len(served) == 24
    rows, _, _ = assignments(arena)
    gold_pairs = {frozenset((a, b)) for a, b, _ in planted}
    order = [frozenset((a.left_video_id, a.right_video_id)) in gold_pairs for a in rows]
    assert sum(order) == 4 and order.index(True) < 12  # gold among the early pairs at a 50% share
    # the served JSON of a gold pair is shaped exactly like any other
    assert len({tuple(sorted(p)) for p in served}) == 1

    q = {a["name"]: a for a in json.loads(c.get("/admin/annotators.json").data)["annotators"]}["judge"]
    assert (q["gold"], q["gold_correct"], q["gold_accuracy"]) == (4, 2, 0.5)
    lo, hi = ag.binomial_interval(2, 4)
    assert q["gold_ci_low"] == pytest.approx(lo) and q["gold_ci_high"] == pytest.approx(hi)
    html = c.get("/admin/annotators").get_data(as_text=True)
    assert "2/4" in html and "50.0%" in html and "Mark gold pair" in html
    for name in AGENTS:
        assert name in html  # admins see the gold pairs de-blinded


def test_downloads_carry_bt_interval_and_rank_interval(arena):
    _, token = arena.annotator("judge")
    serve_and_judge(arena, token, lower_id_wins)
    _, admin = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, admin)
    fields = ("bt", "bt_ci_low", "bt_ci_high", "rank_low", "rank_high")
    board = json.loads(c.get("/leaderboard.json").data)
    for a in board["agents"]:
        assert all(a[f] is not None for f in fields), a
        assert a["bt_ci_low"] <= a["bt"] <= a["bt_ci_high"] and 1 <= a["rank_low"] <= a["rank_high"] <= 3
    assert isinstance(board["settled"], bool)
    header = next(csv.reader(io.StringIO(c.get("/leaderboard.csv").get_data(as_text=True))))
    assert set(fields) <= set(header)
    md = c.get("/leaderboard.markdown").get_data(as_text=True)
    assert "| BT | BT low | BT high | Rank lo | Rank hi |" in md and "Ranking settled" in md
    assert "BT low" in c.get("/leaderboard.latex").get_data(as_text=True)
    html = c.get("/leaderboard").get_data(as_text=True)
    assert "BT [95% CI]" in html and 'id="settled"' in html
    for href in ('href="/admin"', 'href="/leaderboard"', 'href="/admin/annotators"', 'href="/admin/jobs"'):
        assert href in html
