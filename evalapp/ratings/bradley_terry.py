"""Bradley-Terry maximum likelihood on the Elo scale, with bootstrap intervals, rank intervals and a position term.

Model: P(i beats j) = 1 / (1 + 10^((R_j - R_i - h)/400)) where h is the left/right advantage in Elo points (only when
fitted with sides; i is then the agent shown on the left). A tie counts as half a win and half a loss (FastChat).
The likelihood depends only on (ordered pair, outcome) counts, so judgments are aggregated ONCE
(``aggregate_pairs``: bincount over at most n_agents^2 * 3 cells) and every fit, bootstrap round included,
works on those few cells - that is what makes 1e6 judgments cheap.

Fitting, in natural logit units theta = R * ln(10) / 400:
  loss(theta) = -sum_c n_c [s_c log p_c + (1 - s_c) log(1 - p_c)] + l2/2 |theta|^2 + 1/(2K) (sum theta)^2
The likelihood is shift-invariant; the last term fixes the gauge at mean zero without changing any difference, and the
tiny ridge (l2, default 1e-3, a N(0, 1000) prior in logits) keeps the optimum finite when an agent won or lost everything (it moves ordinary
estimates by far less than a rating point). The point fit is L-BFGS with the analytic gradient (scipy), polished
by two Newton steps; bootstrap rounds are fitted all at once by batched Newton warm-started from the point fit
(a K-dimensional problem, so one K x K solve per round per step).

Bootstrap: multinomial resampling of the aggregated (pair, outcome) cells, ``rounds`` = 1000 and 95% by default.
Every round is anchored on its own, as Chatbot Arena's ``scale_and_offset`` does: shifted so that the anchor sits at
exactly ``anchor_value`` in that round, before the percentiles are taken. The anchor's interval is then exactly its
value and every other interval is an interval of the agent's gap to the anchor, which is the quantity an anchored
leaderboard shows. (Shifting all rounds by the point estimate's anchor instead gives intervals of the distance to
the field's mean, placed around the anchored points: on 7 agents they held the anchored truth for about 87% of
agents where 95% was claimed; docs/ratings.md.) Rank intervals come from the same rounds: an agent's rank in each
round, and the percentiles of those ranks. Percentiles are NumPy's "weibull" rule, the (R + 1)q-th order
statistics: at 200 rounds the default linear rule's narrower interval covered about one point less (docs/ratings.md).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize

from ._validate import check_judgments
from .elo import anchor_shift, elo_win_probability
from .newton import damped_newton
from .pair_counts import ALPHA, PairCounts, aggregate_pairs, design_matrix

__all__ = ["PairCounts", "aggregate_pairs", "fit_bt", "bootstrap_bt", "bt_with_intervals", "BTResult",
           "replicate_ranks", "predicted_win_matrix", "observed_win_matrix", "ALPHA", "bt_log_likelihood",
           "fit_bt_matrix", "count_matrices", "anchored_summary"]

def _loss_grad(theta: np.ndarray, X: np.ndarray, cnt: np.ndarray, s_cnt: np.ndarray, l2: float, K: int):
    z = X @ theta
    # -[s log sig(z) + (1-s) log sig(-z)] summed with weights: cnt*log(1+e^-z) + (cnt - s_cnt) * z
    loss = np.sum(cnt * np.logaddexp(0.0, -z) + (cnt - s_cnt) * z)
    p = 0.5 * (1.0 + np.tanh(0.5 * z))  # stable sigmoid
    g = X.T @ (cnt * p - s_cnt)
    sk = theta[:K].sum()
    loss += 0.5 * l2 * theta @ theta + 0.5 * sk * sk / K
    g = g + l2 * theta
    g[:K] += sk / K
    return loss, g


def bt_log_likelihood(ratings: ArrayLike, pc: PairCounts, position_effect: float = 0.0) -> float:
    """Log-likelihood (natural log) of Elo-scale ratings float64[K] (and h in Elo points) on aggregated counts."""
    r = np.asarray(ratings, dtype=np.float64)
    z = ALPHA * (r[pc.i] - r[pc.j] + (position_effect if pc.sided else 0.0))
    s = pc.score
    return float(np.sum(pc.count * (s * -np.logaddexp(0.0, -z) + (1.0 - s) * -np.logaddexp(0.0, z))))


def _newton_batch(theta: np.ndarray, X: np.ndarray, cnt: np.ndarray, s_cnt: np.ndarray, l2: float, K: int,
                  iters: int = 30, tol: float = 1e-10, max_step: float = 2.0) -> np.ndarray:
    """Batched damped Newton. theta: (R, P) start; cnt, s_cnt: (R, C). Returns (R, P)."""
    P = theta.shape[1]
    C = X.shape[0]
    # H_r = X^T diag(w_r) X: (R, P*P) = w (R, C) @ XX (C, P*P)
    XX = (X[:, :, None] * X[:, None, :]).reshape(C, P * P)
    reg = l2 * np.eye(P)
    reg[:K, :K] += 1.0 / K

    def grad_hess(idx: np.ndarray, th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z = th @ X.T  # (r, C)
        p = 0.5 * (1.0 + np.tanh(0.5 * z))
        c = cnt[idx]
        g = (c * p - s_cnt[idx]) @ X + th @ reg  # (r, P)
        return g, ((c * p * (1.0 - p)) @ XX).reshape(-1, P, P) + reg

    return damped_newton(theta, grad_hess, iters, tol, max_step)


def fit_bt(pc: PairCounts, position: bool = False, l2: float = 1e-3,
           init: ArrayLike | None = None) -> tuple[np.ndarray, float | None]:
    """Maximum-likelihood BT ratings in Elo points, mean zero (not anchored).

    Returns (ratings float64[K], position_effect float Elo points or None). ``position`` needs sided counts.
    """
    if position and not pc.sided:
        raise ValueError("the position term needs sided counts (aggregate_pairs(..., left=...))")
    K = pc.n_agents
    X = design_matrix(pc, position)
    cnt = pc.count
    s_cnt = pc.count * pc.score
    P = X.shape[1]
    x0 = np.zeros(P) if init is None else np.asarray(init, dtype=np.float64) * ALPHA
    if cnt.size:
        res = minimize(_loss_grad, x0, args=(X, cnt, s_cnt, l2, K), jac=True, method="L-BFGS-B",
                       options={"maxiter": 2000, "gtol": 1e-10, "ftol": 1e-15})
        theta = _newton_batch(res.x[None, :].copy(), X, cnt[None, :], s_cnt[None, :], l2, K, iters=3)[0]
    else:
        theta = x0
    ratings = theta[:K] / ALPHA
    return ratings, (float(theta[K] / ALPHA) if position else None)


def bootstrap_bt(pc: PairCounts, rounds: int, rng: np.random.Generator, position: bool = False,
                 l2: float = 1e-3, point: ArrayLike | None = None, batch: int = 250) -> np.ndarray:
    """BT refitted on ``rounds`` multinomial resamples of the aggregated cells (total fixed).

    Returns float64[rounds, K (+1 position term)] in Elo points, each round mean zero over the K agents.
    """
    K = pc.n_agents
    X = design_matrix(pc, position)
    total = int(round(pc.total))
    if total == 0 or rounds <= 0:
        return np.zeros((max(int(rounds), 0), X.shape[1]))
    pvals = pc.count / pc.count.sum()
    if point is None:
        r0, h0 = fit_bt(pc, position, l2)
        point = np.concatenate([r0, [h0]]) if position else r0
    theta0 = np.asarray(point, dtype=np.float64) * ALPHA
    out = np.empty((int(rounds), X.shape[1]))
    score = pc.score
    # the likelihood needs only (games, points) per ordered pair: cells of one pair are contiguous (sorted keys),
    # so sum them with reduceat and fit on <= K(K-1) pair rows instead of 3x as many cells
    pair_key = pc.i * K + pc.j
    starts = np.flatnonzero(np.r_[True, pair_key[1:] != pair_key[:-1]])
    Xp = X[starts]
    for start in range(0, int(rounds), batch):
        stop = min(int(rounds), start + batch)
        cnt = rng.multinomial(total, pvals, size=stop - start).astype(np.float64)
        n_pair = np.add.reduceat(cnt, starts, axis=1)
        s_pair = np.add.reduceat(cnt * score[None, :], starts, axis=1)
        theta = np.repeat(theta0[None, :], stop - start, axis=0)
        out[start:stop] = _newton_batch(theta, Xp, n_pair, s_pair, l2, K) / ALPHA
    return out


def replicate_ranks(boot: ArrayLike, level: float = 0.95,
                    played: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Rank intervals from bootstrap rounds: boot float64[R, K] -> (rank_low int64[K], rank_high int64[K]).

    In each round an agent's rank is 1 + the number of agents rated strictly above it (ranks do not depend on the
    anchor); rank_low (best) and rank_high (worst) are the (1 - level)/2 and 1 - (1 - level)/2 percentiles of those
    ranks over the rounds (NumPy's "inverted_cdf": a rank some round actually had). ``played``: optional bool[K];
    agents outside it are not ranked and do not take a rank from others (their entries are 0).
    """
    boot = np.atleast_2d(np.asarray(boot, dtype=np.float64))
    R, K = boot.shape
    keep = np.ones(K, dtype=bool) if played is None else np.asarray(played, dtype=bool)
    idx = np.flatnonzero(keep)
    low = np.zeros(K, dtype=np.int64)
    high = np.zeros(K, dtype=np.int64)
    if idx.size == 0 or R == 0:
        return low, high
    x = boot[:, idx]
    m = idx.size
    ranks = np.empty((R, m), dtype=np.int64)
    step = max(1, (1 << 24) // (m * m))  # rounds per chunk: at most 16 M comparisons at a time
    for start in range(0, R, step):
        part = x[start:start + step]
        ranks[start:start + step] = 1 + (part[:, None, :] > part[:, :, None]).sum(axis=2)
    q = [(1.0 - level) / 2.0, 1.0 - (1.0 - level) / 2.0]
    lo, hi = np.quantile(ranks, q, axis=0, method="inverted_cdf")
    low[idx] = lo.astype(np.int64)
    high[idx] = hi.astype(np.int64)
    return low, high


@dataclass(frozen=True)
class BTResult:
    """BT point estimates and intervals, anchored. ratings, ci_low, ci_high: float64[K] Elo points (with an anchor,
    the anchor's interval is exactly its value, the others are intervals of the gap to it); rank_low, rank_high:
    int64[K] from the rounds' ranks (0 for an agent without judgments); position_effect / position_ci: Elo points
    (None without sides); boot: float64[rounds, K], each round anchored on its own; games: int64[K]; ties: "half"
    (a tie is half a win) or "davidson" (``davidson.py``), then nu is the fitted tie parameter with its interval."""

    ratings: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    rank_low: np.ndarray
    rank_high: np.ndarray
    position_effect: float | None
    position_ci: tuple[float, float] | None
    boot: np.ndarray
    games: np.ndarray
    ties: str = "half"
    nu: float | None = None
    nu_ci: tuple[float, float] | None = None


def anchored_summary(point: np.ndarray, boot: np.ndarray, games: np.ndarray, rounds: int, level: float,
                     anchor_index: int | None, anchor_value: float) -> tuple[np.ndarray, ...]:
    """Anchor the point fit and every round on its own, then percentile intervals and rank intervals.

    point: float64[K] mean-zero ratings; boot: float64[R, K] rounds. Returns (ratings, ci_low, ci_high, rank_low,
    rank_high, anchored rounds); anchor_index None: the mean-zero gauge shifted to mean ``anchor_value``.
    """
    if anchor_index is not None:
        ratings = anchor_shift(point, anchor_index, anchor_value)
        anchored = anchor_shift(boot, anchor_index, anchor_value)
    else:
        ratings = point + anchor_value
        anchored = boot + anchor_value
    q = [(1.0 - level) / 2.0, 1.0 - (1.0 - level) / 2.0]
    if rounds > 0:
        lo, hi = np.quantile(anchored, q, axis=0, method="weibull")
        rl, rh = replicate_ranks(anchored, level, played=games > 0)
    else:
        lo, hi = ratings.copy(), ratings.copy()
        rl, rh = replicate_ranks(ratings[None, :], level, played=games > 0)
    if anchor_index is not None:  # exactly its value, not a quantile of values that are all equal to it
        lo[anchor_index] = hi[anchor_index] = anchor_value
    return ratings, lo, hi, rl, rh, anchored


def bt_with_intervals(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int,
                      rng: np.random.Generator | None = None, rounds: int = 1000,
                      level: float = 0.95, anchor_index: int | None = None, anchor_value: float = 1500.0,
                      left: ArrayLike | None = None, l2: float = 1e-3, ties: str = "half") -> BTResult:
    """Aggregate, fit, bootstrap, anchor: the whole BT column of a leaderboard in one call.

    a, b: int64[n]; score: float64[n]; left: optional bool[n] (a shown on the left) -> fits the position term.
    anchor_index: every round (and the point fit) is shifted so that this agent sits at exactly ``anchor_value``;
    None -> the mean-zero gauge shifted to mean ``anchor_value``. rng: seeded Generator (default seed 0).
    ties: "half" (BT, a tie is half a win) or "davidson" (the Davidson model: nu and its interval are returned too).
    """
    rng = np.random.default_rng(0) if rng is None else rng
    pc = aggregate_pairs(a, b, score, n_agents, left=left)
    position = left is not None
    nu = nu_ci = None
    if ties == "davidson":
        from .davidson import bootstrap_davidson, fit_davidson

        r, h, nu = fit_davidson(pc, position, l2)
        point = np.concatenate([r, [h] if position else [], [nu]])
        boot = bootstrap_davidson(pc, rounds, rng, position, l2, point=point)
        if rounds > 0:
            nlo, nhi = np.quantile(boot[:, -1], [(1.0 - level) / 2.0, 1.0 - (1.0 - level) / 2.0], method="weibull")
            nu_ci = (float(nlo), float(nhi))
    elif ties == "half":
        r, h = fit_bt(pc, position, l2)
        point = np.concatenate([r, [h]]) if position else r
        boot = bootstrap_bt(pc, rounds, rng, position, l2, point=point)
    else:
        raise ValueError(f"ties must be 'half' or 'davidson', got {ties!r}")
    games = np.bincount(pc.i, weights=pc.count, minlength=n_agents) + np.bincount(pc.j, weights=pc.count,
                                                                                    minlength=n_agents)
    ratings, lo, hi, rl, rh, anchored = anchored_summary(r, boot[:, :n_agents], games, rounds, level, anchor_index,
                                                         anchor_value)
    q = [(1.0 - level) / 2.0, 1.0 - (1.0 - level) / 2.0]
    pos_ci = None
    if position and rounds > 0:
        plo, phi = np.quantile(boot[:, n_agents], q, method="weibull")
        pos_ci = (float(plo), float(phi))
    return BTResult(ratings, lo, hi, rl, rh, h, pos_ci, anchored, games.astype(np.int64), ties, nu, nu_ci)


def predicted_win_matrix(ratings: ArrayLike) -> np.ndarray:
    """float64[K, K]: P(row beats column) from Elo-scale ratings; diagonal NaN."""
    r = np.asarray(ratings, dtype=np.float64)
    m = elo_win_probability(r[:, None], r[None, :])
    np.fill_diagonal(m, np.nan)
    return m


def observed_win_matrix(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int) -> tuple[np.ndarray, np.ndarray]:
    """Observed win rate (ties as half) of row against column, and the games behind it.

    Returns (rate float64[K, K], NaN where the pair never met; games int64[K, K], symmetric).
    """
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    K = n_agents
    games = np.bincount(a * K + b, minlength=K * K) + np.bincount(b * K + a, minlength=K * K)
    pts = np.bincount(a * K + b, weights=score, minlength=K * K) + np.bincount(b * K + a, weights=1.0 - score,
                                                                                   minlength=K * K)
    games = games.reshape(K, K)
    pts = pts.reshape(K, K)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(games > 0, pts / np.maximum(games, 1), np.nan)
    return rate, games.astype(np.int64)


def fit_bt_matrix(points: ArrayLike, games: ArrayLike, theta0: ArrayLike | None = None, l2: float = 1e-3,
                  iters: int = 50, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """BT by Newton directly on K x K count matrices (no position term): the incremental refit used by live
    ratings and the simulator, warm-started from the previous fit.

    points: float64[K, K], points[i, j] = wins of i over j + half the ties; games: float64[K, K] symmetric.
    theta0: optional float64[K] start in Elo points. Returns (ratings float64[K] Elo points, mean zero;
    cov float64[K, K], inverse Fisher information of the mean-zero ratings, Elo points^2).
    Same optimum as ``fit_bt`` on the same judgments.
    """
    points = np.asarray(points, dtype=np.float64)
    games = np.asarray(games, dtype=np.float64)
    K = games.shape[0]
    theta = np.zeros(K) if theta0 is None else np.asarray(theta0, dtype=np.float64) * ALPHA
    reg = l2 * np.eye(K) + 1.0 / K
    for _ in range(iters):
        z = theta[:, None] - theta[None, :]
        p = 0.5 * (1.0 + np.tanh(0.5 * z))
        g = (games * p - points).sum(axis=1) + reg @ theta
        w = games * p * (1.0 - p)
        H = np.diag(w.sum(axis=1)) - w + reg
        step = np.linalg.solve(H, g)
        big = np.abs(step).max()
        if big > 2.0:
            step *= 2.0 / big
        theta -= step
        if big < tol:
            break
    z = theta[:, None] - theta[None, :]
    p = 0.5 * (1.0 + np.tanh(0.5 * z))
    w = games * p * (1.0 - p)
    H = np.diag(w.sum(axis=1)) - w + reg
    P = np.eye(K) - 1.0 / K  # covariance of the mean-zero ratings (the gauge direction projected out)
    cov = P @ np.linalg.inv(H) @ P / (ALPHA * ALPHA)
    return theta / ALPHA, cov


def count_matrices(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int) -> tuple[np.ndarray, np.ndarray]:
    """(points float64[K, K], games float64[K, K]) for ``fit_bt_matrix``; vectorised bincount."""
    a, b, score, K = check_judgments(a, b, score, n_agents)
    pts = np.bincount(a * K + b, weights=score, minlength=K * K) + np.bincount(b * K + a, weights=1.0 - score,
                                                                                   minlength=K * K)
    g = np.bincount(a * K + b, minlength=K * K) + np.bincount(b * K + a, minlength=K * K)
    return pts.reshape(K, K), g.reshape(K, K).astype(np.float64)
