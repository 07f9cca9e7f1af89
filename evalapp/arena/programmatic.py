"""Programmatic next to human: a leaderboard where each pair of videos is judged by its rubric level, and
how often human judgments agree with the levels.

Rollout videos carry the level the task's scorer gave them (0-based rung of the rubric ladder). Pairs are
the videos of two different agents that share a task and a world seed (episode k of every agent), which is
the fairest comparison; where no two videos share a seed (e.g. imported videos with levels) all pairs of a
task are used. The higher level wins, equal levels tie. Ratings come from the same pure functions as the
human leaderboard (``evalapp.ratings.leaderboard.build_leaderboard``), so the two tables read alike.
"""
from __future__ import annotations

from collections import defaultdict
from itertools import combinations
from typing import Optional

import numpy as np

from .lengths import level_at
from ..ratings.agreement import cohens_kappa, krippendorff_alpha_pairs, raw_agreement
from ..ratings.leaderboard import build_leaderboard
from ..store.db import Database
from ..store.rollouts import judged_levels, level_videos

LABELS = {"left": 0, "tie": 1, "right": 2}


def level_pairs(videos: list[tuple], pairing: str = "auto") -> tuple[list[tuple], str]:
    """Pairs (video_i, video_j) of different agents; ``pairing`` = "seed" | "task" | "auto" (seed if any)."""
    by_seed: dict = defaultdict(list)
    by_task: dict = defaultdict(list)
    for v in videos:
        by_task[v[2]].append(v)
        if v[3] is not None:
            by_seed[(v[2], v[3])].append(v)
    seed_pairs = [(x, y) for vs in by_seed.values() for x, y in combinations(vs, 2) if x[1] != y[1]]
    if pairing == "seed" or (pairing == "auto" and seed_pairs):
        return seed_pairs, "shared task and world seed"
    return [(x, y) for vs in by_task.values() for x, y in combinations(vs, 2) if x[1] != y[1]], "all pairs per task"


def programmatic_report(db: Database, group: Optional[str] = None, anchor: Optional[str] = "VPT(bc)",
                        bootstrap: int = 200, pairing: str = "auto", seed: int = 0) -> dict:
    """{"leaderboard": build_leaderboard dict | None, "pairs", "pairing", "videos", "agreement": {...}}."""
    videos = level_videos(db, group)
    pairs, how = level_pairs(videos, pairing)
    names = sorted({v[1] for v in videos})
    board = level_leaderboard(names, pairs, anchor, bootstrap, seed) if pairs else None
    return {"leaderboard": board, "pairs": len(pairs), "pairing": how, "videos": len(videos),
            "agents": names, "agreement": human_agreement(db, group)}


def pair_games(names: list[str], pairs: list[tuple]) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
    """Level pairs as games: (a, b, score, groups) with a = the agent whose name sorts first (as in the human
    export), score 1 / 0 / 0.5 when a's level is higher / lower / equal."""
    index = {n: i for i, n in enumerate(names)}
    a, b, score, groups = [], [], [], []
    for x, y in pairs:
        if x[1] > y[1]:
            x, y = y, x
        a.append(index[x[1]])
        b.append(index[y[1]])
        score.append(1.0 if x[4] > y[4] else 0.0 if x[4] < y[4] else 0.5)
        groups.append(x[5])
    return np.array(a, np.int64), np.array(b, np.int64), np.array(score, np.float64), groups


def level_leaderboard(names: list[str], pairs: list[tuple], anchor: Optional[str] = "VPT(bc)", bootstrap: int = 200,
                      seed: int = 0) -> dict:
    """``build_leaderboard`` of level pairs (tuples shaped like ``level_videos`` rows)."""
    a, b, score, groups = pair_games(names, pairs)
    return build_leaderboard(names, a, b, score, anchor=anchor, groups=groups, bootstrap=bootstrap,
                             rng=np.random.default_rng(seed))


def human_agreement(db: Database, group: Optional[str] = None) -> dict:
    """Human judgment vs programmatic level on judged pairs whose two videos both have a level.

    raw = share of judgments with the same answer (left / right / tie); kappa = Cohen's kappa of the two; alpha =
    Krippendorff's alpha (nominal) of the two;
    decisive = share of judgments where the levels differ that picked the higher-level video.
    """
    rows = []
    for j in judged_levels(db, group):  # a trimmed pair is compared at the levels its served frames show
        lv, rv = (level_at(side[1], side[0], j.cut, *side[2:]) for side in (j.left, j.right))
        if lv is not None and rv is not None:
            rows.append((j.outcome, lv, rv))
    human = np.array([LABELS[o] for o, _, _ in rows], np.int64)
    prog = np.array([0 if lv > rv else 2 if lv < rv else 1 for _, lv, rv in rows], np.int64)
    out = {"judgments": len(rows), "raw": None, "kappa": None, "alpha": None, "decisive": None, "decisive_n": 0}
    if len(rows):
        out["raw"] = round(raw_agreement(human, prog), 4)
        with np.errstate(divide="ignore", invalid="ignore"):
            k = cohens_kappa(human, prog, 3)
        out["kappa"] = None if not np.isfinite(k) else round(float(k), 4)
        al = krippendorff_alpha_pairs(human, prog, 3)
        out["alpha"] = None if not np.isfinite(al) else round(float(al), 4)
        d = prog != 1
        out["decisive_n"] = int(d.sum())
        if d.any():
            out["decisive"] = round(float(np.mean(human[d] == prog[d])), 4)
    return out
