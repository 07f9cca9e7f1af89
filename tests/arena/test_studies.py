"""Study rules: what a study may be, its errors, and opening and closing one."""
from __future__ import annotations

import pytest

from evalapp.arena import serving, studies
from evalapp.errors import Conflict, InvalidInput, NotFound


def test_a_new_study_has_the_defaults(domain):
    d = studies.create_study(domain.db, "pilot")
    assert (d["name"], d["scheduler"], d["length"], d["active"], d["allow_ties"]) == ("pilot", "uniform", "pad",
                                                                                       True, False)
    assert d["agents"] is None and d["tasks"] is None and d["repeat_fraction"] == 0.0
    assert [s["name"] for s in studies.list_studies(domain.db)] == ["default", "pilot"]


def test_a_second_study_of_one_name_is_a_conflict(domain):
    studies.create_study(domain.db, "pilot")
    with pytest.raises(studies.StudyExists) as e:
        studies.create_study(domain.db, "pilot")
    assert isinstance(e.value, Conflict) and e.value.status == 409


def test_fields_are_checked_against_what_exists(pool):
    db = pool.db
    with pytest.raises(studies.StudyError, match=r"there is no agent called 'GROT'\. Did you mean 'GROOT'\?"):
        studies.create_study(db, "a", agents=["GROT", "VPT(bc)"])
    with pytest.raises(studies.StudyError, match="at least 2 agents"):
        studies.create_study(db, "a", agents="GROOT")
    with pytest.raises(studies.StudyError, match=r"'balanse' is not a scheduler .*Did you mean 'balanced'\?"):
        studies.create_study(db, "a", scheduler="balanse")
    with pytest.raises(studies.StudyError, match="repeat_fraction \\+ gold_fraction must be at most 1, got 1.2"):
        studies.create_study(db, "a", repeat_fraction="0.6", gold_fraction=0.6)
    assert isinstance(studies.StudyError("x"), InvalidInput)


def test_a_task_group_expands_to_its_tasks_once(pool):
    d = studies.create_study(pool.db, "builds", tasks="group:build,build_snow_golems")
    assert "build_snow_golems" in d["tasks"] and len(d["tasks"]) == len(set(d["tasks"])) > 1
    with pytest.raises(studies.StudyError, match="no task group 'bild'.*Did you mean 'build'"):
        studies.create_study(pool.db, "x", tasks="group:bild")


def test_no_study_of_a_name_is_one_not_found_everywhere(pool):
    for call in (lambda: studies.get_study(pool.db, "pilott"), lambda: studies.update_study(pool.db, "pilott")):
        studies.create_study(pool.db, "pilot") if not studies.list_studies(pool.db)[1:] else None
        with pytest.raises(studies.NoStudy, match=r"there is no study called 'pilott'\. Did you mean 'pilot'\?") as e:
            call()
        assert isinstance(e.value, NotFound) and e.value.status == 404
    ann = pool.annotator("a")
    with pytest.raises(studies.NoStudy, match="there is no study called 'nope'"):
        serving.next_assignment(pool.db, ann, study="nope")


def test_a_closed_study_serves_nothing_and_says_so(pool):
    ann = pool.annotator("a")
    studies.create_study(pool.db, "pilot")
    studies.update_study(pool.db, "pilot", active=False)
    with pytest.raises(studies.StudyClosed, match="the study 'pilot' is closed") as e:
        serving.next_assignment(pool.db, ann, study="pilot")
    assert e.value.status == 410 and isinstance(e.value, studies.NoStudy)
    studies.update_study(pool.db, "default", active=False)
    with pytest.raises(studies.NoStudy, match="no study is open for judging"):
        serving.next_assignment(pool.db, ann)
    studies.update_study(pool.db, "pilot", active=True)
    assert serving.next_assignment(pool.db, ann).study == "pilot"
