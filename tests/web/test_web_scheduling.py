"""Pair choice: the paper's uniform rule, its exhaustive fallback, and the scheduler plug-in point."""
from __future__ import annotations

import random

from evalapp.store import judging
from arena_helpers import bearer


def ctx(videos, seen=(), seed=0):
    return judging.PairContext(1, 1, videos, {frozenset(p) for p in seen}, random.Random(seed))


def test_uniform_picks_two_agents_of_one_task_and_randomises_sides():
    videos = {"t1": {1: (10, 11), 2: (20,)}, "t2": {1: (12,), 3: (30,)}}
    lefts, tasks = set(), set()
    for seed in range(40):
        ch = judging.uniform_scheduler(ctx(videos, seed=seed))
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
    ch = judging.uniform_scheduler(last)
    assert {ch.left_video_id, ch.right_video_id} == set(all_pairs[-1])
    assert judging.uniform_scheduler(ctx(videos, seen=all_pairs)) is None
    assert judging.uniform_scheduler(ctx({})) is None


def test_a_study_uses_its_registered_scheduler(arena):
    calls = []

    def first_task_only(c):
        calls.append(sorted(c.videos))
        t = sorted(c.videos)[0]
        agents = sorted(c.videos[t])
        return judging.PairChoice(t, c.videos[t][agents[0]][0], c.videos[t][agents[1]][0])

    judging.register_scheduler("test-first", first_task_only)
    try:
        arena.set_study(scheduler="test-first")
        _, token = arena.annotator("a")
        pair = arena.app.test_client().get("/api/next", headers=bearer(token)).get_json()
        assert calls and pair["task"]["id"] == sorted(calls[0])[0]
        # an unknown name falls back to the paper's rule instead of stopping the study
        assert judging.get_scheduler("no-such-rule") is judging.uniform_scheduler
    finally:
        judging.SCHEDULERS.pop("test-first", None)


def test_no_videos_no_study(empty_arena):
    _, token = empty_arena.annotator("a")
    c = empty_arena.app.test_client()
    r = c.get("/api/next", headers=bearer(token))
    assert r.status_code == 200 and r.get_json()["assignment"] is None and r.get_json()["message"]
    empty_arena.set_study(active=False)
    r = c.get("/api/next", headers=bearer(token))
    assert r.status_code == 404 and "no study is open" in r.get_json()["message"]
