"""Glicko-2: a rating, a rating deviation (RD) and a volatility per agent, updated once per rating period.

Glickman, "Example of the Glicko-2 system" (Boston University, glicko.net/glicko/glicko2.pdf): steps 1-8, with the
Illinois algorithm of step 5 for the new volatility (the 2012+ version of the note, convergence tolerance 1e-6).
On the Glicko scale (1500, RD 350 to start); internally mu = (r - 1500) / 173.7178, phi = RD / 173.7178.

Judgments are grouped into rating periods: within a period every agent's games are rated against the opponents'
ratings as they were when the period began (the system's design: Glickman suggests periods in which each player
plays about 10-15 games). An agent without a game in a period only has its deviation grow by its volatility.
Each period is vectorised over agents (bincount sums; the volatility iteration runs for all agents at once).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validate import check_judgments

__all__ = ["Glicko2Result", "glicko2_ratings", "glicko2_period", "GLICKO_SCALE"]

GLICKO_SCALE = 173.7178  # 400 / ln 10, Glickman's constant
EPSILON = 1e-6  # step 5's convergence tolerance


@dataclass(frozen=True)
class Glicko2Result:
    """Per agent, float64[K] each: rating (Glicko scale), rd (rating deviation), volatility; periods: how many."""

    rating: np.ndarray
    rd: np.ndarray
    volatility: np.ndarray
    periods: int


def _g(phi: np.ndarray) -> np.ndarray:
    return 1.0 / np.sqrt(1.0 + 3.0 * phi * phi / (np.pi * np.pi))


def _f(x: np.ndarray, a: np.ndarray, d2: np.ndarray, p2: np.ndarray, v: np.ndarray, tau: float) -> np.ndarray:
    """Step 5's f(x); a = ln sigma^2, d2 = Delta^2, p2 = phi^2."""
    ex = np.exp(x)
    return ex * (d2 - p2 - v - ex) / (2.0 * (p2 + v + ex) ** 2) - (x - a) / (tau * tau)


def _new_volatility(sigma: np.ndarray, phi: np.ndarray, v: np.ndarray, delta: np.ndarray, tau: float) -> np.ndarray:
    """Step 5 (Illinois algorithm), for every entry at once."""
    a = np.log(sigma * sigma)
    d2 = delta * delta
    p2 = phi * phi
    A = a.copy()
    big = d2 > p2 + v
    B = np.where(big, np.log(np.where(big, d2 - p2 - v, 1.0)), a - tau)
    k = np.ones_like(a)
    down = ~big & (_f(B, a, d2, p2, v, tau) < 0)
    while down.any():  # f(a - k tau) < 0: step further down
        k[down] += 1.0
        B = np.where(down, a - k * tau, B)
        down &= _f(B, a, d2, p2, v, tau) < 0
    fA = _f(A, a, d2, p2, v, tau)
    fB = _f(B, a, d2, p2, v, tau)
    todo = np.abs(B - A) > EPSILON
    while todo.any():
        C = np.where(todo, A + (A - B) * fA / np.where(todo, fB - fA, 1.0), B)
        fC = _f(C, a, d2, p2, v, tau)
        swap = todo & (fC * fB <= 0)
        halve = todo & ~swap
        A = np.where(swap, B, A)
        fA = np.where(swap, fB, np.where(halve, fA / 2.0, fA))
        B = np.where(todo, C, B)
        fB = np.where(todo, fC, fB)
        todo = np.abs(B - A) > EPSILON
    return np.exp(A / 2.0)


def glicko2_period(rating: ArrayLike, rd: ArrayLike, volatility: ArrayLike, player: ArrayLike, opponent: ArrayLike,
                   score: ArrayLike, tau: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One rating period. rating, rd, volatility: float64[K] at the period's start; player, opponent: int64[m]
    (each game listed once per side that is to be rated: a game between i and j appears as (i, j, s) and
    (j, i, 1 - s)); score: float64[m] of ``player`` (1, 0.5, 0). Returns the new (rating, rd, volatility)."""
    r = np.asarray(rating, dtype=np.float64)
    K = r.shape[0]
    mu = (r - 1500.0) / GLICKO_SCALE
    phi = np.asarray(rd, dtype=np.float64) / GLICKO_SCALE
    sigma = np.asarray(volatility, dtype=np.float64).copy()
    p = np.asarray(player, dtype=np.int64)
    o = np.asarray(opponent, dtype=np.int64)
    s = np.asarray(score, dtype=np.float64)
    g = _g(phi[o])
    E = 1.0 / (1.0 + np.exp(-g * (mu[p] - mu[o])))
    played = np.bincount(p, minlength=K) > 0
    inv_v = np.bincount(p, weights=g * g * E * (1.0 - E), minlength=K)
    gs = np.bincount(p, weights=g * (s - E), minlength=K)
    new_mu, new_phi = mu.copy(), np.sqrt(phi * phi + sigma * sigma)  # step 6 alone for agents who did not play
    if played.any():
        v = 1.0 / inv_v[played]
        delta = v * gs[played]
        sig = _new_volatility(sigma[played], phi[played], v, delta, tau)
        phi_star = np.sqrt(phi[played] ** 2 + sig * sig)
        phi_new = 1.0 / np.sqrt(1.0 / phi_star ** 2 + 1.0 / v)
        new_mu[played] = mu[played] + phi_new * phi_new * gs[played]
        new_phi[played] = phi_new
        sigma[played] = sig
    return new_mu * GLICKO_SCALE + 1500.0, new_phi * GLICKO_SCALE, sigma


def glicko2_ratings(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int, period: ArrayLike | None = None,
                    period_size: int | None = None, tau: float = 0.5, init_rating: float = 1500.0,
                    init_rd: float = 350.0, init_volatility: float = 0.06) -> Glicko2Result:
    """Glicko-2 over judgments in judging order.

    a, b: int64[n]; score: float64[n] (1 = a won, 0 = b won, 0.5 tie); period: optional int64[n] rating period of each
    judgment (non-decreasing); else consecutive blocks of ``period_size`` judgments (default 5 K: about 10 games per
    agent a period). tau: the system constant (Glickman: 0.3..1.2; 0.5 in his example).
    """
    a, b, score, K = check_judgments(a, b, score, n_agents)
    n = a.shape[0]
    if period is None:
        size = max(1, int(period_size or 5 * K))
        period = np.arange(n) // size
    period = np.asarray(period, dtype=np.int64).reshape(-1)
    if period.shape[0] != n:
        raise ValueError(f"period must have one entry per judgment ({n}), got {period.shape[0]}")
    if n and np.any(np.diff(period) < 0):
        raise ValueError("period must be non-decreasing (judgments in judging order)")
    r = np.full(K, float(init_rating))
    rd = np.full(K, float(init_rd))
    vol = np.full(K, float(init_volatility))
    bounds = np.flatnonzero(np.r_[True, period[1:] != period[:-1], True]) if n else np.array([0])
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        pa, pb, ps = a[lo:hi], b[lo:hi], score[lo:hi]
        r, rd, vol = glicko2_period(r, rd, vol, np.r_[pa, pb], np.r_[pb, pa], np.r_[ps, 1.0 - ps], tau)
    return Glicko2Result(r, rd, vol, int(len(bounds) - 1) if n else 0)
