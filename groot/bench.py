"""Inference speed of a GROOT agent per preset: parameters, ms per step at batch 1 and 8, and the ratio of the
step time around step 600 to the step time around step 10 (constant-cost memory => about 1).

Each measured step is a full ``GrootAgent.act``: resize, CNN, pooling, both condition-scale branches (a bias
video is set, lambda = 1.5), sampling, conversion to MineRL dicts. Randomly initialised weights (speed does not
depend on them); the gates are set non-zero so the cross-attention does real work.
"""
from __future__ import annotations

import time
from typing import Optional

import numpy as np
import torch

from .agent import GrootAgent, ObsLike
from .config import get_preset
from .model import Groot


def _one_step(agent: GrootAgent, obs: ObsLike) -> tuple[float, float]:
    """(wall ms, this process's CPU ms) of one act(). CPU time is what the step costs when the machine is shared:
    with one torch thread it equals the wall time on an idle core."""
    w0, c0 = time.perf_counter(), time.process_time()
    agent.act(obs)
    return (time.perf_counter() - w0) * 1000.0, (time.process_time() - c0) * 1000.0


def _steady(agent: GrootAgent, obs: ObsLike, reps: int) -> tuple[float, float]:
    wall, cpu = zip(*[_one_step(agent, obs) for _ in range(reps)])
    return float(np.median(wall)), float(np.median(cpu))


def bench_preset(name: str, threads: Optional[int] = 2, ratio_batch: int = 1, reps: int = 20,
                 ref_len: int = 128, seed: int = 0) -> dict:
    """Measure one preset. The ratio interleaves an agent at steps 10.. and one at steps 600.. step by step (the
    same moments of machine load) and compares medians."""
    if threads:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    config = get_preset(name)
    model = Groot(config).eval()
    with torch.no_grad():
        for layer in model.decoder.xattn:
            layer.attn_gate.fill_(0.5)
            layer.ffw_gate.fill_(0.5)
    rng = np.random.default_rng(seed)
    ref = rng.integers(0, 256, (ref_len, 360, 640, 3), dtype=np.uint8)
    bias = rng.integers(0, 256, (ref_len, 360, 640, 3), dtype=np.uint8)
    pov = rng.integers(0, 256, (360, 640, 3), dtype=np.uint8)
    result = {"preset": name, "params": model.num_params(), "params_inference": model.num_params(False),
              "threads": torch.get_num_threads(), "cond_scale_branches": 2}
    late, early = GrootAgent(model, seed=seed), GrootAgent(model, seed=seed + 1)
    t0 = time.perf_counter()
    late.reset(ref, bias_video=bias, cond_scale=1.5, batch_size=ratio_batch)
    result["reset_ms"] = round((time.perf_counter() - t0) * 1000.0, 1)
    obs_r = [{"pov": pov}] * ratio_batch
    while late.steps < 600:
        late.act(obs_r)
    early.reset(ref, bias_video=bias, cond_scale=1.5, batch_size=ratio_batch)
    for _ in range(10):
        early.act(obs_r)
    t_early, t_late = [], []
    for _ in range(reps):
        t_early.append(_one_step(early, obs_r))
        t_late.append(_one_step(late, obs_r))
    (w_early, c_early), (w_late, c_late) = np.median(t_early, axis=0), np.median(t_late, axis=0)
    result["ratio_batch"] = ratio_batch
    result["step_ms_at_10"], result["step_ms_at_600"] = round(float(w_early), 2), round(float(w_late), 2)
    result["ratio_600_10"] = round(float(w_late / w_early), 3)
    result["ratio_600_10_cpu"] = round(float(c_late / c_early), 3)
    # steady state (memory full) at batch 1 and 8
    agent = GrootAgent(model, seed=seed)
    if ratio_batch == 1:
        b1 = _steady(late, obs_r, reps)
    else:
        agent.reset(ref, bias_video=bias, cond_scale=1.5, batch_size=1)
        for _ in range(130):
            agent.act({"pov": pov})
        b1 = _steady(agent, {"pov": pov}, reps)
    if ratio_batch == 8:
        b8 = _steady(late, obs_r, reps)
    else:  # the ratio above shows the cost is flat, so a few steps after reset are the steady cost
        obs8 = [{"pov": pov}] * 8
        agent.reset(ref, bias_video=bias, cond_scale=1.5, batch_size=8)
        agent.act(obs8)
        b8 = _steady(agent, obs8, max(3, reps // 2))
    result["step_ms_b1"], result["cpu_ms_b1"] = round(b1[0], 2), round(b1[1], 2)
    result["step_ms_b8"], result["cpu_ms_b8"] = round(b8[0], 2), round(b8[1], 2)
    result["env_steps_per_s_b8"] = round(8 * 1000.0 / result["step_ms_b8"], 1)
    result["env_steps_per_s_b8_cpu"] = round(8 * 1000.0 / result["cpu_ms_b8"], 1)
    return result
