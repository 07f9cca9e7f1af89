"""The one damped Newton driver of the batched fits (Bradley–Terry and Davidson, their bootstrap rounds at once).

Each fit supplies its gradient and Hessian; the driver takes the steps: a row's step is scaled down so that no entry
moves more than ``max_step``, and a row stops once its (scaled) largest step is at most ``tol``.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["damped_newton"]


def damped_newton(theta: np.ndarray, grad_hess: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
                  iters: int, tol: float, max_step: float) -> np.ndarray:
    """Minimise from ``theta`` (R, Q) starts, updated in place and returned. ``grad_hess(idx, th)``: the gradient
    (r, Q) and Hessian (r, Q, Q) at ``th`` = ``theta[idx]``, the rows still moving."""
    active = np.ones(theta.shape[0], dtype=bool)
    for _ in range(iters):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        th = theta[idx]
        g, H = grad_hess(idx, th)
        step = np.linalg.solve(H, g[:, :, None])[:, :, 0]
        big = np.abs(step).max(axis=1)
        scale = np.minimum(1.0, max_step / np.maximum(big, 1e-300))
        theta[idx] = th - step * scale[:, None]
        active[idx] = big * scale > tol
    return theta
