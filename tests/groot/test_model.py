"""The model: causal decoder, recurrent memory == full forward, gates, goal conditioning, backbones."""
from __future__ import annotations

import pytest
import torch

from groot import actions as A
from groot.backbone import EfficientNetB0, build_backbone, feature_grid
from groot.config import get_preset
from groot.model import Groot


def _inputs(cfg, B=2, T=300, seed=0):
    g = torch.Generator().manual_seed(seed)
    x = torch.randn(B, T, cfg.d_model, generator=g)
    pb = torch.randint(0, A.N_BUTTONS, (B, T), generator=g)
    pc = torch.randint(0, A.N_CAMERA, (B, T), generator=g)
    first = torch.zeros(B, T, dtype=torch.bool)
    first[:, 0] = True
    return x, pb, pc, first


def test_heads_have_vpt_sizes(tiny_model):
    cfg = tiny_model.config
    frames = torch.randint(0, 256, (2, 5, 32, 32, 3), dtype=torch.uint8)
    pb = torch.zeros(2, 5, dtype=torch.long)
    goal = tiny_model.encode_video(frames)
    obs = {"frames": frames, "prev_button": pb, "prev_camera": pb + 60, "first": torch.ones(2, 5, dtype=torch.bool)}
    (button_logits, camera_logits), state = tiny_model(obs, goal, tiny_model.initial_state(2))
    assert button_logits.shape == (2, 5, 8641) and camera_logits.shape == (2, 5, 121)
    assert goal.shape == (2, cfg.n_slots, cfg.d_model) and len(state) == cfg.n_decoder_layers


def test_decoder_is_causal(tiny_model, open_gates):
    open_gates(tiny_model)
    cfg = tiny_model.config
    x, pb, pc, first = _inputs(cfg, T=40)
    goal = torch.randn(2, 1, cfg.d_model)
    with torch.no_grad():
        (b0, c0), _ = tiny_model.policy(x, pb, pc, first, goal, tiny_model.initial_state(2))
        for t in (0, 10, 25, 38):
            x2, pb2 = x.clone(), pb.clone()
            x2[:, t + 1] += 3.0 * torch.randn(cfg.d_model)  # change frame t+1 ...
            pb2[:, t + 1] = (pb2[:, t + 1] + 1) % A.N_BUTTONS  # ... and the previous action fed at t+1
            (b1, c1), _ = tiny_model.policy(x2, pb2, pc, first, goal, tiny_model.initial_state(2))
            assert torch.equal(b1[:, : t + 1], b0[:, : t + 1]) and torch.equal(c1[:, : t + 1], c0[:, : t + 1])
            assert not torch.allclose(b1[:, t + 1], b0[:, t + 1])  # ... which does change step t+1


def test_frames_embedding_is_per_frame(tiny_model):
    frames = torch.randint(0, 256, (1, 6, 32, 32, 3), dtype=torch.uint8)
    with torch.no_grad():
        a = tiny_model.embed_frames(frames)
        frames[0, 4] = 255 - frames[0, 4]
        b = tiny_model.embed_frames(frames)
    assert torch.equal(a[0, :4], b[0, :4]) and not torch.allclose(a[0, 4], b[0, 4])


