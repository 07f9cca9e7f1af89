"""A frozen backbone's cached embeddings (groot/features.py): the same loss as the pixels give, a backbone that does
not move, files keyed by the backbone, a resumable cache, and a training run that resumes."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from groot.checkpoint import read_checkpoint
from groot.data import EpisodeDataset
from groot.features import FROZEN, backbone_key, cache_features, features_file
from groot.losses import segment_loss
from groot.train import TrainArgs, train


def _batch(ds: EpisodeDataset, idx, conditioning: str) -> dict:
    b = {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in ds.batch(idx).items()}
    if conditioning == "last_frames":
        g = ds.goal_batch(idx, np.random.default_rng(3), 8)
        b.update({k: torch.from_numpy(v) for k, v in g.items()})
    return b


@pytest.mark.parametrize("conditioning", ["video", "none", "last_frames"])
def test_cached_embeddings_give_the_loss_the_pixels_give(trained_ckpt, synthetic_data, tmp_path, conditioning):
    from groot.checkpoint import load_checkpoint

    model, _ = load_checkpoint(trained_ckpt[0])
    if conditioning != "video":
        from groot.model import Groot

        twin = Groot(model.config.replace(conditioning=conditioning))
        twin.load_state_dict({k: v for k, v in model.state_dict().items() if k in twin.state_dict()}, strict=False)
        model = twin
    model.eval()
    import shutil

    data = tmp_path / "eps"
    shutil.copytree(synthetic_data, data)
    pixels = EpisodeDataset(data, model.config.image_size, model.config.chunk)
    key = cache_features(model, [ep.path for ep in pixels.episodes], lambda i: pixels.episodes[i].frames())
    cached = pixels.with_features(key)
    idx = [0, 1, 2]
    with torch.no_grad():
        a = segment_loss(model, _batch(pixels, idx, conditioning), torch.Generator().manual_seed(0))
        b = segment_loss(model, _batch(cached, idx, conditioning), torch.Generator().manual_seed(0))
    assert "x" in cached.batch(idx) and "frames" not in cached.batch(idx)
    assert torch.allclose(a.bc, b.bc, rtol=2e-3), (a.bc, b.bc)  # float16 embeddings: a rounding apart
    assert a.bc.item() != 0.0


def test_the_cache_is_keyed_by_the_backbone_and_resumes(tiny_model, synthetic_data, tmp_path):
    import shutil

    data = tmp_path / "eps"
    shutil.copytree(synthetic_data, data)
    ds = EpisodeDataset(data, 32, 24)
    folders = [ep.path for ep in ds.episodes]
    key = cache_features(tiny_model, folders, lambda i: ds.episodes[i].frames())
    x = np.load(features_file(folders[0], key))
    assert x.dtype == np.float16 and x.shape == (len(ds.episodes[0].buttons), tiny_model.config.d_model)
    stamp = features_file(folders[0], key).stat().st_mtime_ns
    features_file(folders[1], key).unlink()
    logs: list[str] = []
    assert cache_features(tiny_model, folders, lambda i: ds.episodes[i].frames(), logs.append) == key
    assert features_file(folders[0], key).stat().st_mtime_ns == stamp  # kept, not remade
    assert features_file(folders[1], key).is_file() and "1 of 3" in logs[0]
    with torch.no_grad():
        tiny_model.pool.sp.add_(1.0)  # another backbone: another key, other files
    assert backbone_key(tiny_model) != key


def test_training_with_a_frozen_backbone_learns_keeps_it_and_resumes(trained_ckpt, synthetic_data, tmp_path,
                                                                      tiny_overrides):
    import shutil

    data = tmp_path / "eps"
    shutil.copytree(synthetic_data, data)
    out = tmp_path / "frozen.pt"
    common = dict(data=str(data), out=str(out), batch_size=4, lr=3e-3, warmup=5, log_every=1000, save_every=10,
                  config_overrides=tiny_overrides, frozen_backbone=str(trained_ckpt[0]))
    first = train(TrainArgs(steps=40, **common), log=lambda s: None)
    source = read_checkpoint(trained_ckpt[0])["model"]
    saved = read_checkpoint(out)["model"]
    frozen = [k for k in saved if k.startswith(FROZEN)]
    assert frozen and all(torch.equal(saved[k], source[k]) for k in frozen)  # BatchNorm statistics included
    hist = first["history"]
    assert sum(h["bc"] for h in hist[-5:]) / 5 < 0.5 * hist[0]["bc"]  # the rest learns on the cached embeddings
    logs: list[str] = []
    more = train(TrainArgs(steps=45, resume=True, **common), log=logs.append)
    assert any("resuming" in line for line in logs) and more["step"] == 45
    assert more["history"][0]["bc"] < 0.6 * hist[0]["bc"]


def test_a_backbone_of_another_shape_is_refused(trained_ckpt, synthetic_data, tmp_path, tiny_overrides):
    wide = {**tiny_overrides, "cnn_widths": (8, 16, 32)}
    with pytest.raises(ValueError, match="backbone does not fit"):
        train(TrainArgs(data=str(synthetic_data), out=str(tmp_path / "x.pt"), steps=1, batch_size=2,
                        config_overrides=wide, frozen_backbone=str(trained_ckpt[0])), log=lambda s: None)
