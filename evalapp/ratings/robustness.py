"""How many judgments must be dropped to swap two adjacent agents of the Bradley-Terry ranking.

Huang et al. (2025) ("Dropping just a handful of preferences can change top large language model rankings") show
that a ranking can hang on a few judgments. For each adjacent pair (i above j) of the BT ranking:

1. **Influence-function estimate** (Broderick et al.'s approximate maximum influence perturbation): dropping one
   judgment t moves theta by about H^-1 grad l_t (H: the Hessian of the penalised negative log-likelihood, l_t the
   judgment's term), so the gap d = theta_i - theta_j by delta_t = (e_i - e_j)^T H^-1 grad l_t. Judgments of one
   aggregated cell share delta; sorted most negative first, the estimate is the fewest judgments whose deltas add up
   to -d.
2. **Exact refits**: judgments are dropped along that order, the influences recomputed after each refit (the
   estimate of how many are still needed, halved, at least one, at a time), until a refit puts j at or above i;
   then the last batch is trimmed back to the fewest that still swap (each candidate count checked by a refit).
   Where that count is at most ``exhaustive`` (3), every multiset of fewer judgments from the ``top_cells`` most
   influential cells is refitted too, so a smaller set that the greedy order missed is found. The result is a set
   confirmed by an exact refit: "rank 1 holds unless 37 of 1,512 judgments are dropped" (at most 37: a smaller set
   may exist outside the search; the tests check it against brute force over every subset up to size 3).

Pure NumPy on ``aggregate_pairs`` cells (unsided BT, a tie is half a win, the leaderboard's ridge), so a refit is
one small fit however many judgments there are.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .bradley_terry import fit_bt
from .pair_counts import ALPHA, PairCounts, aggregate_pairs, design_matrix

__all__ = ["PairRobustness", "drop_to_swap", "ranking_robustness", "influence", "TIE"]

TIE = 1e-6  # Elo points: a refit that leaves the two this close has put them level, which counts as a swap


@dataclass(frozen=True)
class PairRobustness:
    """above, below: agent indices (above ranked higher by BT); drop: judgments whose removal swaps them, confirmed
    by a refit (None when even dropping every judgment that helps ``above`` does not); estimate: the influence-function
    estimate; cells: the dropped judgments as (cell index into the PairCounts, how many of its judgments)."""

    above: int
    below: int
    drop: int | None
    estimate: int | None
    cells: tuple[tuple[int, int], ...]


def _fit(pc: PairCounts, removed: np.ndarray, l2: float) -> np.ndarray:
    keep = pc.count - removed
    sub = PairCounts(pc.i, pc.j, pc.outcome, keep, pc.n_agents, False)
    return fit_bt(sub, l2=l2)[0]


def influence(pc: PairCounts, ratings: ArrayLike, above: int, below: int, removed: np.ndarray | None = None,
              l2: float = 1e-3) -> np.ndarray:
    """float64[C]: the change of ratings[above] - ratings[below] (Elo points) when one judgment of each cell is
    dropped, to first order, at ``ratings`` (the fit with ``removed`` judgments already out)."""
    K = pc.n_agents
    X = design_matrix(pc, False)
    theta = np.asarray(ratings, dtype=np.float64) * ALPHA
    cnt = pc.count - (0.0 if removed is None else removed)
    p = 0.5 * (1.0 + np.tanh(0.5 * (X @ theta)))
    H = X.T @ (X * (cnt * p * (1.0 - p))[:, None]) + l2 * np.eye(K) + 1.0 / K
    grad = X * (p - pc.score)[:, None]  # gradient of one judgment's negative log-likelihood term
    d = np.zeros(K)
    d[above], d[below] = 1.0, -1.0
    return grad @ np.linalg.solve(H, d) / ALPHA


def _needed(delta: np.ndarray, avail: np.ndarray, gap: float) -> tuple[np.ndarray, int | None]:
    """Cells most negative first and how many judgments along them close ``gap`` (None: they cannot)."""
    order = np.argsort(delta, kind="stable")
    order = order[(delta[order] < 0) & (avail[order] > 0)]
    if order.size == 0:
        return order, None
    cum = np.cumsum(-delta[order] * avail[order])
    c = int(np.searchsorted(cum, gap))
    if c >= order.size:
        return order, None
    before = cum[c - 1] if c else 0.0
    return order, int(avail[order[:c]].sum() + np.ceil((gap - before) / -delta[order[c]]))


def _take(order: np.ndarray, avail: np.ndarray, m: int) -> np.ndarray:
    """Counts per cell of the first m judgments along ``order``."""
    out = np.zeros_like(avail)
    left = m
    for c in order:
        if left <= 0:
            break
        t = min(left, avail[c])
        out[c] = t
        left -= t
    return out


def _swapped(pc: PairCounts, removed: np.ndarray, above: int, below: int, l2: float) -> bool:
    r = _fit(pc, removed, l2)
    return bool(r[below] >= r[above] - TIE)


def drop_to_swap(pc: PairCounts, above: int, below: int, l2: float = 1e-3, exhaustive: int = 3,
                 top_cells: int = 12, max_refits: int = 200) -> PairRobustness:
    """The fewest judgments found whose removal puts ``below`` at or above ``above`` (see the module)."""
    removed = np.zeros_like(pc.count)
    r = _fit(pc, removed, l2)
    delta0 = influence(pc, r, above, below, None, l2)
    order0, estimate = _needed(delta0, pc.count, float(r[above] - r[below]))
    refits = 0
    swapped = False
    last = np.zeros_like(removed)
    while refits < max_refits:
        gap = float(r[above] - r[below])
        delta = influence(pc, r, above, below, removed, l2)
        order, m = _needed(delta, pc.count - removed, gap)
        if order.size == 0:
            break
        m = max(1, (m if m is not None else int((pc.count - removed)[order].sum())) // 2)
        last = _take(order, pc.count - removed, m)
        removed = removed + last
        r = _fit(pc, removed, l2)
        refits += 1
        if r[below] >= r[above] - TIE:
            swapped = True
            break
    if not swapped:
        return PairRobustness(above, below, None, estimate, ())
    # trim the last batch back along its own order to the fewest that still swap (binary search, each a refit)
    base = removed - last
    batch_order = np.argsort(-last, kind="stable")
    batch_order = batch_order[last[batch_order] > 0]
    lo, hi = 0, int(last.sum())  # hi swaps; lo = 0 did not
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _swapped(pc, base + _take(batch_order, last, mid), above, below, l2):
            hi = mid
        else:
            lo = mid
    removed = base + _take(batch_order, last, hi)
    best = int(removed.sum())
    if best <= exhaustive:
        top = order0[:top_cells]
        for size in range(1, best):
            found = None
            for combo in itertools.combinations_with_replacement(top.tolist(), size):
                trial = np.zeros_like(removed)
                for c in combo:
                    trial[c] += 1
                if np.all(trial <= pc.count) and _swapped(pc, trial, above, below, l2):
                    found = trial
                    break
            if found is not None:
                removed, best = found, size
                break
    cells = tuple((int(c), int(removed[c])) for c in np.flatnonzero(removed))
    return PairRobustness(above, below, best, estimate, cells)


def ranking_robustness(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int, l2: float = 1e-3,
                       agents: ArrayLike | None = None) -> list[PairRobustness]:
    """For every adjacent pair of the BT ranking (best first) of ``agents`` (default: those with judgments), the
    judgments to drop to swap it. a, b: int64[n]; score: float64[n]."""
    pc = aggregate_pairs(a, b, score, n_agents)
    r, _ = fit_bt(pc, l2=l2)
    if agents is None:
        games = np.bincount(pc.i, weights=pc.count, minlength=n_agents) + np.bincount(pc.j, weights=pc.count,
                                                                                        minlength=n_agents)
        agents = np.flatnonzero(games > 0)
    ranked = sorted(np.asarray(agents, dtype=np.int64).tolist(), key=lambda k: -r[k])
    return [drop_to_swap(pc, hi, lo, l2) for hi, lo in zip(ranked, ranked[1:])]
