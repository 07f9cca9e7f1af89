"""`evalapp sim record|sheet|bench` through click's CliRunner, and the two example tasks end to end."""
from __future__ import annotations

import json

import av
import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from evalapp.agents.episodes import play
from evalapp.cli.sim import sim_group
from tests.helpers.sim import EXAMPLE_TASKS


def test_record_writes_a_playable_h264_mp4_and_prints_json(tmp_path):
    out = tmp_path / "wood.mp4"
    r = CliRunner().invoke(sim_group, ["record", "--task", "collect_wood", "--policy", "scripted", "--seed", "0",
                                       "--steps", "80", "--size", "160x90", "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    s = json.loads(r.output)
    assert s == {"task": "collect_wood", "seed": 0, "steps": 80, "level": 2, "max_level": 2, "success": True}
    with av.open(str(out)) as c:
        st = c.streams.video[0]
        assert st.codec_context.name == "h264" and st.average_rate == 20
        frames = [f.to_ndarray(format="rgb24") for f in c.decode(st)]
    assert len(frames) == 81 and frames[0].shape == (90, 160, 3)
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 5   # something happened


def test_an_unknown_task_is_exit_1_with_did_you_mean_as_in_every_command():
    r = CliRunner().invoke(sim_group, ["record", "--task", "collect_woodd"])
    assert r.exit_code == 1 and "unknown task 'collect_woodd'; did you mean 'collect_wood'?" in r.output
    assert "Usage:" not in r.output and "Traceback" not in r.output


@pytest.mark.parametrize("args, needle", [
    (["record", "--task", "collect_wood", "--out", "/nonexistent/dir/x.mp4"], "does not exist"),
    (["record", "--task", "collect_wood", "--out", "x.avi"], "must end in .mp4"),
    (["record", "--task", "collect_wood", "--size", "big"], "not WIDTHxHEIGHT"),
    (["sheet", "--out", "x.jpg"], "must end in .png"),
])
def test_cli_errors_name_the_problem(args, needle):
    r = CliRunner().invoke(sim_group, args)
    assert r.exit_code == 2 and needle in r.output and "Traceback" not in r.output


def test_sheet_draws_one_labelled_tile_per_task(tmp_path):
    out = tmp_path / "sheet.png"
    r = CliRunner().invoke(sim_group, ["sheet", "--out", str(out), "--task", "collect_dirt", "--task", "collect_wood",
                                       "--at-step", "5"])
    assert r.exit_code == 0, r.output
    img = cv2.imread(str(out))
    assert img.shape == (180, 4 * 320, 3)
    assert img[20:, :320].std() > 10 and img[20:, 320:640].std() > 10          # two real frames
    assert img[:, 640:].max() == 0                                            # the rest of the row is empty


def test_bench_reports_both_paths():
    """Both paths are measured and reported; which is faster is a benchmark figure (benchmarks/sim.py prints the
    ratio), not something a test on a shared machine can assert."""
    r = CliRunner().invoke(sim_group, ["bench", "--steps", "20", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    for path in ("640x360", "128x128_fast"):
        assert d[f"steps_per_s_{path}"] > 0 and d[f"cpu_ms_per_step_{path}"] > 0


@pytest.mark.parametrize("task", EXAMPLE_TASKS)
def test_example_experts_reach_the_top_level_and_beat_random(task):
    expert = [play(task, "scripted", seed, 300, (32, 32), until_top=True) for seed in range(4)]
    assert all(e.success and e.level == e.max_level for e in expert), [e.summary() for e in expert]
    rand = [play(task, "random", seed, 200, (32, 32)).level for seed in range(3)]
    assert np.mean(rand) < np.mean([e.level for e in expert])


@pytest.mark.slow
@pytest.mark.parametrize("task", EXAMPLE_TASKS)
def test_example_experts_top_level_in_8_of_10_seeds_within_600_steps(task):
    """The issue's full check for the two example tasks (the other 28 are in test_tasks_*.py):
    .venv/bin/pytest tests/sim -m slow -q"""
    expert = [play(task, "scripted", seed, 600, (32, 32), until_top=True) for seed in range(10)]
    assert sum(e.level == e.max_level for e in expert) >= 8, [e.summary() for e in expert]
    rand = [play(task, "random", seed, 600, (32, 32)).level for seed in range(10)]
    assert np.mean(rand) < np.mean([e.level for e in expert])


def test_sheet_films_a_task_before_its_aftermath():
    """sleep_on_the_bed is done by step ~20; at step 60 the screen has faded in sleep. The tile shows the bed."""
    from evalapp.cli.sim import contact_sheet
    tile = contact_sheet(["sleep_on_the_bed"], seed=0, at_step=60)[18:180, :320].astype(int)
    red = (tile[..., 0] > 150) & (tile[..., 1] < 90) & (tile[..., 2] < 90)
    assert tile.mean() > 60 and red.mean() > 0.02, (tile.mean(), red.mean())
