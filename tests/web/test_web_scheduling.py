"""Pair choice: the paper's uniform rule, its exhaustive fallback, and the scheduler plug-in point."""
from __future__ import annotations

import random

import pytest

from evalapp.arena import adaptive, pairs, schedulers
from tests.helpers.arena import bearer


def ctx(videos, seen=(), seed=0):
    return pairs.PairContext(1, 1, videos, {frozenset(p) for p in seen}, random.Random(seed))


def test_uniform_picks_two_agents_of_one_task_and_randomises_sides():
    videos = {"t1": {1: (10, 11), 2: (20,)}, "t2": {1: (12,), 3: (30,)}}
    lefts, tasks = set(), set()
    for seed in range(40):
        ch = pairs.uniform_scheduler(ctx(videos, seed=seed))
        by_task = videos[ch.task_id]
        owner = {v: a for a, vs in by_task.items() for v in vs}
        assert owner[ch.left_video_id] != owner[ch.right_video_id]
        lefts.add(owner[ch.left_video_id])
        tasks.add(ch.task_id)
    assert tasks == {"t1", "t2"} and lefts == {1, 2, 3}


def test_uniform_finds_the_last_unseen_pair_and_then_none():
    videos = {f"t{i}": {1: (i * 10,), 2: (i * 10 + 1,)} for i in range(30)}
    all_pairs = [(i * 10, i * 10 + 1) for i in range(30)]
    last = ctx(videos, seen=all_pairs[:-1], seed=3)
    ch = pairs.uniform_scheduler(last)
    assert {ch.left_video_id, ch.right_video_id} == set(all_pairs[-1])
    assert pairs.uniform_scheduler(ctx(videos, seen=all_pairs)) is None
    assert pairs.uniform_scheduler(ctx({})) is None


def test_a_study_uses_its_registered_scheduler(arena):
    calls = []

    def first_task_only(c):
        calls.append(sorted(c.videos))
        t = sorted(c.videos)[0]
        agents = sorted(c.videos[t])
        return pairs.PairChoice(t, c.videos[t][agents[0]][0], c.videos[t][agents[1]][0])

    schedulers.register_scheduler("test-first", first_task_only)
    try:
        arena.set_study(scheduler="test-first")
        _, token = arena.annotator("a")
        pair = arena.app.test_client().get("/api/next", headers=bearer(token)).get_json()
        assert calls and pair["task"]["id"] == sorted(calls[0])[0]
        # one registry: an unknown name is an error that names the schedulers there are (a study's scheduler is
        # checked when the study is saved, so serving never meets one)
        with pytest.raises(schedulers.UnknownScheduler, match="not a scheduler .*uniform"):
            schedulers.get_scheduler("no-such-rule")
    finally:
        schedulers.SCHEDULERS.pop("test-first", None)


def test_no_videos_no_study(empty_arena):
    _, token = empty_arena.annotator("a")
    c = empty_arena.app.test_client()
    r = c.get("/api/next", headers=bearer(token))
    assert r.status_code == 200 and r.get_json()["assignment"] is None and r.get_json()["message"]
    empty_arena.set_study(active=False)
    r = c.get("/api/next", headers=bearer(token))
    assert r.status_code == 404 and "no study is open" in r.get_json()["message"]


def agent_pairs_judged(arena):
    from collections import Counter
    from sqlalchemy import select
    from evalapp.store.models import Assignment, Judgment, Video
    with arena.db.session() as s:
        rows = s.execute(select(Assignment.left_video_id, Assignment.right_video_id)
                         .join(Judgment, Judgment.assignment_id == Assignment.id)).all()
        agent = {v.id: v.agent_id for v in s.scalars(select(Video))}
    return Counter(frozenset((agent[lv], agent[rv])) for lv, rv in rows)


def test_balanced_study_covers_agent_pairs_evenly_across_annotators(arena):
    arena.set_study(scheduler="balanced")
    c = arena.app.test_client()
    tokens = [arena.annotator(f"a{i}")[1] for i in range(2)]
    for n in range(9):  # two annotators take turns: the state is fed by what either judged
        h = bearer(tokens[n % 2])
        pair = c.get("/api/next", headers=h).get_json()
        assert pair["assignment"] is not None
        assert c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "left"},
                      headers=h).status_code == 201
    counts = agent_pairs_judged(arena)
    assert sorted(counts.values()) == [3, 3, 3], counts  # least-covered pair first, every time
    assert schedulers.get_scheduler("balanced").name == "balanced"


def test_active_study_serves_valid_pairs(arena):
    arena.set_study(scheduler="active")
    _, token = arena.annotator("a")
    c = arena.app.test_client()
    for _ in range(12):
        pair = c.get("/api/next", headers=bearer(token)).get_json()
        assert pair["assignment"] is not None and pair["left"]["url"] != pair["right"]["url"]
        assert c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "right"},
                      headers=bearer(token)).status_code == 201
    assert sum(agent_pairs_judged(arena).values()) == 12 and len(agent_pairs_judged(arena)) == 3


def test_bulk_replay_equals_one_judgment_at_a_time():
    """A cold start (or a burst) feeds the scheduler state in array operations: same state as one by one."""
    import numpy as np
    from evalapp.ratings.scheduling import SchedulerState

    rng = random.Random(0)
    rows = []
    for k in range(1, 2001):
        lv, rv = rng.sample([1, 2, 3, 4], 2)
        rows.append((k, rng.choice(["t1", "t2", "t3"]), lv, rv, rng.choice(["left", "right", "tie"])))
    rows.append((2001, "t1", 1, 99, "left"))  # an agent no longer in the study: skipped by both

    def fresh():
        tasks, agents = ["t1", "t2", "t3"], [1, 2, 3, 4]
        return adaptive.SchedulerMemory(tasks, agents, SchedulerState(np.ones((3, 4), bool)))

    one, bulk, burst = fresh(), fresh(), fresh()
    for r in rows:
        adaptive.RatingsScheduler._record(one, r)
    adaptive.RatingsScheduler._replay(bulk, rows)
    for r in rows[:500]:
        adaptive.RatingsScheduler._record(burst, r)
    adaptive.RatingsScheduler._replay(burst, rows[500:])  # a burst on top of a live state
    for m in (bulk, burst):
        for name in ("pair_task", "pair_left"):
            assert (getattr(one.state, name) == getattr(m.state, name)).all(), name
        a, b = one.state.live, m.state.live
        for name in ("elo", "points", "games", "bt"):
            assert np.allclose(getattr(a, name), getattr(b, name)), name
        assert (a.n, a.left_games, a.left_wins) == (b.n, b.left_games, b.left_wins) and a.n == 2000
