"""Long rollout checks (``pytest -m slow tests/rollout``): the demo set of `evalapp up`, and reference videos made
by the scripted expert in another biome."""
from __future__ import annotations

import pytest

from tests.helpers.rollout import evalapp, rollout_rows

pytestmark = pytest.mark.slow


def test_up_makes_real_demo_rollouts(tmp_path):
    from evalapp.rollout.demo import DEMO_AGENTS, DEMO_EPISODES, DEMO_STEPS, DEMO_TASKS
    from evalapp.store.db import Database

    folder = tmp_path / "instance"
    r = evalapp(folder, "up", "--no-serve")
    assert r.exit_code == 0, r.output
    n = len(DEMO_AGENTS) * len(DEMO_TASKS) * DEMO_EPISODES
    assert f"made {n} videos" in r.output and "/login/" in r.output
    assert "reference video collect_wood" in r.output and f"[{n}/{n}]" in r.output  # progress while it films
    db = Database(f"sqlite:///{folder / 'evalapp.db'}")
    rows = rollout_rows(db)
    assert len(rows) == len(DEMO_AGENTS) * len(DEMO_TASKS) * DEMO_EPISODES
    assert all(v["frames"] == DEMO_STEPS and v["level"] is not None for v in rows)
    assert {v["agent"] for v in rows} == set(DEMO_AGENTS)
    assert sum(v["level"] for v in rows if v["agent"] == "scripted") > 0  # the expert does the task
    from evalapp.rollout.programmatic import programmatic_report

    anchor = programmatic_report(db)["leaderboard"]["anchor"]  # the first leaderboard: the paper's anchor, no note
    assert anchor["agent"] == "VPT(bc)" and anchor["note"] is None
    r = evalapp(folder, "up", "--no-serve")
    assert "making demo" not in r.output
    db.dispose()


def test_reference_made_by_the_expert_in_another_biome(tmp_path):
    from evalapp.rollout.references import FRAMES, References
    from evalapp.rollout.video import read_frames

    refs = References(tmp_path / "refs", size=(320, 180))
    entry = refs.make("collect_wood")
    assert entry["origin"] == "generated" and entry["biome"] == "forest" and entry["level"] > 0
    assert read_frames(refs.path("collect_wood")).shape == (FRAMES, 180, 320, 3)
    bias = refs.make("bias")
    assert bias["frames"] == FRAMES
    assert {r["key"] for r in refs.list()} == {"collect_wood", "bias"}
