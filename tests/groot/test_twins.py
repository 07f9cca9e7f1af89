"""The twins of GROOT (GrootConfig.conditioning): VPT(bc) with no goal pathway at all, STEVE-1(visual) with a goal
embedded from the last frames of the reference and trained by hindsight relabelling; both trained, resumed and
loaded like GROOT."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from click.testing import CliRunner

from groot import actions as A
from groot.agent import GrootAgent
from groot.data import EpisodeDataset
from groot.model import Groot
from groot.checkpoint import load_checkpoint, read_checkpoint, save_checkpoint
from groot.train import TrainArgs, init_from, train


def _video(seed, n=40, size=32):
    return np.random.default_rng(seed).integers(0, 256, (n, size, size, 3), dtype=np.uint8)


def _trained_like(model):
    """Weights that make every pathway matter (at init the heads are near-uniform and the gates closed)."""
    torch.manual_seed(1)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(torch.randn_like(p) * 0.2)
    return model


def test_vpt_twin_has_no_goal_pathway(tiny_config, training_loss):
    model = Groot(tiny_config.replace(conditioning="none"))
    names = [n for n, _ in model.named_parameters()]
    assert model.posterior is None and model.prior is None and model.decoder.xattn is None
    assert not any(n.startswith(("posterior.", "prior.", "decoder.xattn.")) for n in names)
    groot = Groot(tiny_config)
    trunk = {n for n, _ in groot.named_parameters() if not n.startswith(("posterior.", "prior.", "decoder.xattn."))}
    assert set(names) == trunk  # the same trunk and heads, nothing else
    frames = torch.zeros(1, 4, 32, 32, 3, dtype=torch.uint8)
    b = torch.zeros(1, 4, dtype=torch.long)
    first = torch.ones(1, 4, dtype=torch.bool)
    out, loss = training_loss(model, frames, b, b, first, b + 1, b)
    assert "kl" not in out and loss is not None
    with pytest.raises(ValueError, match="takes no goal"):
        model({"frames": frames, "prev_button": b, "prev_camera": b, "first": first}, torch.zeros(1, 1, 32),
              model.initial_state(1))
    with pytest.raises(ValueError, match="no goal encoder"):
        model.encode_video(frames)


def test_vpt_agent_actions_do_not_depend_on_the_reference(tiny_config):
    torch.manual_seed(0)
    model = _trained_like(Groot(tiny_config.replace(conditioning="none"))).eval()
    runs = []
    for ref, bias in ((_video(1), _video(2)), (_video(3), None), (None, None)):
        agent = GrootAgent(model, seed=7)
        agent.reset(ref, bias_video=bias, batch_size=1)
        logits, actions = [], []
        for t in range(12):
            obs = {"pov": _video(100 + t, n=1)[0]}
            lb, _ = agent.action_logits(obs)
            logits.append(lb.clone())
            actions.append(agent.act(obs))
        runs.append((torch.stack(logits), actions))
    for logits, actions in runs[1:]:
        assert torch.equal(logits, runs[0][0])  # exactly, not approximately
        assert [A.env_to_agent(a) for a in actions] == [A.env_to_agent(a) for a in runs[0][1]]


def test_vpt_made_from_a_groot_is_its_unconditioned_policy(tiny_config):
    torch.manual_seed(0)
    groot = _trained_like(Groot(tiny_config)).eval()
    vpt = Groot(tiny_config.replace(conditioning="none")).eval()
    own = groot.state_dict()
    vpt.load_state_dict({k: own[k] for k in vpt.state_dict()})  # every tensor of the twin exists in the GROOT
    x = torch.randn(2, 6, tiny_config.d_model)
    pb = torch.randint(0, A.N_BUTTONS, (2, 6))
    pc = torch.randint(0, A.N_CAMERA, (2, 6))
    first = torch.zeros(2, 6, dtype=torch.bool)
    first[:, 0] = True
    (lg, _), _ = groot.policy(x, pb, pc, first, None, groot.initial_state(2))
    (lv, _), _ = vpt.policy(x, pb, pc, first, None, vpt.initial_state(2))
    assert torch.equal(lg, lv)


def test_init_from_copies_the_trunk_and_reports_the_rest(tiny_config, tmp_path):
    torch.manual_seed(0)
    groot = _trained_like(Groot(tiny_config))
    src = save_checkpoint(tmp_path / "groot.pt", groot)
    steve = Groot(tiny_config.replace(conditioning="last_frames", gate_init=1.0))
    r = init_from(steve, src, skip=("_gate",))
    gs, ss = groot.state_dict(), steve.state_dict()
    assert torch.equal(ss["heads.button.weight"], gs["heads.button.weight"])
    assert torch.equal(ss["posterior.mu.weight"], gs["posterior.mu.weight"])
    assert all(float(ss[k]) == 1.0 for k in ss if k.endswith("_gate"))  # skipped: the fresh init, not the source's
    assert {k for k in r["fresh"]} == {k for k in ss if k.endswith("_gate")}
    assert all(k.startswith("prior.") for k in r["dropped"] if not k.endswith("_gate"))


def test_steve1_goal_is_the_last_frames_only(tiny_config):
    torch.manual_seed(0)
    cfg = tiny_config.replace(conditioning="last_frames", goal_frames=8, gate_init=1.0)
    agent = GrootAgent(_trained_like(Groot(cfg)).eval())
    ref = _video(5)
    early = ref.copy()
    early[:20] = _video(6, n=20)  # a different beginning, the same last 8 frames
    late = ref.copy()
    late[-4:] = _video(7, n=4)
    goals = []
    for v in (ref, early, late):
        agent.reset(v)
        goals.append(agent.goal.clone())
    assert torch.equal(goals[0], goals[1])
    assert not torch.allclose(goals[0], goals[2])


def test_hindsight_goals_come_from_later_in_the_same_episode(synthetic_data):
    ds = EpisodeDataset(synthetic_data, 32, chunk=16)
    rng = np.random.default_rng(0)
    for i in range(len(ds)):
        e, start = ds.segments[i]
        ep = ds.episodes[e]
        frames = np.asarray(ep.frames())
        last = min(start + 16, len(ep.keep)) - 1
        for _ in range(3):
            g = ds.goal_batch([i], rng, 6)
            gf, gm = g["goal_frames"][0], g["goal_mask"][0]
            assert gf.shape == (6, 32, 32, 3) and gm.all()  # these episodes are long enough for a full window
            # the window is 6 consecutive kept frames of this episode that end at or after the segment's last step
            ends = [p for p in range(last, len(ep.keep))
                    if p >= 5 and np.array_equal(frames[ep.keep[p - 5:p + 1]], gf)]
            assert ends, f"segment {i}: goal frames are not a later window of its own episode"


@pytest.mark.parametrize("conditioning", ["none", "last_frames"])
def test_twins_train_resume_and_describe_themselves(conditioning, synthetic_data, tmp_path, tiny_overrides):
    out = tmp_path / f"{conditioning}.pt"
    over = {**tiny_overrides, "conditioning": conditioning, "goal_frames": 8, "gate_init": 1.0}
    args = TrainArgs(data=str(synthetic_data), out=str(out), steps=4, batch_size=2, lr=3e-3, warmup=2,
                     log_every=1000, save_every=2, config_overrides=over)
    s = train(args, log=lambda m: None)
    assert all(h["kl"] == 0.0 for h in s["history"])  # no KL term
    ckpt = read_checkpoint(out)
    assert ckpt["config"]["conditioning"] == conditioning and ckpt["step"] == 4
    log = []
    train(TrainArgs(**{**vars(args), "steps": 6, "resume": True}), log=log.append)
    assert any("resuming" in m and "step 4" in m for m in log) and read_checkpoint(out)["step"] == 6
    model, _ = load_checkpoint(out)
    assert model.config.conditioning == conditioning


@pytest.mark.slow  # ~25 s: 40 steps of each twin
@pytest.mark.parametrize("conditioning", ["none", "last_frames"])
def test_twins_learn_the_synthetic_skills(conditioning, synthetic_data, tmp_path, tiny_overrides):
    over = {**tiny_overrides, "conditioning": conditioning, "goal_frames": 8, "gate_init": 1.0}
    s = train(TrainArgs(data=str(synthetic_data), out=str(tmp_path / "c.pt"), steps=40, batch_size=4, lr=3e-3,
                        warmup=5, log_every=1000, config_overrides=over), log=lambda m: None)
    bc = [h["bc"] for h in s["history"]]
    assert np.mean(bc[-5:]) < 0.5 * np.mean(bc[:5])


def test_checkpoints_from_before_the_field_load_as_video(tiny_config, tmp_path):
    path = save_checkpoint(tmp_path / "old.pt", Groot(tiny_config))
    ckpt = torch.load(path, weights_only=True)
    del ckpt["config"]["conditioning"], ckpt["config"]["goal_frames"]
    torch.save(ckpt, path)
    model, _ = load_checkpoint(path)
    assert model.config.conditioning == "video" and model.prior is not None


def test_cli_trains_a_twin_from_another_checkpoint(synthetic_data, tmp_path, monkeypatch):
    from groot import config
    from groot.cli import main

    tiny = config.GrootConfig(image_size=32, cnn_widths=(8, 16, 16), cnn_stem=4, d_model=32, n_heads=4, mlp_ratio=2,
                              n_encoder_layers=1, max_video_len=64, n_decoder_layers=2, memory=20, chunk=24,
                              action_embed_dim=8)
    monkeypatch.setitem(config.PRESETS, "small", tiny)
    src = tmp_path / "groot.pt"
    r = CliRunner().invoke(main, ["train", "--data", str(synthetic_data), "--out", str(src), "--steps", "2",
                                  "--batch-size", "2"])
    assert r.exit_code == 0, r.output
    out = tmp_path / "vpt.pt"
    r = CliRunner().invoke(main, ["train", "--data", str(synthetic_data), "--out", str(out), "--steps", "2",
                                  "--batch-size", "2", "--conditioning", "none", "--init", str(src)])
    assert r.exit_code == 0, r.output
    assert "initialised" in r.output and json.loads(r.output.strip().splitlines()[-1])["step"] == 2
    assert read_checkpoint(out)["config"]["conditioning"] == "none"
    r = CliRunner().invoke(main, ["train", "--data", str(synthetic_data), "--out", str(out), "--init-skip", "_gate"])
    assert r.exit_code != 0 and "--init-skip needs --init" in r.output
    r = CliRunner().invoke(main, ["train", "--data", str(synthetic_data), "--out", str(tmp_path / "x.pt"),
                                  "--conditioning", "none", "--goal-source", "task", "--steps", "1"])
    assert r.exit_code != 0 and "goal_source 'task'" in r.output and "Traceback" not in r.output


def test_per_episode_seeds_make_each_episode_independent_of_the_batch(tiny_model, open_gates):
    open_gates(tiny_model)
    refs = [_video(11), _video(12)]
    obs = [_video(200 + t, n=2) for t in range(8)]

    def run(batch_refs, seeds, rows):
        agent = GrootAgent(tiny_model)
        agent.reset(batch_refs, seed=seeds)
        return [[A.env_to_agent(a) for a in agent.act([{"pov": o[i]} for i in rows])] for o in obs]

    together = run(refs, [5, 6], [0, 1])
    alone = [run([refs[i]], [s], [i]) for i, s in enumerate((5, 6))]
    assert [step[0] for step in together] == [step[0] for step in alone[0]]
    assert [step[1] for step in together] == [step[0] for step in alone[1]]
    with pytest.raises(ValueError, match="2 seeds for 1 episodes"):
        GrootAgent(tiny_model).reset([refs[0]], seed=[1, 2])
