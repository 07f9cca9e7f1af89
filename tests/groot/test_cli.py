"""The `groot` command: train on episode folders, export, the experiments, clear errors."""
from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from groot.checkpoint import read_checkpoint
from groot.cli import main


def test_train_and_export_on_the_documented_format(synthetic_data, tmp_path, monkeypatch):
    from groot import config

    tiny = config.GrootConfig(image_size=32, cnn_widths=(8, 16, 16), cnn_stem=4, d_model=32, n_heads=4, mlp_ratio=2,
                              n_encoder_layers=1, max_video_len=64, n_decoder_layers=2, memory=20, chunk=24,
                              action_embed_dim=8)
    monkeypatch.setitem(config.PRESETS, "small", tiny)  # the real small preset takes minutes per step here
    out = tmp_path / "c.pt"
    r = CliRunner().invoke(main, ["train", "--data", str(synthetic_data), "--preset", "small", "--out", str(out),
                                  "--steps", "3", "--batch-size", "2", "--threads", "1"])
    assert r.exit_code == 0, r.output
    summary = json.loads(r.output.strip().splitlines()[-1])
    assert summary["step"] == 3 and read_checkpoint(out)["step"] == 3
    r = CliRunner().invoke(main, ["train", "--data", str(synthetic_data), "--out", str(out), "--steps", "5",
                                  "--batch-size", "2", "--resume"])
    assert r.exit_code == 0 and "resuming" in r.output and read_checkpoint(out)["step"] == 5
    slim = tmp_path / "slim.pt"
    r = CliRunner().invoke(main, ["export", str(out), str(slim)])
    assert r.exit_code == 0 and "MB" in r.output and read_checkpoint(slim)["weights_dtype"] == "bfloat16"


def test_errors_name_the_problem(tmp_path):
    r = CliRunner().invoke(main, ["train", "--data", str(tmp_path / "none"), "--out", str(tmp_path / "c.pt")])
    assert r.exit_code != 0 and "not a directory" in r.output and "Traceback" not in r.output
    r = CliRunner().invoke(main, ["train", "--data", str(tmp_path), "--out", "c.pt", "--preset", "smal"])
    assert r.exit_code != 0 and "Did you mean 'small'" in r.output
    (tmp_path / "bad.pt").write_text("x")
    r = CliRunner().invoke(main, ["export", str(tmp_path / "bad.pt"), str(tmp_path / "o.pt")])
    assert r.exit_code != 0 and "bad.pt: not a readable" in r.output


def test_help_has_examples():
    r = CliRunner().invoke(main, ["--help"])
    assert r.exit_code == 0 and "groot train --data" in r.output and "bench" in r.output
    for command in ("train", "export", "bench", "goal-probe", "levers"):
        r = CliRunner().invoke(main, [command, "--help"])
        assert r.exit_code == 0 and f"groot {command}" in r.output, command


def test_levers_prints_a_line_per_setting_and_the_goal_metrics_of_a_checkpoint(trained_ckpt, tasked_data):
    data = tasked_data
    r = CliRunner().invoke(main, ["levers", "--data", str(data), "--steps", "2", "--batch", "2", "--probe-every", "1",
                                  "--settings", "0,1"])
    assert r.exit_code == 0, r.output
    lines = r.stdout.strip().splitlines()
    assert [line.split(":")[0] for line in lines] == ["baseline (gate 0, KL 0.01, mean BC)", "gate_init 1.0"]
    assert "3 segments from 3 episodes; 3 references of 3 tasks" in r.stderr and "g_bc_enc" in r.stderr
    r = CliRunner().invoke(main, ["levers", "--data", str(data), "--checkpoint", str(trained_ckpt[0])])
    assert r.exit_code == 0, r.output
    row = json.loads(r.stdout)
    assert row["n_refs"] == 3 and row["step"] == 120 and set(row["per_task"]) == {"skill0", "skill1", "skill2"}


@pytest.mark.slow  # ~10 s of CPU (600+ agent steps): run with `pytest -m slow tests/groot`
def test_bench_prints_the_figures(monkeypatch):
    from groot import config

    tiny = config.GrootConfig(image_size=32, cnn_widths=(8, 16, 16), cnn_stem=4, d_model=32, n_heads=4, mlp_ratio=2,
                              n_encoder_layers=1, max_video_len=16, n_decoder_layers=1, memory=8, chunk=16,
                              action_embed_dim=8)
    monkeypatch.setitem(config.PRESETS, "small", tiny)  # wiring only: the real figures come from benchmarks/
    r = CliRunner().invoke(main, ["bench", "--json", "--preset", "small", "--threads", "1"])
    assert r.exit_code == 0, r.output
    row = json.loads(r.output.strip().splitlines()[-1])
    assert {"preset", "params", "step_ms_b1", "step_ms_b8", "ratio_600_10"} <= set(row)
    assert row["preset"] == "small" and row["params"] > 0 and row["step_ms_b8"] > 0
