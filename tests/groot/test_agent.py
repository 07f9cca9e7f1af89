"""Inference: reference encoding, condition scale, seeded sampling, batching, save/load, constant memory."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.nn import functional as F

from groot import actions as A
from groot.agent import GrootAgent, combine_logits, gumbel_max
from groot.data import EpisodeDataset
from groot.frames import resize_frames
from groot.checkpoint import load_checkpoint, save_checkpoint


def _video(seed, n=20, h=60, w=80):
    return np.random.default_rng(seed).integers(0, 256, (n, h, w, 3), dtype=np.uint8)


def _obs(seed, n=30, h=60, w=80):
    return [{"pov": f} for f in _video(seed, n, h, w)]


def _run(agent, observations):
    return [agent.act(o) for o in observations]


def _same(a, b):
    return all(x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x) for x, y in zip(a, b))


def test_actions_are_minerl_dicts_and_deterministic_given_a_seed(tiny_model, open_gates):
    open_gates(tiny_model)
    ref, obs = _video(1), _obs(2)
    agent = GrootAgent(tiny_model, seed=7)
    agent.reset(ref)
    run1 = _run(agent, obs)
    assert set(run1[0]) == set(A.MINERL_KEYS) and run1[0]["camera"].shape == (2,)
    agent.reset(ref, seed=7)
    assert _same(run1, _run(agent, obs))
    agent.reset(ref, seed=8)
    assert not _same(run1, _run(agent, obs))  # a near-uniform policy: another seed, other actions


def test_condition_scale_follows_its_formula(tiny_model, open_gates):
    open_gates(tiny_model)
    cfg = tiny_model.config
    goal_video, bias_video, obs = _video(1), _video(2), _obs(3, n=6)
    lam = 1.5
    agent = GrootAgent(tiny_model, seed=0)
    agent.reset(goal_video, bias_video=bias_video, cond_scale=lam)
    # the reference, computed by hand: two separately stepped policies, log-softmax, (1 + l) g - l b
    g_goal = tiny_model.encode_video(torch.from_numpy(resize_frames(goal_video, cfg.image_size))[None])
    g_bias = tiny_model.encode_video(torch.from_numpy(resize_frames(bias_video, cfg.image_size))[None])
    s_goal, s_bias = tiny_model.initial_state(1), tiny_model.initial_state(1)
    pb, pc = torch.zeros(1, 1, dtype=torch.long), torch.full((1, 1), 60)
    for t, o in enumerate(obs):
        lb, lc = agent.action_logits(o)
        frame = torch.from_numpy(resize_frames(o["pov"][None], cfg.image_size))[None]
        with torch.no_grad():
            x = tiny_model.embed_frames(frame)
            first = torch.full((1, 1), t == 0)
            (gb, gc), s_goal = tiny_model.policy(x, pb, pc, first, g_goal, s_goal)
            (bb, bc), s_bias = tiny_model.policy(x, pb, pc, first, g_bias, s_bias)
        expect_b = (1 + lam) * F.log_softmax(gb[:, 0], -1) - lam * F.log_softmax(bb[:, 0], -1)
        expect_c = (1 + lam) * F.log_softmax(gc[:, 0], -1) - lam * F.log_softmax(bc[:, 0], -1)
        assert torch.allclose(lb, expect_b, atol=1e-5) and torch.allclose(lc, expect_c, atol=1e-5)
        assert not torch.allclose(lb, F.log_softmax(gb[:, 0], -1), atol=1e-3)  # the bias term is really there
        # action_logits advanced the memory without choosing: keep prev action null to match
    assert torch.equal(combine_logits(torch.tensor([1.0, 2.0]), torch.tensor([0.5, 4.0]), 2.0),
                       torch.tensor([3 * 1.0 - 2 * 0.5, 3 * 2.0 - 2 * 4.0]))
    assert torch.equal(combine_logits(torch.tensor([1.0]), None, 2.0), torch.tensor([1.0]))


def test_gumbel_max_samples_the_softmax():
    logits = torch.log(torch.tensor([[0.6, 0.3, 0.1]])).expand(20000, 3)
    gen = torch.Generator().manual_seed(0)
    freq = torch.bincount(gumbel_max(logits, gen), minlength=3).double() / 20000
    assert torch.allclose(freq, torch.tensor([0.6, 0.3, 0.1], dtype=torch.float64), atol=0.015)
    # temperature 2 flattens: p ~ softmax(log p / 2)
    freq2 = torch.bincount(gumbel_max(logits, gen, 2.0), minlength=3).double() / 20000
    flat = torch.softmax(logits[0].double() / 2, -1)
    assert torch.allclose(freq2, flat, atol=0.015)
    assert gumbel_max(logits[:1], gen, 0.0).item() == 0


def test_batched_episodes_match_single_episodes(tiny_model, open_gates):
    open_gates(tiny_model)
    refs, obs_a, obs_b = [_video(1), _video(2)], _obs(3, n=12), _obs(4, n=12)
    agent = GrootAgent(tiny_model, seed=0)
    agent.reset(refs)
    batched = [agent.action_logits([a, b]) for a, b in zip(obs_a, obs_b)]
    for i, (ref, obs) in enumerate(((refs[0], obs_a), (refs[1], obs_b))):
        agent.reset(ref)
        for t, o in enumerate(obs):
            lb, lc = agent.action_logits(o)
            assert torch.allclose(lb[0], batched[t][0][i], atol=1e-5)
    agent.reset(refs)
    out = agent.act([obs_a[0], obs_b[0]])
    assert isinstance(out, list) and len(out) == 2 and set(out[0]) == set(A.MINERL_KEYS)


def test_memory_stays_bounded(tiny_model):
    agent = GrootAgent(tiny_model, seed=0)
    agent.reset(_video(1))
    frame = {"pov": _video(2, n=1)[0]}
    sizes = []
    for _ in range(300):
        agent.act(frame)
        sizes.append(sum(s.k.numel() for s in agent.state))
    assert max(sizes) == sizes[50] and agent.steps == 300  # a fixed buffer, however long the episode


def test_save_and_load_give_identical_actions(trained_ckpt, synthetic_data, tmp_path):
    path, _ = trained_ckpt
    model, _ = load_checkpoint(path)
    ds = EpisodeDataset(synthetic_data, image_size=32, chunk=24)
    ref = np.asarray(ds.episodes[0].frames())
    obs = [{"pov": f} for f in ds.episodes[1].frames()[:20]]
    a1 = GrootAgent(model, seed=3)
    a1.reset(ref)
    run1 = _run(a1, obs)
    resaved = save_checkpoint(tmp_path / "again.pt", model)
    a2 = GrootAgent.load(resaved, seed=3)
    a2.reset(ref)
    assert _same(run1, _run(a2, obs))
    a3 = GrootAgent.load(path, seed=3)
    a3.reset(ref)
    assert _same(run1, _run(a3, obs))


def test_trained_agent_reproduces_the_demonstrations(trained_ckpt, synthetic_data):
    """Skill 0 episodes press forward (+attack), skill 1 episodes alternate jump+left and a camera move: the
    overfit agent, given an episode as reference and its frames as observations, presses the right keys."""
    path, _ = trained_ckpt
    agent = GrootAgent.load(path, seed=0)
    ds = EpisodeDataset(synthetic_data, image_size=32, chunk=24)
    frames = [np.asarray(ep.frames()) for ep in ds.episodes]
    counts = {}
    for skill in (0, 1):
        agent.reset(frames[skill])
        acts = _run(agent, [{"pov": f} for f in frames[skill]])
        counts[skill] = {k: sum(a[k] for a in acts) for k in ("forward", "attack", "jump", "left")}
    assert counts[0]["forward"] > 30 and counts[0]["forward"] > 3 * counts[1]["forward"]
    assert counts[1]["jump"] > 8 and counts[1]["jump"] > 3 * counts[0]["jump"]


def test_bad_use_is_a_clear_error(tiny_model):
    agent = GrootAgent(tiny_model)
    with pytest.raises(RuntimeError, match="reset"):
        agent.act({"pov": _video(1, n=1)[0]})
    agent.reset(_video(1))
    with pytest.raises(ValueError, match="HxWx3 uint8"):
        agent.act({"pov": np.zeros((10, 10), np.uint8)})
    with pytest.raises(ValueError, match="2 observations for 1 episodes"):
        agent.act([{"pov": _video(1, n=1)[0]}] * 2)
    with pytest.raises(ValueError, match="bias_video"):
        agent.reset(_video(1), cond_scale=1.5)
