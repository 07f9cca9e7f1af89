"""Fixtures for the GROOT tests: tiny configs (seconds on 2 cores), the bundled checkpoint, one torch thread (the
machine is shared)."""
from __future__ import annotations

import pytest
import torch

from groot.config import GrootConfig

torch.set_num_threads(1)


@pytest.fixture
def tiny_config() -> GrootConfig:
    # 32x32 frames, 2x2 feature cells, d = 32; memory 20 < the 300-step tests so the window clipping is exercised
    return GrootConfig(image_size=32, backbone="impala", cnn_widths=(8, 16, 16), cnn_stem=4, d_model=32, n_heads=4,
                       mlp_ratio=2, n_pool_layers=2, n_encoder_layers=1, n_slots=1, max_video_len=64,
                       n_decoder_layers=2, memory=20, chunk=32, temperature=1.0, action_embed_dim=8)


@pytest.fixture
def tiny_model(tiny_config):
    from groot.model import Groot

    torch.manual_seed(0)
    return Groot(tiny_config).eval()


def _open_gates(model, value: float = 0.8) -> None:
    """Make the cross-attention matter (the gates start at exactly 0) and give the relative bias some shape."""
    with torch.no_grad():
        for layer in model.decoder.xattn:
            layer.attn_gate.fill_(value)
            layer.ffw_gate.fill_(-value / 2)
        for layer in model.decoder.xl:
            layer.rel_bias.normal_(0, 0.5)
        # trained-like weights: at init the heads are near-uniform (as VPT's) and the goal path is faint
        model.heads.button.weight.normal_(0, 0.5)
        model.heads.camera.weight.normal_(0, 0.5)
        for layer in model.decoder.xattn:
            layer.xattn.proj.weight.normal_(0, 0.3)
            layer.xattn.kv.weight.normal_(0, 0.3)
        model.posterior.mu.weight.normal_(0, 0.3)


@pytest.fixture
def open_gates():
    return _open_gates


def _training_loss(model, frames, prev_button, prev_camera, first, button, camera, mask=None, *, bc_weight=1.0,
                   kl_weight=0.01, **options):
    """(outputs, loss) of groot.losses.segment_loss on one batch, weighed as training weighs it."""
    from groot.losses import segment_loss

    batch = {"frames": frames, "prev_button": prev_button, "prev_camera": prev_camera, "first": first,
             "button": button, "camera": camera, "mask": torch.ones_like(first) if mask is None else mask}
    terms = segment_loss(model, batch, **options)
    return terms.out, terms.total(bc_weight, kl_weight)


@pytest.fixture
def training_loss():
    return _training_loss


TINY_OVERRIDES = dict(image_size=32, cnn_widths=(8, 16, 16), cnn_stem=4, d_model=32, n_heads=4, mlp_ratio=2,
                      n_pool_layers=1, n_encoder_layers=1, max_video_len=64, n_decoder_layers=2, memory=20, chunk=24,
                      action_embed_dim=8)


@pytest.fixture
def tiny_overrides() -> dict:
    return dict(TINY_OVERRIDES)


@pytest.fixture(scope="session")
def synthetic_data(tmp_path_factory):
    from groot.data import make_synthetic_episodes

    return make_synthetic_episodes(tmp_path_factory.mktemp("groot") / "episodes", n_episodes=3, length=48, size=32)


@pytest.fixture
def tasked_data(synthetic_data, tmp_path):
    """A copy of the synthetic episodes whose meta.json names a task (their skill), as `evalapp dataset` writes it."""
    import json
    import shutil

    data = tmp_path / "eps"
    shutil.copytree(synthetic_data, data)
    for ep in sorted(data.iterdir()):
        meta = json.loads((ep / "meta.json").read_text())
        (ep / "meta.json").write_text(json.dumps({"task": f"skill{meta['skill']}"}))
    return data


@pytest.fixture(scope="session")
def trained_ckpt(synthetic_data, tmp_path_factory):
    """A tiny model trained until it has overfit the synthetic episodes (shared by the train/agent tests)."""
    from groot.train import TrainArgs, train

    torch.set_num_threads(1)
    out = tmp_path_factory.mktemp("ckpt") / "tiny.pt"
    summary = train(TrainArgs(data=str(synthetic_data), out=str(out), steps=120, batch_size=4, lr=3e-3, warmup=10,
                              log_every=1000, config_overrides=TINY_OVERRIDES), log=lambda s: None)
    return out, summary


@pytest.fixture(scope="module")
def bundled_path():
    from evalapp.agents.registry import bundled_groot_checkpoint

    path = bundled_groot_checkpoint()
    assert path.is_file(), f"the bundled checkpoint is missing: {path} (see groot/weights/README.md)"
    return path
