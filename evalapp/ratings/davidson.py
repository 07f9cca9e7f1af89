"""The Davidson ties model: Bradley-Terry with a tie parameter nu, on the Elo scale, with bootstrap intervals.

Davidson (1970), "On extending the Bradley-Terry model to accommodate ties in paired comparison experiments",
JASA 65: with pi = exp(theta), theta = R * ln(10) / 400 and d = theta_i - theta_j (+ the left advantage when sided),

    P(i wins) = e^(d/2) / D,   P(tie) = nu / D,   P(j wins) = e^(-d/2) / D,   D = e^(d/2) + e^(-d/2) + nu.

Given that a judgment is decided, P(i wins) = 1 / (1 + e^-d): the ratings are on the same scale as BT's, and nu = 0
is BT without ties. Unlike "a tie is half a win", ties that happen whatever the strengths do not pull the fitted
differences towards zero: they go into nu. nu is the tie odds of two equal agents: P(tie | equal) = nu / (2 + nu).

Fitted by maximum likelihood on the same aggregated (pair, outcome) cells as BT (``aggregate_pairs``), parameters
(theta_1..K [, h], log nu), with BT's tiny ridge on theta and its mean-zero gauge; the point fit is damped Newton
from BT's start, the bootstrap (multinomial resampling of the cells, as BT's) fits all rounds at once by batched
Newton warm-started from the point fit.
"""
from __future__ import annotations

import numpy as np

from .pair_counts import ALPHA, PairCounts, design_matrix
from .newton import damped_newton

__all__ = ["fit_davidson", "bootstrap_davidson", "davidson_probabilities", "davidson_log_likelihood"]


def davidson_probabilities(d: np.ndarray, nu: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P(i wins), P(tie), P(j wins)) for logit differences d (natural units) and tie parameter nu (broadcast)."""
    d = np.asarray(d, dtype=np.float64)
    m = np.abs(d) / 2.0  # divide by e^(|d|/2) for stability
    ew = np.exp(d / 2.0 - m)
    el = np.exp(-d / 2.0 - m)
    et = nu * np.exp(-m)
    D = ew + el + et
    return ew / D, et / D, el / D


def davidson_log_likelihood(ratings: np.ndarray, nu: float, pc: PairCounts, position_effect: float = 0.0) -> float:
    """Log-likelihood (natural log) of Elo-scale ratings float64[K] and nu on aggregated counts."""
    r = np.asarray(ratings, dtype=np.float64)
    d = ALPHA * (r[pc.i] - r[pc.j] + (position_effect if pc.sided else 0.0))
    pw, pt, pl = davidson_probabilities(d, nu)
    p = np.choose(pc.outcome, [pl, pt, pw])
    return float(np.sum(pc.count * np.log(p)))


def _cells_by_pair(pc: PairCounts) -> tuple[np.ndarray, np.ndarray]:
    """Row starts of each ordered pair among the (sorted) cells, and each cell's pair row."""
    key = pc.i * pc.n_agents + pc.j
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    row = np.cumsum(np.r_[True, key[1:] != key[:-1]]) - 1
    return starts, row