def test_step_by_step_with_memory_equals_full_sequence(tiny_model, open_gates):
    open_gates(tiny_model)
    cfg = tiny_model.config
    assert cfg.memory < 300  # the window must clip
    x, pb, pc, first = _inputs(cfg, T=300)
    first[1, 170] = True  # an episode restart inside the sequence resets that row's memory
    goal = torch.randn(2, 1, cfg.d_model)
    with torch.no_grad():
        (fb, fc), _ = tiny_model.policy(x, pb, pc, first, goal, tiny_model.initial_state(2))
        state, steps_b, steps_c = tiny_model.initial_state(2), [], []
        for t in range(300):
            (b, c), state = tiny_model.policy(x[:, t:t + 1], pb[:, t:t + 1], pc[:, t:t + 1], first[:, t:t + 1],
                                              goal, state)
            steps_b.append(b)
            steps_c.append(c)
        # chunks of uneven length carry the same state too
        state, chunks = tiny_model.initial_state(2), []
        for lo, hi in ((0, 7), (7, 128), (128, 129), (129, 300)):
            (b, _), state = tiny_model.policy(x[:, lo:hi], pb[:, lo:hi], pc[:, lo:hi], first[:, lo:hi], goal, state)
            chunks.append(b)
    assert (torch.cat(steps_b, 1) - fb).abs().max() < 1e-4
    assert (torch.cat(steps_c, 1) - fc).abs().max() < 1e-4
    assert (torch.cat(chunks, 1) - fb).abs().max() < 1e-4
    # the memory really is clipped: a query far from the start cannot see step 0
    x2 = x.clone()
    x2[:, 0] += 3.0 * torch.randn(cfg.d_model)
    with torch.no_grad():
        (fb2, _), _ = tiny_model.policy(x2, pb, pc, first, goal, tiny_model.initial_state(2))
    reach = cfg.n_decoder_layers * cfg.memory  # receptive field of stacked windows
    assert torch.equal(fb2[:, reach + 1:], fb[:, reach + 1:])
    assert not torch.allclose(fb2[:, 1], fb[:, 1])


def test_episode_start_cuts_memory(tiny_model, open_gates):
    open_gates(tiny_model)
    cfg = tiny_model.config
    x, pb, pc, first = _inputs(cfg, B=1, T=30)
    goal = torch.randn(1, 1, cfg.d_model)
    first[0, 12] = True
    with torch.no_grad():
        (full, _), _ = tiny_model.policy(x, pb, pc, first, goal, tiny_model.initial_state(1))
        (fresh, _), _ = tiny_model.policy(x[:, 12:], pb[:, 12:], pc[:, 12:], first[:, 12:], goal,
                                          tiny_model.initial_state(1))
    assert (full[:, 12:] - fresh).abs().max() < 1e-5


def test_zero_gates_are_exactly_unconditioned_and_open_gates_follow_the_goal(tiny_model, open_gates):
    cfg = tiny_model.config
    x, pb, pc, first = _inputs(cfg, B=1, T=20)
    ref_a = torch.zeros(1, 16, 32, 32, 3, dtype=torch.uint8)  # a dark video ...
    ref_b = torch.randint(0, 256, (1, 16, 32, 32, 3), dtype=torch.uint8)  # ... and a noisy one
    goal_a, goal_b = tiny_model.encode_video(ref_a), tiny_model.encode_video(ref_b)
    assert not torch.allclose(goal_a, goal_b)
    goals = lambda: (tiny_model.encode_video(ref_a), tiny_model.encode_video(ref_b))  # noqa: E731

    def probs(goal):
        with torch.no_grad():
            (b, c), _ = tiny_model.policy(x, pb, pc, first, goal, tiny_model.initial_state(1))
        return torch.softmax(b, -1), torch.softmax(c, -1)

    for layer in tiny_model.decoder.xattn:  # freshly built: all gates exactly 0
        assert layer.attn_gate.item() == 0.0 and layer.ffw_gate.item() == 0.0
    none_b, none_c = probs(None)
    a_b, a_c = probs(goal_a)
    b_b, _ = probs(goal_b)
    assert torch.equal(a_b, none_b) and torch.equal(a_c, none_c) and torch.equal(b_b, none_b)

    open_gates(tiny_model, 0.5)
    goal_a, goal_b = goals()
    a_b, _ = probs(goal_a)
    b_b, _ = probs(goal_b)
    none_b, _ = probs(None)
    tv = 0.5 * (a_b - b_b).abs().sum(-1)  # total variation between the two goals' button distributions
    assert tv.min() > 0.005  # two reference videos -> two different policies
    assert (0.5 * (a_b - none_b).abs().sum(-1)).min() > 0.1  # conditioned != unconditioned


