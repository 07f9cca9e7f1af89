"""The bundled twins of GROOT (groot/weights/README.md): VPT(bc) and STEVE-1(visual) are built-in agents like GROOT,
self-describing (all three trained by one recipe on the same data, each with its own goal pathway), and all bundled
weights together stay within 60 MB."""
from __future__ import annotations

import numpy as np
import pytest

TWINS = {"VPT(bc)": "none", "STEVE-1(visual)": "last_frames"}
# the flags of a `groot train` command that name the agent rather than the recipe
# (--goal-source picks which video GROOT's encoder is shown: the twins have no such encoder to feed)
AGENT_FLAGS = ("--out", "--init", "--conditioning", "--goal-noise", "--goal-source", "--gate-init", "--threads")


def _recipe(command: str) -> dict:
    """A recorded `groot train` command as {flag: value}, without the flags that name the agent."""
    words = command.split("groot train", 1)[1].split()
    out, k = {}, 0
    while k < len(words):
        flag = words[k]
        value = words[k + 1] if k + 1 < len(words) and not words[k + 1].startswith("--") else True
        k += 1 if value is True else 2
        if flag not in AGENT_FLAGS:
            out[flag] = value
    return out


def test_all_bundled_weights_fit_in_60_mb():
    from evalapp.agents.registry import BUNDLED_FILES, bundled_groot_checkpoint

    paths = [bundled_groot_checkpoint(n) for n in BUNDLED_FILES]
    assert all(p.is_file() for p in paths), paths
    weights = sorted(paths[0].parent.glob("*.pt"))
    assert weights == sorted(paths)  # nothing else shipped (files are replaced, not versioned)
    assert sum(p.stat().st_size for p in weights) <= 60e6


@pytest.mark.parametrize("name", list(TWINS))
def test_twin_checkpoint_describes_itself(name):
    from evalapp.agents.registry import bundled_groot_checkpoint
    from groot.config import get_preset
    from groot.checkpoint import read_checkpoint

    ckpt = read_checkpoint(bundled_groot_checkpoint(name))
    cfg = dict(ckpt["config"])
    assert cfg.pop("conditioning") == TWINS[name]
    small = get_preset("small").to_dict()
    for k in ("conditioning", "gate_init", "goal_frames", "posterior_sigma_init"):  # the goal pathway's fields
        small.pop(k), cfg.pop(k, None)
    assert {k: (list(v) if isinstance(v, tuple) else v) for k, v in small.items()} == \
        {k: (list(v) if isinstance(v, tuple) else v) for k, v in cfg.items()}  # the small preset's trunk
    assert ckpt["weights_dtype"] == "bfloat16" and "optimizer" not in ckpt
    ta = ckpt["train_args"]
    assert ta["config_overrides"]["conditioning"] == TWINS[name]
    assert ckpt["skillforge"]["data_command"].startswith("evalapp dataset")
    # one recipe for all three: the same frozen backbone (one goal-blind stage 0 on top of the VPT(bc) before), then
    # the same stages (the commands in each record, less what names the agent: its files, conditioning, goal noise and
    # source, gates and threads), the first of them a 3000-step run from fresh weights on that backbone
    bundled = read_checkpoint(bundled_groot_checkpoint("GROOT"))
    assert ta["data"] == bundled["train_args"]["data"]
    assert ta["frozen_backbone"] == bundled["train_args"]["frozen_backbone"]
    assert ckpt["skillforge"]["backbone_stages"] == bundled["skillforge"]["backbone_stages"]
    assert "--conditioning none" in bundled["skillforge"]["backbone_stages"][-1]  # no agent's backbone saw a goal
    for record in (ckpt["skillforge"], bundled["skillforge"]):
        first = record["stages"][0]
        assert all(f in first for f in ("--steps 3000", "--lr 3e-4", "--warmup 100", "--seed 0", "--frozen-backbone")), first
        assert "--init" not in first, first  # from fresh weights but the frozen backbone
    assert [_recipe(c) for c in ckpt["skillforge"]["stages"]] == [_recipe(c) for c in bundled["skillforge"]["stages"]]
    same = ("steps", "batch_size", "lr", "warmup", "bc_reduction", "bc_weight", "drop_null", "seed", "start_weight")
    assert {k: ta[k] for k in same} == {k: bundled["train_args"][k] for k in same}
    assert ckpt["step"] == bundled["step"]
    if name == "STEVE-1(visual)":  # its goal pathway starts open, as GROOT's (gates at 1.0)
        assert ta["config_overrides"]["gate_init"] == bundled["train_args"]["config_overrides"]["gate_init"] == 1.0


@pytest.mark.parametrize("name", list(TWINS))
def test_twins_are_built_in_agents_that_act(name, tmp_path):
    from evalapp.agents.registry import builtin_spec, bundled_groot_checkpoint
    from groot.agent import GrootAgent
    from groot.checkpoint import BUNDLED_FILES

    spec = builtin_spec(name)
    assert spec.kind == "groot" and spec.settings["checkpoint"] == str(bundled_groot_checkpoint(name))
    assert spec.settings["cond_scale"] == {"VPT(bc)": 0, "STEVE-1(visual)": 0.5}[name]  # chosen on validation worlds
    key = {"VPT(bc)": "bundled:vpt-bc", "STEVE-1(visual)": "bundled:steve1-visual"}[name]
    assert BUNDLED_FILES[key] == bundled_groot_checkpoint(name)
    agent = GrootAgent.load(key)
    assert agent.config.conditioning == TWINS[name] and agent.conditioned == (name != "VPT(bc)")
    rng = np.random.default_rng(0)
    ref = rng.integers(0, 256, (40, 128, 128, 3), dtype=np.uint8)
    agent.reset([ref, ref], bias_video=ref if agent.conditioned else None)
    acts = agent.act([{"pov": rng.integers(0, 256, (360, 640, 3), dtype=np.uint8)} for _ in range(2)])
    assert len(acts) == 2 and all(np.asarray(a["camera"]).shape == (2,) for a in acts)
