"""Judgments aggregated per (pair, outcome) cell, the form every Bradley-Terry-type fit of this package works on
(plain BT, the Davidson ties model, the robustness audit): C cells instead of n judgments, and the design matrix
that turns a cell's agents into a logit."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validate import check_judgments

__all__ = ["ALPHA", "PairCounts", "aggregate_pairs", "design_matrix"]

ALPHA = np.log(10.0) / 400.0  # Elo points -> natural logit


@dataclass(frozen=True)
class PairCounts:
    """Judgments aggregated by (first agent, second agent, outcome).

    i, j: int64[C] agents of each cell (i = agent a, or the LEFT agent when ``sided``); outcome: int64[C] in
    {0: j won, 1: tie, 2: i won}; count: float64[C] judgments in the cell; n_agents; sided: whether i is the left agent.
    When not sided, pairs are stored with i < j (a judgment of (j, i) is flipped), which halves the cells.
    """

    i: np.ndarray
    j: np.ndarray
    outcome: np.ndarray
    count: np.ndarray
    n_agents: int
    sided: bool

    @property
    def score(self) -> np.ndarray:
        """float64[C]: the score of agent i in each cell (0, 0.5, 1)."""
        return self.outcome * 0.5

    @property
    def total(self) -> float:
        return float(self.count.sum())


def aggregate_pairs(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int,
                    left: ArrayLike | None = None) -> PairCounts:
    """Aggregate judgments into (pair, outcome) cells, vectorised (bincount, or np.unique for very many agents).

    a, b: int64[n]; score: float64[n] in {0, 0.5, 1}; left: optional bool[n], True where a was shown on the left.
    With ``left`` the cells keep sides (i = left agent), as the position term needs.
    """
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    out = np.rint(score * 2.0).astype(np.int64)  # 2 = a won, 1 = tie, 0 = b won
    if not np.allclose(out * 0.5, score):
        raise ValueError("Bradley-Terry counts need outcomes: score must be 1.0, 0.0 or 0.5")
    if left is not None:
        left = np.asarray(left, dtype=bool).reshape(-1)
        if left.shape != a.shape:
            raise ValueError(f"left must have one entry per judgment ({a.shape[0]}), got {left.shape[0]}")
        flip = ~left
    else:
        flip = a > b
    i = np.where(flip, b, a)
    j = np.where(flip, a, b)
    out = np.where(flip, 2 - out, out)
    key = (i * n_agents + j) * 3 + out
    n_cells = n_agents * n_agents * 3
    if n_cells <= 4_000_000:
        counts = np.bincount(key, minlength=n_cells)
        cells = np.flatnonzero(counts)
        cnt = counts[cells]
    else:
        cells, cnt = np.unique(key, return_counts=True)
    pair, o = np.divmod(cells, 3)
    ci, cj = np.divmod(pair, n_agents)
    return PairCounts(ci.astype(np.int64), cj.astype(np.int64), o.astype(np.int64), cnt.astype(np.float64),
                      n_agents, left is not None)


def design_matrix(pc: PairCounts, position: bool) -> np.ndarray:
    """Dense design X: float64[C, P], logit_c = X[c] @ theta; P = K (+1 for the position term)."""
    C, K = pc.i.shape[0], pc.n_agents
    X = np.zeros((C, K + int(position)))
    rows = np.arange(C)
    X[rows, pc.i] = 1.0
    X[rows, pc.j] -= 1.0
    if position:
        X[:, K] = 1.0
    return X
