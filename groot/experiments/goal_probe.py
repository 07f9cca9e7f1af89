"""Does a model's goal carry its task? The behaviour-cloning loss by step of the episode under three goals.

For every segment that starts an episode, the expert's actions are scored (NLL per step, button + camera as in
training's BC) with the goal made from:
  own ......... the segment itself (GROOT: the posterior mean, as in training; STEVE-1(visual): a hindsight goal
                from its own episode, drawn as in training)
  same_task ... another episode of the same task (what an evaluation's reference video is)
  other_task .. an episode of another task
An unconditioned model (VPT(bc)) has only "own" (no goal). Episodes are grouped into tasks by their folder name
without its trailing ``_<number>`` (``shared_collect_wood_003`` -> ``shared_collect_wood``), the dataset's naming.

Read with the buckets: in shared-start data the first steps are where only the goal can tell the tasks apart, so a
goal the policy uses for its task shows as own ~ same_task < VPT(bc) there, and other_task > own everywhere.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Sequence, Union

import numpy as np
import torch

from ..data import EpisodeDataset
from .. import losses
from ..model import Groot

# step ranges within the episode's first segment; step 0 alone is the first choice (in the shared start: which
# tool to take, the one decision the frames cannot make)
BUCKETS = ((0, 1), (1, 4), (4, 16), (16, 48), (48, 128))


def task_of(folder: Union[str, Path]) -> str:
    return re.sub(r"_\d+$", "", Path(folder).name)


def step_nll(model: Groot, batch: dict, goal: torch.Tensor | None) -> torch.Tensor:
    """(B, T) NLL of the expert's button and (where its button turns the camera on) camera, per step (0 where the
    batch's mask is False)."""
    frames = batch["frames"]
    logits, _ = model(batch, goal, model.initial_state(frames.shape[0], frames.device))
    nll_b, nll_c = losses.step_nll(*logits, batch["button"], batch["camera"], batch["mask"], model.prev_action.camera_on)
    return nll_b + nll_c


def _goals(model: Groot, ds: EpisodeDataset, idx: list[int], batch: dict, rng: np.random.Generator) -> torch.Tensor:
    """The segments' own goals (B, N, d), as training makes them (eval mode: no sampling)."""
    if model.config.conditioning == "last_frames":
        g = ds.goal_batch(idx, rng, model.config.goal_frames)
        return model.embed_goal(torch.from_numpy(g["goal_frames"]), torch.from_numpy(g["goal_mask"]))
    return model.encode(model.embed_frames(batch["frames"]), batch["mask"])[0]


@torch.no_grad()
def goal_probe(model: Groot, data_dir: Union[str, Path], buckets: Sequence[tuple[int, int]] = BUCKETS,
               batch_size: int = 4, seed: int = 0) -> dict:
    """Mean NLL per step bucket under each goal: {"own": [...], "same_task": [...], "other_task": [...], ...}."""
    model.eval()
    ds = EpisodeDataset(data_dir, model.config.image_size, model.config.chunk)
    starts = [i for i, (_, pos) in enumerate(ds.segments) if pos == 0]
    tasks = sorted({task_of(ds.episodes[ds.segments[i][0]].path) for i in starts})
    by_task = {t: [i for i in starts if task_of(ds.episodes[ds.segments[i][0]].path) == t] for t in tasks}
    rng = np.random.default_rng(seed)
    batches = {}
    goals: dict[int, torch.Tensor] = {}
    for k in range(0, len(starts), batch_size):
        idx = starts[k:k + batch_size]
        b = {key: torch.from_numpy(np.ascontiguousarray(v)) for key, v in ds.batch(idx).items()}
        batches[tuple(idx)] = b
        if model.config.conditioning != "none":
            for i, g in zip(idx, _goals(model, ds, idx, b, rng)):
                goals[i] = g

    def partner(i: int, same: bool) -> int:
        """Another episode of the same task (the next one, cyclically), or the episode in the same place of the
        next task."""
        t = task_of(ds.episodes[ds.segments[i][0]].path)
        own = by_task[t]
        pos = own.index(i)
        if same:
            return own[(pos + 1) % len(own)]
        other = by_task[tasks[(tasks.index(t) + 1) % len(tasks)]]
        return other[pos % len(other)]

    kinds = ["own"] if model.config.conditioning == "none" else ["own", "same_task", "other_task"]
    sums = {k: np.zeros((len(buckets), 2)) for k in kinds}
    for idx, b in batches.items():
        for kind in kinds:
            chosen = list(idx) if kind == "own" else [partner(i, kind == "same_task") for i in idx]
            goal = torch.stack([goals[i] for i in chosen]) if goals else None  # VPT(bc): no goal at all
            nll = step_nll(model, b, goal)
            for j, (lo, hi) in enumerate(buckets):
                m = b["mask"][:, lo:hi]
                sums[kind][j] += (float((nll[:, lo:hi] * m).sum()), int(m.sum()))
    return {**{k: [round(float(s / max(n, 1)), 4) for s, n in v] for k, v in sums.items()},
            "buckets": [list(b) for b in buckets], "episodes": len(starts), "tasks": len(tasks)}
