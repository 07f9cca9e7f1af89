"""A trimmed pair is compared at the levels its served frames show: ``lengths.level_at`` takes the final level less
the levels gained at the steps cut off, from the per-step rewards a rollout stores (the rubric levels gained)."""
from __future__ import annotations

from evalapp.arena.lengths import level_at
from evalapp.store.models import Video, VideoActions
from tests.helpers.rollout import SIZE, evalapp


def test_level_at_on_hand_checked_cases():
    rewards = [[3, 1.0], [10, 1.0], [25, 2.0]]  # level 4 after step 25
    assert level_at(4, 40, None, "rollout", False, rewards) == 4  # not cut
    assert level_at(4, 40, 40, "rollout", False, rewards) == 4  # cut at its own length
    assert level_at(4, 40, 26, "rollout", False, rewards) == 4  # frame 25 (the 26th) shows step 25's result
    assert level_at(4, 40, 25, "rollout", False, rewards) == 2
    assert level_at(4, 40, 11, "play", False, rewards) == 2
    assert level_at(4, 40, 10, "rollout", False, rewards) == 1
    assert level_at(4, 40, 3, "rollout", False, rewards) == 0
    assert level_at(4, 41, 26, "rollout", True, rewards) == 2  # a reset frame first: 26 frames show steps 0..24
    assert level_at(4, 41, 27, "rollout", True, rewards) == 4
    # unknown where the rewards are not levels or were not kept; no level stays no level
    assert level_at(4, 40, 10, "minestudio-v2", False, rewards) is None
    assert level_at(4, 40, 10, "rollout", False, None) is None
    assert level_at(None, 40, 10, "rollout", False, rewards) is None


def _video(db):
    with db.session() as s:
        v = s.query(Video).one()
        a = s.get(VideoActions, v.id)
        return v.frames, v.level, a.source, a.reset_frame, a.rewards


def test_a_long_rollout_cut_shows_the_level_of_the_short_one(make_instance, tmp_path):
    """The same expert, world and episode for 30 and for 150 steps: the 150-step video cut at 30 frames is at the
    30-step video's level (the world and the expert are deterministic), below its own final level."""
    found = {}
    for steps in (30, 150):
        inst = make_instance(tmp_path / str(steps))
        r = evalapp(inst.folder, "rollout", "--agents", "scripted", "--tasks", "collect_dirt", "--episodes", "1",
                    "--steps", str(steps), "--size", SIZE, "--seed", "7", "--quiet")
        assert r.exit_code == 0, r.output
        found[steps] = _video(inst.db)
        inst.db.dispose()
    short, long = found[30], found[150]
    assert long[1] > short[1], (short, long)  # the expert gains levels after step 30: the cut matters
    assert level_at(long[1], long[0], short[0], *long[2:]) == short[1]
