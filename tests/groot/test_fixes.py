"""Issue 13 step 5: device-correct inference, the temperature inside the heads, weight decay chosen by parameter
kind, reference videos filtered as training filters segments, and the posterior-collapse levers (gate init, free
bits, KL warm-up, BC reduction)."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from torch.nn import functional as F

from groot import actions as A
from groot.agent import GrootAgent, gumbel_max, gumbel_noise
from groot.config import GrootConfig
from groot.frames import active_frames, resize_frames
from groot.losses import bc_term
from groot.model import Groot
from groot.checkpoint import load_checkpoint, save_checkpoint
from groot.train import TrainArgs, decay_parameter_names, kl_weight_at, make_optimizer, step_weights


def _video(seed, n=20, h=32, w=32):
    return np.random.default_rng(seed).integers(0, 256, (n, h, w, 3), dtype=np.uint8)


def _segment(cfg, B=2, T=12, seed=0):
    g = torch.Generator().manual_seed(seed)
    frames = torch.randint(0, 256, (B, T, cfg.image_size, cfg.image_size, 3), generator=g, dtype=torch.uint8)
    button = torch.randint(1, A.N_BUTTONS, (B, T), generator=g)
    camera = torch.randint(0, A.N_CAMERA, (B, T), generator=g)
    first = torch.zeros(B, T, dtype=torch.bool)
    first[:, 0] = True
    return frames, button, camera, first


# ------------------------------------------------------------------------------------------- (a) devices
def test_gumbel_noise_lands_on_the_logits_device():
    # "meta" is a second device on any machine: adding a CPU tensor to a meta one raises, as CPU + CUDA does
    logits = torch.zeros(3, 8641, dtype=torch.float32, device="meta")
    gen = torch.Generator().manual_seed(0)
    assert gumbel_noise(logits.shape, gen, logits.device).device.type == "meta"
    assert gumbel_max(logits, gen).device.type == "meta"
    # the same CPU generator draws the same noise whatever the target device
    a = gumbel_noise((4, 5), torch.Generator().manual_seed(3), "cpu")
    b = gumbel_noise((4, 5), torch.Generator().manual_seed(3), torch.device("cpu"))
    assert torch.equal(a, b)


def test_agent_keeps_every_tensor_on_the_model_device(tiny_config):
    torch.manual_seed(0)
    model = Groot(tiny_config).to("meta")  # a device distinct from the CPU the frames and the generator live on
    agent = GrootAgent(model, device="meta", seed=0)
    agent.reset(_video(1), bias_video=_video(2), cond_scale=1.0)
    assert agent.goal.device.type == "meta" and agent.bias_goal.device.type == "meta"
    assert agent.prev_button.device.type == "meta" and agent.first.device.type == "meta"
    assert all(s.k.device.type == "meta" for s in agent.state)
    lb, lc = agent.action_logits({"pov": _video(3, n=1)[0]})
    assert lb.device.type == "meta" and lc.device.type == "meta"
    assert gumbel_max(lb, agent.generator, agent.temperature).device.type == "meta"


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_agent_on_cuda_acts_like_the_agent_on_cpu(tiny_model, open_gates):  # pragma: no cover - GPU machines
    open_gates(tiny_model)
    obs = [{"pov": f} for f in _video(5, n=10)]
    cpu = GrootAgent(tiny_model, device="cpu", seed=1)
    cpu.reset(_video(1))
    a = [cpu.act(o) for o in obs]
    gpu = GrootAgent(tiny_model, device="cuda", seed=1)
    gpu.reset(_video(1))
    b = [gpu.act(o) for o in obs]
    assert len(a) == len(b) and all(set(x) == set(y) for x, y in zip(a, b))


# ------------------------------------------------------------------------------------------- (b) temperature
def test_temperature_divides_the_head_logits_in_training_and_sampling(tiny_config, training_loss):
    torch.manual_seed(0)
    m1 = Groot(tiny_config).eval()
    m2 = Groot(tiny_config.replace(temperature=2.0)).eval()
    m2.load_state_dict(m1.state_dict())
    frames, button, camera, first = _segment(tiny_config)
    with torch.no_grad():
        o1, _ = training_loss(m1, frames, button, camera, first, button, camera)
        o2, l2 = training_loss(m2, frames, button, camera, first, button, camera)
    assert torch.allclose(o2["button_logits"], o1["button_logits"] / 2, atol=1e-6)
    assert torch.allclose(o2["camera_logits"], o1["camera_logits"] / 2, atol=1e-6)
    # the BC loss is the NLL of the tempered distribution
    nll = -F.log_softmax(o1["button_logits"] / 2, -1).gather(-1, button[..., None]).mean()
    assert torch.allclose(o2["bc_button"], nll, atol=1e-5)
    # the agent adds no second division: its sampling distribution is softmax(logits / 2)
    agent = GrootAgent(m2, seed=0)
    assert agent.temperature == 1.0


def test_checkpoints_without_the_new_fields_still_load(tiny_model, tmp_path):
    path = save_checkpoint(tmp_path / "old.pt", tiny_model)
    ckpt = torch.load(path, weights_only=True)
    for k in ("gate_init", "posterior_sigma_init"):  # written before these fields existed
        ckpt["config"].pop(k)
    torch.save(ckpt, path)
    model, _ = load_checkpoint(path)
    assert model.config.gate_init == 0.0 and model.config.temperature == tiny_model.config.temperature
    assert model.config.posterior_sigma_init == 1.0


def test_posterior_sigma_init_sets_the_posterior_noise_and_nothing_else(tiny_config):
    x = torch.randn(4, 16, tiny_config.d_model, generator=torch.Generator().manual_seed(0))
    torch.manual_seed(0)
    wide = Groot(tiny_config).eval()
    torch.manual_seed(0)
    narrow = Groot(tiny_config.replace(posterior_sigma_init=0.05)).eval()
    with torch.no_grad():
        (mu_w, ls_w), (mu_n, ls_n) = wide.encode(x), narrow.encode(x)
        prior_w, prior_n = wide.encode(x, prior=True), narrow.encode(x, prior=True)
    # the head's bias is log(0.05): every sigma is 0.05 times what it is at the default, to float precision
    assert torch.allclose(ls_n - ls_w, torch.full_like(ls_w, math.log(0.05)), atol=1e-5)
    assert 0.01 < ls_n.exp().median().item() < 0.1 < 0.5 < ls_w.exp().median().item()
    assert torch.equal(mu_w, mu_n) and all(torch.equal(a, b) for a, b in zip(prior_w, prior_n))
    with pytest.raises(ValueError, match="posterior_sigma_init"):
        tiny_config.replace(posterior_sigma_init=0.0)


def test_goal_noise_zero_trains_the_decoder_on_the_posterior_mean(tiny_config, training_loss):
    cfg = tiny_config.replace(gate_init=1.0)
    torch.manual_seed(0)
    model = Groot(cfg).train()
    frames, button, camera, first = _segment(cfg)

    def run(seed, noise):
        out, loss = training_loss(model, frames, button, camera, first, button, camera,
                                  generator=torch.Generator().manual_seed(seed), goal_noise=noise)
        return out["bc"].item(), out["kl"].item()

    (bc0a, kl0a), (bc0b, _) = run(1, 0.0), run(2, 0.0)
    (bc1a, kl1a), (bc1b, _) = run(1, 1.0), run(2, 1.0)
    assert bc0a == pytest.approx(bc0b, abs=1e-6) and bc1a != pytest.approx(bc1b, abs=1e-6)  # no noise: no draw matters
    assert kl0a == pytest.approx(kl1a, abs=1e-6)  # the KL is the same whatever the decoder's goal
    with torch.no_grad():  # and the noiseless training goal is the one inference uses
        model.eval()
        out_eval, _ = training_loss(model, frames, button, camera, first, button, camera)
    assert out_eval["bc"].item() == pytest.approx(bc0a, abs=1e-5)


# ------------------------------------------------------------------------------------------- (c) weight decay
def test_weight_decay_goes_to_every_matrix_and_nothing_else(tiny_model):
    names = decay_parameter_names(tiny_model)
    params = dict(tiny_model.named_parameters())
    # the posterior (and prior) matrices, which a "pos" name filter used to exclude
    for n in ("posterior.mu.weight", "posterior.log_sigma.weight", "posterior.blocks.0.attn.q.weight",
              "prior.mu.weight", "decoder.xattn.0.xattn.kv.weight", "heads.button.weight", "pool.proj.weight"):
        assert n in names, n
    for n in ("posterior.pos", "posterior.slots", "pool.pos", "pool.sp", "prev_action.keys",
              "decoder.xattn.0.attn_gate", "decoder.xl.0.rel_bias", "posterior.mu.bias", "posterior.ln_f.weight"):
        assert n in params and n not in names, n
    assert all(params[n].dim() >= 2 for n in names)
    opt = make_optimizer(tiny_model, TrainArgs(data="-", out="-"))
    decayed = {id(p) for g in opt.param_groups if g["weight_decay"] > 0 for p in g["params"]}
    assert decayed == {id(params[n]) for n in names}
    assert sum(len(g["params"]) for g in opt.param_groups) == len(params)


# ------------------------------------------------------------------------------------------- (d) idle frames
def test_reference_video_drops_the_frames_training_drops(tiny_model, open_gates):
    open_gates(tiny_model)
    video = _video(1, n=12)
    idle = np.repeat(video, [1, 3, 1, 1, 4, 1, 1, 1, 2, 1, 1, 1], axis=0)  # the same video with idle pauses
    assert np.array_equal(active_frames(idle), video)
    # with the actions, exactly training's rule: null-action frames go
    acts = [A.null_action() if i % 3 == 0 else {"forward": 1} for i in range(12)]
    assert np.array_equal(active_frames(video, acts), video[[i for i in range(12) if i % 3]])
    agent = GrootAgent(tiny_model, seed=0)
    agent.reset(idle)
    g_idle = agent.goal.clone()
    agent.reset(video)
    assert torch.allclose(g_idle, agent.goal, atol=1e-6)
    clip = torch.from_numpy(resize_frames(idle, tiny_model.config.image_size))[None]
    assert not torch.allclose(tiny_model.encode_video(clip), agent.goal, atol=1e-4)  # raw frames: another goal
    agent.reset(video, reference_actions=acts)
    kept = torch.from_numpy(resize_frames(video[[i for i in range(12) if i % 3]], tiny_model.config.image_size))
    assert torch.allclose(agent.goal, tiny_model.encode_video(kept[None]), atol=1e-6)


def test_a_still_video_keeps_its_frames():
    still = np.repeat(_video(0, n=1), 5, axis=0)
    assert len(active_frames(still)) == 1 and len(active_frames(still[:1])) == 1


# ------------------------------------------------------------------------------------------- levers
def _goal_grad_from_bc(cfg, training_loss):
    torch.manual_seed(0)
    model = Groot(cfg).train()
    frames, button, camera, first = _segment(cfg)
    out, _ = training_loss(model, frames, button, camera, first, button, camera, generator=torch.Generator().manual_seed(0))
    out["bc"].backward()
    return sum(float(p.grad.norm() ** 2) for n, p in model.named_parameters()
               if n.startswith("posterior.") and p.grad is not None) ** 0.5


def test_zero_gates_send_no_bc_gradient_into_the_goal_encoder_and_open_ones_do(tiny_config, training_loss):
    assert _goal_grad_from_bc(tiny_config, training_loss) == 0.0
    assert _goal_grad_from_bc(tiny_config.replace(gate_init=1.0), training_loss) > 1e-4
    model = Groot(tiny_config.replace(gate_init=0.5))
    assert all(x.attn_gate.item() == 0.5 and x.ffw_gate.item() == 0.5 for x in model.decoder.xattn)


def test_free_bits_and_bc_reduction_and_kl_warmup(tiny_config, training_loss):
    torch.manual_seed(0)
    model = Groot(tiny_config).train()
    frames, button, camera, first = _segment(tiny_config, T=10)

    def run(**kw):
        return training_loss(model, frames, button, camera, first, button, camera,
                             generator=torch.Generator().manual_seed(1), **kw)

    out, loss = run(kl_weight=0.5)
    assert torch.allclose(loss, out["bc"] + 0.5 * out["kl"])
    big = out["kl"].item() + 10.0
    out_fb, loss_fb = run(kl_weight=0.5, free_bits=big)  # every slot under the floor: the KL is a constant
    assert torch.allclose(out_fb["kl"], out["kl"]) and torch.allclose(loss_fb, out["bc"] + 0.5 * big)
    out_s, loss_s = run(kl_weight=0.5, bc_reduction="sum")  # 2 segments of 10 valid steps
    assert torch.allclose(loss_s, out["bc"] * 10 + 0.5 * out["kl"], rtol=1e-5)
    with pytest.raises(ValueError, match="bc_reduction"):
        run(bc_reduction="max")
    # "segment": every segment counts the same. Mask the second one to 2 of its 10 steps: "sum" then gives it a
    # fifth of the first one's weight, "segment" the same weight, each at the scale of a full 10-step segment
    mask = torch.ones(2, 10, dtype=torch.bool)
    mask[1, 2:] = False
    out_m, _ = training_loss(model, frames, button, camera, first, button, camera, mask, kl_weight=0.0,
                             generator=torch.Generator().manual_seed(1))
    per = out_m["nll_steps"].sum(1) / mask.sum(1)  # each segment's mean NLL
    assert bc_term(out_m["nll_steps"], mask, "segment").item() == pytest.approx((per.mean() * 10).item(), rel=1e-5)
    assert bc_term(out_m["nll_steps"], mask, "sum").item() == \
        pytest.approx(((per[0] * 10 + per[1] * 2) / 2).item(), rel=1e-5)
    _, loss_seg = training_loss(model, frames, button, camera, first, button, camera, mask, kl_weight=0.0,
                                generator=torch.Generator().manual_seed(1), bc_reduction="segment")
    assert loss_seg.item() == pytest.approx((per.mean() * 10).item(), rel=1e-5)
    args = TrainArgs(data="-", out="-", kl_weight=0.01, kl_warmup=10)
    assert kl_weight_at(0, args) == pytest.approx(0.001) and kl_weight_at(9, args) == kl_weight_at(50, args) == 0.01
    assert kl_weight_at(0, TrainArgs(data="-", out="-")) == 0.01


def test_start_weight_counts_the_episode_start_more_and_leaves_the_reported_bc_alone(tiny_config, training_loss):
    torch.manual_seed(0)
    model = Groot(tiny_config).eval()  # eval: the goal is the posterior mean, the same in every call
    frames, button, camera, first = _segment(tiny_config, T=10)
    start = torch.zeros_like(first)
    start[0, 0] = True  # row 0 begins its episode, row 1 is a later segment of one
    b = {"start": start}
    w = step_weights(b, TrainArgs(data="-", out="-", start_weight=5.0))
    assert w.tolist()[0][:2] == [5.0, 1.0] and w[1].eq(1).all()
    assert step_weights(b, TrainArgs(data="-", out="-")) is None
    with torch.no_grad():
        out, loss = training_loss(model, frames, button, camera, first, button, camera, kl_weight=0.0)
        out_w, loss_w = training_loss(model, frames, button, camera, first, button, camera, kl_weight=0.0,
                                      step_weight=w)
    lp_b = F.log_softmax(out["button_logits"].float(), -1).gather(-1, button[..., None])[..., 0]
    lp_c = F.log_softmax(out["camera_logits"].float(), -1).gather(-1, camera[..., None])[..., 0]
    nll = -(lp_b + lp_c * model.prev_action.camera_on[button].float())  # (B, T) per-step NLL
    assert out_w["bc"].item() == pytest.approx(out["bc"].item(), rel=1e-6)  # the reported BC is unweighted
    assert out["bc_loss"].item() == pytest.approx(nll.mean().item(), rel=1e-5)
    assert loss_w.item() == pytest.approx(((nll * w).sum() / nll.numel()).item(), rel=1e-5)
    assert loss_w.item() == pytest.approx(loss.item() + 4.0 * nll[0, 0].item() / nll.numel(), rel=1e-5)


def test_bad_temperature_is_refused():
    with pytest.raises(ValueError, match="temperature"):
        GrootConfig(temperature=0.0)


def test_lever_probe_runs_and_sees_the_zero_gradient_of_zero_gates(tmp_path):
    import json

    from groot.data import make_synthetic_episodes
    from groot.experiments.levers import SETTINGS, TINY, run_setting

    root = make_synthetic_episodes(tmp_path / "eps", n_episodes=6, length=40, size=32)
    for ep in sorted(root.iterdir()):
        meta = json.loads((ep / "meta.json").read_text())
        (ep / "meta.json").write_text(json.dumps({"task": f"skill{meta['skill']}"}))
    base = TINY.replace(d_model=32, chunk=16, max_video_len=32, cnn_widths=(8, 16, 16))
    names = list(SETTINGS)
    r0 = run_setting(names[0], root, steps=4, batch=2, probe_every=2, base=base)
    r1 = run_setting(names[1], root, steps=4, batch=2, probe_every=2, base=base)
    assert r0["curve"][0]["g_bc_enc"] == 0.0 and r1["curve"][0]["g_bc_enc"] > 0  # gates 0: no BC gradient at all
    assert r0["n_tasks"] == 3 and r0["n_refs"] == 6 and 0 <= r0["nc_acc"] <= 1 and r0["tv"] >= 0
    assert r0["init"]["n_refs"] == 6 and abs(r0["bc_gain"]) < 1e-6  # closed gates: the goal changes nothing
    r7 = run_setting(names[-1], root, steps=2, batch=2, probe_every=1, base=base)  # goal from another episode
    assert r7["curve"][0]["g_bc_enc"] > 0 and r7["n_refs"] == 6


def test_lever_probe_of_a_checkpoint(trained_ckpt, tasked_data):
    from groot.experiments.levers import probe_checkpoint

    r = probe_checkpoint(trained_ckpt[0], tasked_data, n_segments=3)
    assert r["n_refs"] == 3 and r["step"] == 120 and set(r["per_task"]) == {"skill0", "skill1", "skill2"}
    assert 0 < r["sigma_q10"] <= r["sigma_median"] <= r["sigma_q90"] and 0 <= r["sampled_acc"] <= 1


def test_goal_from_another_episode_of_the_task(tmp_path, tiny_overrides):
    import json

    from groot.data import EpisodeDataset, make_synthetic_episodes
    from groot.train import partners, segment_tasks, train

    root = make_synthetic_episodes(tmp_path / "eps", n_episodes=6, length=40, size=32)
    for ep in sorted(root.iterdir()):
        meta = json.loads((ep / "meta.json").read_text())
        (ep / "meta.json").write_text(json.dumps({"task": f"skill{meta['skill']}"} if meta["skill"] else {}))
    ds = EpisodeDataset(root, 32, 16)
    tasks, eps = segment_tasks(ds), [e for e, _ in ds.segments]
    rng = np.random.default_rng(0)
    for i, j in zip(range(len(ds)), partners(range(len(ds)), tasks, eps, rng)):
        if tasks[i] is None:
            assert j == i  # no task: its own segment
        else:
            assert tasks[j] == tasks[i] and eps[j] != eps[i]
    args = TrainArgs(data=str(root), out=str(tmp_path / "t.pt"), steps=3, batch_size=2, warmup=1, goal_source="task",
                     log_every=1000, config_overrides={**tiny_overrides, "chunk": 16, "gate_init": 1.0})
    summary = train(args, log=lambda s: None)
    assert summary["step"] == 3 and np.isfinite(summary["loss"]) and summary["kl"] > 0
    with pytest.raises(ValueError, match="goal_source"):
        train(TrainArgs(data=str(root), out=str(tmp_path / "u.pt"), steps=1, goal_source="other",
                        config_overrides={**tiny_overrides, "chunk": 16}), log=lambda s: None)


def test_posterior_noise_reads_the_posterior_sigma(tiny_config):
    from groot.experiments.levers import posterior_noise

    rng = np.random.default_rng(0)
    side = tiny_config.image_size  # two dark and two bright references: their means lie far apart
    refs = [rng.integers(lo, lo + 30, (8, side, side, 3), dtype=np.uint8) for lo in (0, 0, 225, 225)]
    y = np.array([0, 0, 1, 1])
    out = {}
    for s in (1.0, 0.01):
        torch.manual_seed(0)
        model = Groot(tiny_config.replace(posterior_sigma_init=s)).eval()
        dists = [model.goal_distribution(torch.from_numpy(r)[None]) for r in refs]
        mus = torch.cat([mu[:, 0] for mu, _ in dists])
        cent = torch.stack([mus[y == k].mean(0) for k in (0, 1)])
        out[s] = posterior_noise(mus, torch.cat([ls[:, 0] for _, ls in dists]).exp(), y, cent)
        out[s]["mu_acc"] = float(((torch.cdist(mus, cent).argmin(1)).numpy() == y).mean())
    # the same weights but the bias: every sigma scales by 0.01, so the quantiles do too
    assert out[0.01]["sigma_median"] == pytest.approx(0.01 * out[1.0]["sigma_median"], rel=1e-4)
    # with (almost) no noise a sample is its mean: the accuracy is that of the means themselves
    assert out[0.01]["sampled_acc"] == out[0.01]["mu_acc"]
