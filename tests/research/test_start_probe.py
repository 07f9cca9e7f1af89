"""The start probe: a linear probe on first observations tells tasks apart where their starts differ, and cannot
where a group shares its start."""
from __future__ import annotations

import json

import numpy as np
from click.testing import CliRunner

from evalapp.research.start_probe import features, probe_accuracy, start_probe


def test_the_probe_separates_separable_classes_and_not_identical_ones():
    rng = np.random.default_rng(0)
    y = np.repeat(np.arange(4), 25)
    x = rng.normal(size=(100, 30))
    assert 0.1 <= probe_accuracy(x, y) <= 0.4             # labels unrelated to the features: about 1/4
    x[np.arange(100), y] += 5.0                           # feature k stands out in class k
    assert probe_accuracy(x, y) >= 0.95


def test_features_read_the_frame_the_inventory_and_the_main_hand():
    hand = {"type": "air", "damage": 0, "maxDamage": 0}
    obs = [{"pov": np.zeros((128, 128, 3), np.uint8), "inventory": {"dirt": 3}, "equipped_items": {"mainhand": hand}},
           {"pov": np.full((128, 128, 3), 255, np.uint8), "inventory": {"bow": 1},
            "equipped_items": {"mainhand": {**hand, "type": "bow"}}}]
    f = features(obs)
    assert f.shape == (2, 16 * 16 * 3 + 2 + 2)
    assert f[0, :768].max() == 0 and f[1, :768].min() == 1
    assert list(f[0, 768:]) == [0.0, np.log1p(3), 1.0, 0.0] and list(f[1, 768:]) == [np.log1p(1), 0.0, 0.0, 1.0]


def test_from_the_group_start_the_probe_is_at_chance_and_from_the_tasks_own_starts_it_is_not():
    group = start_probe(["craft"], episodes=10, base_seed=5, start="group")["craft"]
    own = start_probe(["craft"], episodes=10, base_seed=5, start="task")["craft"]
    assert group["chance"] == 0.2 and group["episodes"] == 10
    assert group["margin"] <= 0.1, group
    assert own["accuracy"] >= 0.9, own


def test_the_command_prints_and_writes_the_probe(tmp_path):
    from evalapp.cli import main

    res = CliRunner().invoke(main, ["evaluate-agents", "--start-probe", "--tasks", "group:build,use_bow", "--episodes",
                                    "2", "--out", str(tmp_path)], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    saved = json.loads((tmp_path / "start_probe.json").read_text())
    assert set(saved) == {"group", "task"} and list(saved["group"]) == ["build", "tool"]
    assert saved["group"]["tool"]["episodes"] == 2 and len(saved["task"]["build"]["tasks"]) == 5
    assert "build" in res.output and "chance 0.200" in res.output
    bad = CliRunner().invoke(main, ["evaluate-agents", "--start-probe", "--tasks", "use_bwo"])
    assert bad.exit_code != 0 and "use_bow" in bad.output and "Traceback" not in bad.output
