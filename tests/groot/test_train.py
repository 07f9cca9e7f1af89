"""Training: the loss goes down on a tiny data set, checkpoints describe themselves, training resumes."""
from __future__ import annotations

import torch
import pytest

from groot import actions as A
from groot.checkpoint import CheckpointError, export, load_checkpoint, read_checkpoint, save_checkpoint
from groot.train import TrainArgs, lr_at, train


def test_small_model_overfits_a_tiny_data_set(trained_ckpt):
    _, summary = trained_ckpt
    hist = summary["history"]
    first = hist[0]["bc"]
    last = sum(h["bc"] for h in hist[-5:]) / 5
    assert first > 9.0  # about log(8641) + camera term: an untrained, near-uniform policy
    assert last < 0.2 * first, (first, last)  # BC loss down by more than 80 %
    assert all(torch.isfinite(torch.tensor(h["kl"])) and h["kl"] >= 0 for h in hist)


def test_checkpoint_describes_itself(trained_ckpt):
    path, summary = trained_ckpt
    ckpt = read_checkpoint(path)
    assert ckpt["format"] == "groot-checkpoint" and ckpt["action_space"] == A.ACTION_SPACE_VERSION
    assert ckpt["n_buttons"] == 8641 and ckpt["n_camera"] == 121 and ckpt["step"] == 120
    assert ckpt["config"]["d_model"] == 32 and ckpt["train_args"]["kl_weight"] == 0.01
    assert "optimizer" in ckpt
    model, _ = load_checkpoint(path)
    trained = summary["model"]
    for (k, a), (_, b) in zip(model.state_dict().items(), trained.state_dict().items()):
        assert torch.equal(a, b), k


def test_resume_continues_from_the_saved_step(trained_ckpt, synthetic_data, tmp_path):
    path, _ = trained_ckpt
    copy = tmp_path / "resume.pt"
    copy.write_bytes(path.read_bytes())
    logs: list[str] = []
    summary = train(TrainArgs(data=str(synthetic_data), out=str(copy), steps=125, batch_size=4, lr=3e-3, warmup=10,
                              resume=True, log_every=1000), log=logs.append)
    assert any("resuming" in line and "step 120" in line for line in logs)
    assert summary["step"] == 125 and len(summary["history"]) == 5
    assert summary["history"][0]["bc"] < 2.0  # it kept the learned weights
    assert read_checkpoint(copy)["step"] == 125


def test_export_is_small_and_acts_the_same(trained_ckpt, tmp_path):
    path, _ = trained_ckpt
    slim = export(path, tmp_path / "slim.pt", "bfloat16")
    ckpt = read_checkpoint(slim)
    assert "optimizer" not in ckpt and not ckpt["has_prior"] and ckpt["weights_dtype"] == "bfloat16"
    assert slim.stat().st_size < 0.3 * path.stat().st_size
    model, _ = load_checkpoint(slim)
    assert all(p.dtype == torch.float32 for p in model.parameters())
    with pytest.raises(CheckpointError, match="cannot be resumed"):
        train(TrainArgs(data="unused", out=str(slim), resume=True, steps=1), log=lambda s: None)


def test_bad_checkpoints_are_clear_errors(tmp_path, tiny_model):
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        read_checkpoint(tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_text("not a checkpoint")
    with pytest.raises(CheckpointError, match="junk.pt: not a readable"):
        read_checkpoint(junk)
    other = tmp_path / "other.pt"
    torch.save({"hello": 1}, other)
    with pytest.raises(CheckpointError, match="not a GROOT checkpoint"):
        read_checkpoint(other)
    wrong = save_checkpoint(tmp_path / "wrong.pt", tiny_model)
    ckpt = torch.load(wrong, weights_only=True)
    ckpt["action_space"] = "something-else"
    torch.save(ckpt, wrong)
    with pytest.raises(CheckpointError, match="action space"):
        read_checkpoint(wrong)


def test_learning_rate_warms_up_then_decays():
    args = TrainArgs(data="d", out="o", steps=1000, lr=1e-3, warmup=100)
    assert lr_at(0, args) == pytest.approx(1e-5) and lr_at(99, args) == pytest.approx(1e-3)
    assert lr_at(500, args) < 1e-3 and lr_at(999, args) == pytest.approx(1e-4, rel=1e-2)


def test_gradient_accumulation_runs(synthetic_data, tmp_path, tiny_overrides):
    s = train(TrainArgs(data=str(synthetic_data), out=str(tmp_path / "acc.pt"), steps=2, batch_size=2,
                        accumulate=2, config_overrides=tiny_overrides, log_every=1000), log=lambda s: None)
    assert s["step"] == 2 and torch.isfinite(torch.tensor(s["loss"]))
