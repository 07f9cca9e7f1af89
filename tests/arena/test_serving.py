"""Pair serving called directly: which pair an annotator gets, re-serving, never the same pair twice, sides."""
from __future__ import annotations

import random
from collections import Counter

from evalapp.arena import judgments, serving, studies


def test_a_pair_is_two_agents_videos_of_one_task_and_is_served_again_until_judged(pool):
    ann = pool.annotator("a")
    first = serving.next_assignment(pool.db, ann, rng=random.Random(1))
    left, right = pool.served_agents(first)
    assert left != right and first.task["id"] in ("collect_wood", "build_snow_golems") and first.done == 0
    assert first.left_token != first.right_token
    again = serving.next_assignment(pool.db, ann, rng=random.Random(2))
    assert again.assignment_id == first.assignment_id and again.left_token == first.left_token
    judgments.submit_judgment(pool.db, ann, first.assignment_id, "left")
    assert serving.next_assignment(pool.db, ann).assignment_id != first.assignment_id


def test_every_pair_once_then_nothing(domain):
    for agent in ("GROOT", "VPT(bc)"):
        for _ in range(2):
            domain.add_video(agent, "collect_wood")
    ann = domain.annotator("a")
    seen = set()
    for _ in range(4):  # 2 x 2 videos: four pairs
        p = serving.next_assignment(domain.db, ann)
        pair = frozenset(domain.served_videos(p))
        assert pair not in seen
        seen.add(pair)
        judgments.submit_judgment(domain.db, ann, p.assignment_id, "right")
    assert serving.next_assignment(domain.db, ann) is None
    assert serving.judging_status(domain.db, ann)["done"] == 4
    assert serving.next_assignment(domain.db, domain.annotator("b")) is not None  # another annotator starts afresh


def test_sides_are_counterbalanced_per_agent_pair(domain):
    for _ in range(6):
        domain.add_video("GROOT", "collect_wood")
        domain.add_video("VPT(bc)", "collect_wood")
    lefts = Counter()
    for n in range(12):
        ann = domain.annotator(f"a{n}")
        p = serving.next_assignment(domain.db, ann, rng=random.Random(n))
        lefts[domain.served_agents(p)[0]] += 1
        assert abs(lefts["GROOT"] - lefts["VPT(bc)"]) <= 1
    assert lefts == {"GROOT": 6, "VPT(bc)": 6}


def test_a_study_serves_only_its_agents_and_tasks(pool):
    studies.update_study(pool.db, "default", agents=["GROOT", "STEVE-1"], tasks=["build_snow_golems"])
    ann = pool.annotator("a")
    for _ in range(4):
        p = serving.next_assignment(pool.db, ann)
        assert set(pool.served_agents(p)) == {"GROOT", "STEVE-1"} and p.task["id"] == "build_snow_golems"
        judgments.submit_judgment(pool.db, ann, p.assignment_id, "left")


def test_videos_of_the_same_world_are_paired_first(domain):
    for seed in (7, 8, 9):
        domain.add_video("GROOT", "collect_wood", seed=seed)
    domain.add_video("VPT(bc)", "collect_wood", seed=8)
    domain.add_video("VPT(bc)", "collect_wood", seed=100)
    ann = domain.annotator("a")
    p = serving.next_assignment(domain.db, ann, rng=random.Random(3))
    pair = set(domain.served_videos(p))
    assert pair == {domain.videos[("GROOT", "collect_wood")][1], domain.videos[("VPT(bc)", "collect_wood")][0]}


def test_an_empty_study_says_why_it_serves_nothing(domain):
    domain.add_video("GROOT", "collect_wood")
    ann = domain.annotator("a")
    assert serving.next_assignment(domain.db, ann) is None
    assert serving.why_nothing(domain.db)  # one agent's videos only: a sentence saying so


def test_the_same_rng_seeds_serve_the_same_pairs(domain):
    domain.add_pool(per=3)
    runs = []
    for name in ("a", "b"):
        ann = domain.annotator(name)
        got = []
        for n in range(5):
            p = serving.next_assignment(domain.db, ann, rng=random.Random(n))
            got.append(frozenset(domain.served_videos(p)))
            judgments.submit_judgment(domain.db, ann, p.assignment_id, "left")
        runs.append(got)
    assert runs[0] == runs[1]  # the pairs (their sides follow the study's counts, which the first run changed)
