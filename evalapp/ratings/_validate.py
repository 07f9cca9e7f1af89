"""Shared input checks: every rater takes the same judgment arrays, so check them once, the same way."""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def check_judgments(a: ArrayLike, b: ArrayLike, score: ArrayLike,
                    n_agents: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Return ``(a, b, score)`` as contiguous ``int64[n], int64[n], float64[n]``.

    Raises ValueError with a message saying what is wrong (shape, range, self-play, score outside [0, 1]),
    because a silently mis-shaped array would otherwise rate the wrong agents.
    """
    a = np.ascontiguousarray(a, dtype=np.int64).reshape(-1)
    b = np.ascontiguousarray(b, dtype=np.int64).reshape(-1)
    score = np.ascontiguousarray(score, dtype=np.float64).reshape(-1)
    if not (a.shape == b.shape == score.shape):
        raise ValueError(f"a, b and score must have the same length, got {a.shape[0]}, {b.shape[0]}, {score.shape[0]}")
    n_agents = int(n_agents)
    if n_agents < 1:
        raise ValueError(f"n_agents must be >= 1, got {n_agents}")
    if a.size:
        lo = min(a.min(), b.min())
        hi = max(a.max(), b.max())
        if lo < 0 or hi >= n_agents:
            raise ValueError(f"agent indices must lie in 0..{n_agents - 1}, got {lo}..{hi}")
        if np.any(a == b):
            t = int(np.flatnonzero(a == b)[0])
            raise ValueError(f"judgment {t} compares agent {a[t]} with itself")
        if not np.all((score >= 0.0) & (score <= 1.0)):
            t = int(np.flatnonzero(~((score >= 0.0) & (score <= 1.0)))[0])
            raise ValueError(f"score must lie in [0, 1] (1 = a won, 0 = b won, 0.5 = tie), judgment {t} has {score[t]}")
    return a, b, score, n_agents
