"""The one scheduler registry and the paper's rule, called directly (no study, no HTTP)."""
from __future__ import annotations

import random

import pytest

from evalapp.arena import schedulers
from evalapp.arena.adaptive import RatingsScheduler
from evalapp.arena.pairs import PairChoice, PairContext, uniform_scheduler
from evalapp.errors import NotFound
from evalapp.ratings.defaults import SCHEDULER_NAMES
from evalapp.ratings.scheduling import RULES


def ctx(videos, seen=(), seed=0, same_seed=None):
    return PairContext(1, 1, videos, {frozenset(p) for p in seen}, random.Random(seed), same_seed=same_seed or {})


def test_the_registry_names_every_rating_rule_and_the_cli_shows_the_same_names():
    assert tuple(schedulers.scheduler_names()) == SCHEDULER_NAMES == tuple(sorted(RULES))


def test_adaptive_schedulers_are_built_once_on_first_use():
    first = schedulers.get_scheduler("balanced")
    assert isinstance(first, RatingsScheduler) and first.name == "balanced" and first.choose is RULES["balanced"]
    assert schedulers.get_scheduler("balanced") is first
    assert schedulers.get_scheduler(None) is schedulers.get_scheduler("uniform") is uniform_scheduler


def test_an_unknown_scheduler_is_not_found_with_a_suggestion_and_no_builtin_base():
    with pytest.raises(schedulers.UnknownScheduler) as e:
        schedulers.get_scheduler("activ")
    assert isinstance(e.value, NotFound) and e.value.status == 404 and not isinstance(e.value, ValueError)
    assert str(e.value) == "'activ' is not a scheduler (one of active, balanced, uniform); did you mean 'active'?"


def test_a_registered_scheduler_is_listed_until_removed():
    def first(c):
        return None

    schedulers.register_scheduler("test-only", first)
    try:
        assert "test-only" in schedulers.scheduler_names() and schedulers.get_scheduler("test-only") is first
    finally:
        schedulers.SCHEDULERS.pop("test-only")
    assert "test-only" not in schedulers.scheduler_names()


def test_uniform_takes_a_same_seed_pair_while_one_is_left():
    videos = {"t": {1: (10, 11, 12), 2: (20, 21, 22)}}
    same = {("t", 1, 2): ((11, 21),)}
    for seed in range(20):
        ch = uniform_scheduler(ctx(videos, seed=seed, same_seed=same))
        assert {ch.left_video_id, ch.right_video_id} == {11, 21}
    ch = uniform_scheduler(ctx(videos, seen=[(11, 21)], same_seed=same))
    assert ch is not None and {ch.left_video_id, ch.right_video_id} != {11, 21}


def test_pick_videos_gives_the_agents_order_and_none_once_all_are_seen():
    videos = {"t": {1: (10,), 2: (20, 21)}}
    c = ctx(videos, seen=[(10, 20)])
    assert c.pick_videos("t", 2, 1) == (21, 10)
    assert ctx(videos, seen=[(10, 20), (21, 10)]).pick_videos("t", 1, 2) is None


def test_uniform_draws_the_same_pairs_for_the_same_seed():
    videos = {f"t{i}": {1: (i * 10, i * 10 + 1), 2: (i * 10 + 2,), 3: (i * 10 + 3,)} for i in range(5)}
    runs = [[uniform_scheduler(ctx(videos, seed=s)) for s in range(30)] for _ in range(2)]
    assert runs[0] == runs[1] and all(isinstance(c, PairChoice) for c in runs[0])
    assert len({c.task_id for c in runs[0]}) == 5
