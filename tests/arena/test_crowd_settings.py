"""A crowd study's settings as they are checked and shown (pure functions), and through a study."""
from __future__ import annotations

import pytest

from evalapp.arena import studies
from evalapp.arena.crowd_settings import PROLIFIC_PARAMS, CrowdSettingError, check_crowd_fields, min_watch_text
from evalapp.arena.votes import shortfall

NONE = {"public": False, "quota": None}


@pytest.mark.parametrize("raw,seconds,share", [("30", 30.0, None), (12.5, 12.5, None), ("80%", None, 0.8),
                                               ("", None, None), (None, None, None)])
def test_a_watch_rule_is_seconds_or_a_share(raw, seconds, share):
    got = check_crowd_fields(NONE, {"min_watch": raw})
    assert (got["min_watch_s"], got["min_watch_share"]) == (seconds, share)
    assert min_watch_text(seconds, share) == ("" if raw in ("", None) else (f"{seconds:g}s" if seconds else "80%"))


@pytest.mark.parametrize("raw,why", [("0%", "above 0%"), ("101%", "at most 100%"), ("3601", "SECONDS"),
                                     ("soon", "SECONDS")])
def test_a_bad_watch_rule_says_what_is_accepted(raw, why):
    with pytest.raises(CrowdSettingError, match=why):
        check_crowd_fields(NONE, {"min_watch": raw})


def test_participant_params_and_public_needs_a_quota():
    assert check_crowd_fields(NONE, {"participant_params": "pid,,"})["participant_params"] == ["pid", "", ""]
    for bad, why in (([""], "is required"), ("a,a", "must differ"), ("a,b,c,d", "up to 3"), ("a b", "not a query")):
        with pytest.raises(CrowdSettingError, match=why):
            check_crowd_fields(NONE, {"participant_params": bad})
    with pytest.raises(CrowdSettingError, match="a public study needs a quota"):
        check_crowd_fields(NONE, {"public": True})
    assert check_crowd_fields(NONE, {"public": True, "quota": "20"}) == {"public": True, "quota": 20}


def test_a_study_shows_its_crowd_settings_and_refuses_bad_ones_as_a_study_error(domain):
    d = studies.create_study(domain.db, "crowd", public=True, quota=5, min_watch="75%", criteria="Which is better?")
    assert (d["public"], d["quota"], d["min_watch"], d["criteria"]) == (True, 5, "75%", ["Which is better?"])
    assert d["participant_params"] == PROLIFIC_PARAMS
    with pytest.raises(studies.StudyError, match="completion_url must be an http"):
        studies.update_study(domain.db, "crowd", completion_url="ftp://x")


def test_what_a_vote_lacks_of_the_watch_rule():
    assert shortfall(30.0, None, (2.0, 2.0), 27_600, {}) == "2.4 s left"
    assert shortfall(30.0, None, (2.0, 2.0), 30_000, {}) is None
    need = shortfall(None, 0.5, (4.0, 2.0), 60_000, {"left": 2_000, "right": 0})
    assert need is not None and need.startswith("right ") and "left" not in need
    assert shortfall(None, None, (4.0, 2.0), 0, {}) is None
