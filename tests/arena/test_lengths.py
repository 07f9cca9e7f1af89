"""How a study pairs videos of different lengths: the rules (pure) and what serving does with them."""
from __future__ import annotations

import pytest

from evalapp.arena import judgments, lengths, serving, studies
from evalapp.arena.candidates import judged_length

TASKS = ["collect_wood", "build_pillar"]


def test_rules_parse_per_task_with_a_default():
    assert lengths.parse_length_rules("pad,collect_wood=trim", TASKS) == {"*": "pad", "collect_wood": "trim"}
    assert lengths.parse_length_rules({"build_pillar": "EQUAL"}, TASKS) == {"build_pillar": "equal", "*": "pad"}
    assert lengths.parse_length_rules("  ", TASKS) is None
    rules = lengths.parse_length_rules("trim,build_pillar=equal", TASKS)
    assert [lengths.rule_for(rules, t) for t in ("collect_wood", "build_pillar")] == ["trim", "equal"]
    assert lengths.describe_rules(rules) == "trim, build_pillar=equal" and lengths.describe_rules(None) == "pad"


def test_a_bad_rule_or_task_is_refused_with_a_suggestion():
    with pytest.raises(lengths.LengthRuleError, match=r"'trimm' is not a rule .*Did you mean 'trim'\?"):
        lengths.parse_length_rules("trimm", TASKS)
    with pytest.raises(lengths.LengthRuleError, match=r"no task 'collect_woods'\. Did you mean 'collect_wood'\?"):
        lengths.parse_length_rules("collect_woods=pad", TASKS)


def test_served_length_and_the_level_shown_in_a_trimmed_video():
    assert [lengths.served_frames(r, 40, 25) for r in ("pad", "trim", "equal")] == [40, 25, None]
    assert lengths.served_frames("trim", 30, 30) is None
    rewards = [[4, 1.0], [20, 1.0], [35, 1.0]]
    assert lengths.level_at(3, 40, 25, "rollout", False, rewards) == 2  # the level gained at step 35 is cut off
    assert lengths.level_at(3, 40, 21, "rollout", True, rewards) == 1  # frame 20 still shows the world before step 20
    assert lengths.level_at(3, 40, None, "minestudio-v2", False, None) == 3
    assert lengths.level_at(3, 40, 25, "minestudio-v2", False, rewards) is None  # its rewards are not levels


def test_the_judged_length_is_the_one_most_agents_have():
    # frames -> agent -> videos of that length: 20 frames for two agents beats 30 frames for one with more videos
    assert judged_length({20: {1: 1, 2: 1}, 30: {3: 5}}) == 20
    assert judged_length({20: {1: 1}, 30: {2: 1}}) == 30  # a tie: the longer


@pytest.mark.parametrize("rule", ["equal", "trim"])
def test_serving_follows_the_rule(domain, rule):
    groot = [domain.add_video("GROOT", "collect_wood", frames=f) for f in (20, 30)]
    vpt = domain.add_video("VPT(bc)", "collect_wood", frames=20)
    studies.update_study(domain.db, "default", length_rules=rule)
    ann = domain.annotator("a")
    served = []
    while (p := serving.next_assignment(domain.db, ann)) is not None:
        served.append(frozenset(domain.served_videos(p)))
        judgments.submit_judgment(domain.db, ann, p.assignment_id, "left")
    if rule == "equal":  # only the judged length (20 frames) is paired
        assert served == [frozenset((groot[0], vpt))]
    else:
        assert sorted(served, key=sorted) == sorted([frozenset((groot[0], vpt)), frozenset((groot[1], vpt))],
                                                    key=sorted)