def _newton(theta: np.ndarray, X: np.ndarray, n: np.ndarray, w: np.ndarray, t: np.ndarray, l2: float, K: int,
            iters: int = 50, tol: float = 1e-10, max_step: float = 2.0) -> np.ndarray:
    """Batched damped Newton on the negative log-likelihood. theta: (R, P + 1), last entry log nu; X: (C, P) pair
    design; n, w, t: (R, C) games, wins of i and ties per pair row. Returns (R, P + 1)."""
    Q = theta.shape[1]
    C, P = X.shape
    Xe = np.zeros((C, Q))
    Xe[:, :P] = X
    XX = (Xe[:, :, None] * Xe[:, None, :]).reshape(C, Q * Q)
    XE = np.zeros((C, Q, Q))
    XE[:, :P, P] = X
    XE[:, P, :P] = X
    XE = XE.reshape(C, Q * Q)
    EE = np.zeros(Q * Q)
    EE[-1] = 1.0
    reg = np.zeros((Q, Q))
    reg[:P, :P] = l2 * np.eye(P)
    reg[:K, :K] += 1.0 / K
    s_obs = (w - 0.5 * (n - t))  # sum of the statistic s = +1/2 (i won), -1/2 (j won), 0 (tie), times 2 / 2

    def grad_hess(idx: np.ndarray, th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = th[:, :P] @ X.T
        pw, pt, pl = davidson_probabilities(d, np.exp(th[:, P:]))
        nn = n[idx]
        es = 0.5 * (pw - pl)
        vs = 0.25 * (pw + pl) - es * es
        cst = -es * pt
        vt = pt * (1.0 - pt)
        g = np.empty_like(th)
        g[:, :P] = -(s_obs[idx] - nn * es) @ X
        g[:, P] = -(t[idx] - nn * pt).sum(axis=1)
        g += th @ reg
        return g, ((nn * vs) @ XX + (nn * cst) @ XE + np.outer((nn * vt).sum(axis=1), EE)).reshape(-1, Q, Q) + reg

    return damped_newton(theta, grad_hess, iters, tol, max_step)


def _pair_rows(pc: PairCounts, count: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(games, wins of i, ties) per pair row from cell counts (..., C)."""
    n = np.add.reduceat(count, starts, axis=-1)
    w = np.add.reduceat(count * (pc.outcome == 2), starts, axis=-1)
    t = np.add.reduceat(count * (pc.outcome == 1), starts, axis=-1)
    return n, w, t


def fit_davidson(pc: PairCounts, position: bool = False, l2: float = 1e-3,
                 init: np.ndarray | None = None) -> tuple[np.ndarray, float | None, float]:
    """Maximum-likelihood Davidson ratings in Elo points, mean zero.

    Returns (ratings float64[K], position effect in Elo points or None, nu). ``init``: optional start in Elo points
    (K, or K + 1 with the position term). Without any tie nu goes towards 0 (no ridge holds it).
    """
    if position and not pc.sided:
        raise ValueError("the position term needs sided counts (aggregate_pairs(..., left=...))")
    K = pc.n_agents
    X = design_matrix(pc, position)
    P = X.shape[1]
    starts, _ = _cells_by_pair(pc)
    n, w, t = _pair_rows(pc, pc.count, starts)
    theta = np.zeros((1, P + 1))
    if init is not None:
        theta[0, :P] = np.asarray(init, dtype=np.float64) * ALPHA
    # start nu at the observed tie odds of equal agents, floored so log nu stays finite without ties
    tie_share = t.sum() / max(n.sum(), 1.0)
    theta[0, P] = np.log(max(2.0 * tie_share / max(1.0 - tie_share, 1e-9), 1e-6))
    if n.size:
        theta = _newton(theta, X[starts], n[None, :], w[None, :], t[None, :], l2, K)
    th = theta[0]
    return th[:K] / ALPHA, (float(th[K] / ALPHA) if position else None), float(np.exp(th[P]))


def bootstrap_davidson(pc: PairCounts, rounds: int, rng: np.random.Generator, position: bool = False,
                       l2: float = 1e-3, point: np.ndarray | None = None, batch: int = 250) -> np.ndarray:
    """Davidson refitted on ``rounds`` multinomial resamples of the cells (total fixed, as ``bootstrap_bt``).

    ``point``: the point fit (Elo points (K [+1]), then nu). Returns float64[rounds, K (+1) + 1]: ratings (mean zero),
    the position effect when fitted, and nu last.
    """
    K = pc.n_agents
    X = design_matrix(pc, position)
    P = X.shape[1]
    total = int(round(pc.total))
    if total == 0 or rounds <= 0:
        return np.zeros((max(int(rounds), 0), P + 1))
    if point is None:
        r0, h0, nu0 = fit_davidson(pc, position, l2)
        point = np.concatenate([r0, [h0] if position else [], [nu0]])
    point = np.asarray(point, dtype=np.float64)
    theta0 = np.concatenate([point[:P] * ALPHA, [np.log(max(point[P], 1e-6))]])
    starts, _ = _cells_by_pair(pc)
    Xp = X[starts]
    pvals = pc.count / pc.count.sum()
    out = np.empty((int(rounds), P + 1))
    for start in range(0, int(rounds), batch):
        stop = min(int(rounds), start + batch)
        cnt = rng.multinomial(total, pvals, size=stop - start).astype(np.float64)
        n, w, t = _pair_rows(pc, cnt, starts)
        theta = _newton(np.repeat(theta0[None, :], stop - start, axis=0), Xp, n, w, t, l2, K)
        out[start:stop, :P] = theta[:, :P] / ALPHA
        out[start:stop, P] = np.exp(theta[:, P])
    return out
