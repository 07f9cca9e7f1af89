"""The SkillForge registry: 30 tasks in 6 groups of 5, and bad task files named precisely."""
from __future__ import annotations

import dataclasses
import json

import pytest

from evalapp.tasks import GROUPS, REGISTRY_FILE, TaskFileError, UnknownTaskError, get_task, load_task_file, load_tasks


def test_thirty_tasks_six_groups_of_five():
    tasks = load_tasks()
    assert len(tasks) == 30
    by_group = {g: [t for t in tasks.values() if t.group == g] for g in GROUPS}
    assert {g: len(ts) for g, ts in by_group.items()} == {g: 5 for g in GROUPS}
    snow = tasks["build_snow_golems"]
    assert snow.group == "build" and snow.title and snow.description
    assert len(snow.rubric) >= 2 and all(level for level in snow.rubric)
    assert {"collect_wood", "dig_three_down_and_fill_one_up", "sleep_on_the_bed"} <= set(tasks)
    with pytest.raises(dataclasses.FrozenInstanceError):
        snow.group = "collect"  # frozen: the registry cannot be changed by accident


def test_unknown_id_did_you_mean():
    with pytest.raises(UnknownTaskError) as e:
        get_task("colect_wood")
    assert "collect_wood" in e.value.suggestions
    assert "did you mean" in str(e.value).lower() and "'collect_wood'" in str(e.value)
    with pytest.raises(UnknownTaskError) as e:
        get_task("zzzzzz")
    assert e.value.suggestions == [] and "did you mean" not in str(e.value).lower()


def _write(tmp_path, tasks, name="mine.json"):
    p = tmp_path / name
    p.write_text(json.dumps({"tasks": tasks}))
    return p


GOOD = {"id": "collect_sand", "group": "collect", "title": "Collect sand", "description": "Collect sand on a beach.",
        "rubric": ["Walk around.", "Find the beach.", "Break sand."]}


@pytest.mark.parametrize("change, field, words", [
    ({"group": "colect"}, "group", "did you mean 'collect'"),
    ({"rubric": ["only one"]}, "rubric", "at least 2"),
    ({"rubric": ["ok", ""]}, "rubric", "level 1"),
    ({"title": ""}, "title", "non-empty"),
    ({"description": 3}, "description", "non-empty string"),
    ({"rubrik": ["a", "b"]}, "rubrik", "did you mean 'rubric'"),
])
def test_bad_task_names_file_task_and_field(tmp_path, change, field, words):
    p = _write(tmp_path, [dict(GOOD, **change)])
    with pytest.raises(TaskFileError) as e:
        load_tasks([p])
    msg = str(e.value)
    assert str(p) in msg and "'collect_sand'" in msg and f"field '{field}'" in msg and words in msg
    assert (e.value.file, e.value.task, e.value.field) == (str(p), "collect_sand", field)


def test_missing_field_and_bad_id(tmp_path):
    bad = dict(GOOD)
    del bad["rubric"]
    with pytest.raises(TaskFileError, match=r"task 'collect_sand': field 'rubric': is missing"):
        load_tasks([_write(tmp_path, [bad])])
    with pytest.raises(TaskFileError, match=r"task '#1': field 'id'"):
        load_tasks([_write(tmp_path, [GOOD, dict(GOOD, id="Bad Id!")])])


def test_duplicates_and_clashes_with_skillforge(tmp_path):
    with pytest.raises(TaskFileError, match="appears twice"):
        load_tasks([_write(tmp_path, [GOOD, GOOD])])
    with pytest.raises(TaskFileError, match=r"'collect_wood'.*already defined in .*skillforge.json"):
        load_tasks([_write(tmp_path, [dict(GOOD, id="collect_wood")])])


def test_not_json_and_missing_file(tmp_path):
    p = tmp_path / "broken.json"
    p.write_text('{"tasks": [')
    with pytest.raises(TaskFileError, match=r"broken.json: is not valid JSON.*line 1"):
        load_tasks([p])
    with pytest.raises(TaskFileError, match="nope.json: no such file"):
        load_tasks([tmp_path / "nope.json"])


def test_extra_tasks_load_after_skillforge(tmp_path):
    tasks = load_tasks([_write(tmp_path, [GOOD])])
    assert len(tasks) == 31 and list(tasks)[-1] == "collect_sand"
    assert tasks["collect_sand"].source == "mine.json" and tasks["collect_wood"].source == REGISTRY_FILE.name
    assert load_task_file(REGISTRY_FILE)[0].id == "collect_dirt"