def test_encoder_ignores_padding(tiny_model):
    x = torch.randn(1, 12, tiny_model.config.d_model)
    mask = torch.ones(1, 12, dtype=torch.bool)
    mask[0, 8:] = False
    with torch.no_grad():
        mu_masked, _ = tiny_model.encode(x, mask)
        x2 = x.clone()
        x2[0, 8:] = 99.0
        mu_masked2, _ = tiny_model.encode(x2, mask)
        mu_short, _ = tiny_model.encode(x[:, :8])
    assert torch.allclose(mu_masked, mu_masked2, atol=1e-6) and torch.allclose(mu_masked, mu_short, atol=1e-5)


def test_training_loss_has_bc_and_kl(tiny_model, training_loss):
    tiny_model.train()
    frames = torch.randint(0, 256, (2, 10, 32, 32, 3), dtype=torch.uint8)
    pb = torch.zeros(2, 10, dtype=torch.long)
    first = torch.zeros(2, 10, dtype=torch.bool)
    first[:, 0] = True
    button = torch.randint(0, A.N_BUTTONS, (2, 10))
    camera = torch.randint(0, A.N_CAMERA, (2, 10))
    out, loss = training_loss(tiny_model, frames, pb, pb + 60, first, button, camera, kl_weight=0.01)
    assert torch.isfinite(loss) and out["kl"] >= 0
    assert loss.item() == pytest.approx(out["bc"].item() + 0.01 * out["kl"].item(), rel=1e-5)
    loss.backward()
    assert tiny_model.prior.mu.weight.grad is not None  # the prior learns through the KL term
    assert tiny_model.backbone.stem.weight.grad.abs().sum() > 0


def test_efficientnet_b0_shapes():
    net = EfficientNetB0().eval()
    n = sum(p.numel() for p in net.parameters())
    assert 3.9e6 < n < 4.1e6  # B0 without its classifier: about 4.0M parameters
    with torch.no_grad():
        assert net(torch.rand(1, 3, 224, 224)).shape == (1, 1280, 7, 7)
    assert feature_grid(get_preset("paper")) == 7


def test_small_preset_shapes():
    cfg = get_preset("small")
    net = build_backbone(cfg)
    side = feature_grid(cfg)
    with torch.no_grad():
        assert net(torch.rand(1, 3, 128, 128)).shape == (1, net.out_channels, side, side)
    model = Groot(cfg)
    assert model.config.d_model == 256 and model.config.memory == 128 and model.config.image_size == 128
    assert model.num_params() < 15e6  # keeps the bundled checkpoint a few tens of MB


def test_bad_frame_size_is_a_clear_error(tiny_model):
    with pytest.raises(ValueError, match="this model takes 32x32"):
        tiny_model.embed_frames(torch.zeros(1, 1, 64, 64, 3, dtype=torch.uint8))


def test_forward_is_the_recurrent_policy_on_the_frames(tiny_model, open_gates):
    open_gates(tiny_model)
    g = torch.Generator().manual_seed(3)
    frames = torch.randint(0, 256, (2, 8, 32, 32, 3), generator=g, dtype=torch.uint8)
    _, pb, pc, first = _inputs(tiny_model.config, T=8)
    obs = {"frames": frames, "prev_button": pb, "prev_camera": pc, "first": first}
    goal = tiny_model.encode_video(frames)
    with torch.no_grad():
        (b, c), _ = tiny_model(obs, goal, tiny_model.initial_state(2))
        (b2, c2), _ = tiny_model.policy(tiny_model.embed_frames(frames), pb, pc, first, goal,
                                        tiny_model.initial_state(2))
        state, steps = tiny_model.initial_state(2), []
        for t in range(8):  # one step at a time, the state carried: the same logits
            (bt, _), state = tiny_model({k: v[:, t:t + 1] for k, v in obs.items()}, goal, state)
            steps.append(bt)
    assert torch.equal(b, b2) and torch.equal(c, c2)
    assert (torch.cat(steps, 1) - b).abs().max() < 1e-4
