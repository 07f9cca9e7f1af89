"""TrueSkill as the paper reports it (mu +- sigma, start N(25, (25/3)^2)), computed by the ``trueskill`` library.

Two paths, same numbers:

* ``method="library"`` calls ``TrueSkill(...).rate_1vs1`` for every judgment (ties as draws). About 300 us per
  judgment on this machine: fine for a study of thousands, ~5 minutes at a million.
* ``method="fast"`` is the same 1-vs-1 update written out in closed form in a numba kernel, using the library's own
  erfc approximation, v/w functions and draw margin, so it reproduces the library's factor-graph result to
  floating-point rounding (the tests check 1e-9 against the library on thousands of random judgments).
  For two single-player teams the library's message passing is exact in one pass, so nothing is approximated.
* ``method="auto"`` (default) uses the library up to ``AUTO_LIBRARY_MAX`` judgments and the fast path above.

Extreme upsets: the library raises FloatingPointError when its float cdf underflows (a winner far below the loser).
Both paths then redo that ONE update with the library's ``mpmath`` backend (arbitrary precision) and carry on with
floats; if even mpmath fails, that judgment leaves the ratings unchanged and is counted in ``skipped``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import trueskill
from numpy.typing import ArrayLike
from scipy.special import ndtr

from ._validate import check_judgments

__all__ = ["trueskill_ratings", "trueskill_ratings_detail", "win_probability", "make_env", "rate_1vs1_safe",
           "TrueSkillResult", "AUTO_LIBRARY_MAX"]

AUTO_LIBRARY_MAX = 2_000


@dataclass(frozen=True)
class TrueSkillResult:
    """Ratings after all judgments. mu, sigma: float64[n_agents]; skipped: int64[m] judgment indices left unrated
    (even the mpmath backend failed); mpmath_used: int64[m'] judgments rated with the mpmath backend."""

    mu: np.ndarray
    sigma: np.ndarray
    skipped: np.ndarray
    mpmath_used: np.ndarray


def make_env(mu: float = 25.0, sigma: float = 25.0 / 3.0, beta: float | None = None, tau: float | None = None,
             draw_probability: float = 0.10, backend: str | None = None) -> trueskill.TrueSkill:
    """The library environment; beta and tau default to the library's sigma/2 and sigma/100."""
    beta = sigma / 2.0 if beta is None else beta
    tau = sigma / 100.0 if tau is None else tau
    return trueskill.TrueSkill(mu=mu, sigma=sigma, beta=beta, tau=tau, draw_probability=draw_probability,
                               backend=backend)


def rate_1vs1_safe(env: trueskill.TrueSkill, mp_env: trueskill.TrueSkill, winner: trueskill.Rating,
                   loser: trueskill.Rating, drawn: bool) -> tuple[trueskill.Rating, trueskill.Rating, str]:
    """``env.rate_1vs1`` with the mpmath fallback. Returns ``(new_winner, new_loser, how)``, how in
    {"float", "mpmath", "skipped"}; ratings come back as float ``trueskill.Rating`` of ``env``."""
    try:
        rw, rl = env.rate_1vs1(winner, loser, drawn=drawn)
        return rw, rl, "float"
    except FloatingPointError:
        pass
    try:
        rw, rl = mp_env.rate_1vs1(mp_env.create_rating(winner.mu, winner.sigma),
                                  mp_env.create_rating(loser.mu, loser.sigma), drawn=drawn)
        return (env.create_rating(float(rw.mu), float(rw.sigma)), env.create_rating(float(rl.mu), float(rl.sigma)),
                "mpmath")
    except (FloatingPointError, ZeroDivisionError, ValueError):
        return winner, loser, "skipped"


# ---- the closed-form 1-vs-1 update, with the library's own numerics (trueskill/backends.py, __init__.py) ----

@numba.njit(cache=True, inline="always")
def _erfc(x: float):  # pragma: no cover - compiled; the library's Numerical Recipes erfc, verbatim
    z = abs(x)
    t = 1.0 / (1.0 + z / 2.0)
    r = t * math.exp(-z * z - 1.26551223 + t * (1.00002368 + t * (
        0.37409196 + t * (0.09678418 + t * (-0.18628806 + t * (
            0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (
                -0.82215223 + t * 0.17087277)))))))))
    return 2.0 - r if x < 0 else r


@numba.njit(cache=True, inline="always")
def _cdf(x: float):  # pragma: no cover
    return 0.5 * _erfc(-x / math.sqrt(2.0))


@numba.njit(cache=True, inline="always")
def _pdf(x: float):  # pragma: no cover
    return 1.0 / math.sqrt(2.0 * math.pi) * math.exp(-(x * x) / 2.0)


@numba.njit(cache=True)
def _ts_kernel(w_idx: np.ndarray, l_idx: np.ndarray, drawn: np.ndarray, mu: np.ndarray, sig2: np.ndarray,
               beta2: float, tau2: float, eps: float, start: int):  # pragma: no cover - compiled
    """Rate judgments start.. in order; w_idx/l_idx = winner/loser (either side on a draw). Returns the index of the
    first judgment the float numerics cannot rate (the library would raise FloatingPointError), or n when done."""
    n = w_idx.shape[0]
    for t in range(start, n):
        i = w_idx[t]
        j = l_idx[t]
        si = sig2[i] + tau2
        sj = sig2[j] + tau2
        c2 = 2.0 * beta2 + si + sj
        c = math.sqrt(c2)
        diff = (mu[i] - mu[j]) / c
        m = eps / c
        if drawn[t]:
            ad = abs(diff)
            aa = m - ad
            bb = -m - ad
            denom = _cdf(aa) - _cdf(bb)
            if denom == 0.0:
                return t
            v = (_pdf(bb) - _pdf(aa)) / denom
            w = v * v + (aa * _pdf(aa) - bb * _pdf(bb)) / denom
            if diff < 0:
                v = -v
        else:
            x = diff - m
            denom = _cdf(x)
            v = _pdf(x) / denom if denom != 0.0 else -x
            w = v * (v + x)
            if not (0.0 < w < 1.0):
                return t
        mu[i] += si / c * v
        mu[j] -= sj / c * v
        sig2[i] = si * (1.0 - si / c2 * w)
        sig2[j] = sj * (1.0 - sj / c2 * w)
    return n


def _winner_loser(a: np.ndarray, b: np.ndarray, score: np.ndarray):
    """Library convention: rate_1vs1(winner, loser, drawn). score 1 -> (a, b); 0 -> (b, a); 0.5 -> draw (a, b)."""
    drawn = score == 0.5
    b_won = score < 0.5
    w_idx = np.where(b_won, b, a)
    l_idx = np.where(b_won, a, b)
    return np.ascontiguousarray(w_idx), np.ascontiguousarray(l_idx), np.ascontiguousarray(drawn)


def trueskill_ratings_detail(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int, mu: float = 25.0,
                             sigma: float = 25.0 / 3.0,
                             beta: float | None = None, tau: float | None = None, draw_probability: float = 0.10,
                             method: str = "auto", initial: tuple | None = None) -> TrueSkillResult:
    """TrueSkill over judgments in order, with diagnostics. Same arguments as ``trueskill_ratings``."""
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    if not np.all((score == 0.0) | (score == 0.5) | (score == 1.0)):
        raise ValueError("TrueSkill needs outcomes: score must be 1.0, 0.0 or 0.5")
    if method not in ("auto", "library", "fast"):
        raise ValueError(f"method must be 'auto', 'library' or 'fast', got {method!r}")
    if method == "auto":
        method = "library" if a.shape[0] <= AUTO_LIBRARY_MAX else "fast"
    env = make_env(mu, sigma, beta, tau, draw_probability)
    mp_env = make_env(mu, sigma, beta, tau, draw_probability, backend="mpmath")
    if initial is None:
        mus = np.full(n_agents, float(mu))
        sigs = np.full(n_agents, float(sigma))
    else:
        mus = np.array(initial[0], dtype=np.float64).reshape(n_agents)
        sigs = np.array(initial[1], dtype=np.float64).reshape(n_agents)
    w_idx, l_idx, drawn = _winner_loser(a, b, score)
    skipped: list[int] = []
    mp_used: list[int] = []
    if method == "library":
        ratings = [env.create_rating(float(m), float(s)) for m, s in zip(mus, sigs)]
        for t, (i, j, d) in enumerate(zip(w_idx.tolist(), l_idx.tolist(), drawn.tolist())):
            ratings[i], ratings[j], how = rate_1vs1_safe(env, mp_env, ratings[i], ratings[j], d)
            if how == "mpmath":
                mp_used.append(t)
            elif how == "skipped":
                skipped.append(t)
        mus = np.array([r.mu for r in ratings], dtype=np.float64)
        sigs = np.array([r.sigma for r in ratings], dtype=np.float64)
    else:
        sig2 = sigs * sigs
        eps = trueskill.calc_draw_margin(env.draw_probability, 2, env)  # library: ppf((p+1)/2) * sqrt(2) * beta
        pos = 0
        n = a.shape[0]
        while pos < n:
            pos = _ts_kernel(w_idx, l_idx, drawn, mus, sig2, env.beta ** 2, env.tau ** 2, float(eps), pos)
            if pos < n:  # the float path cannot rate this one: redo it with the library (mpmath fallback)
                i, j = int(w_idx[pos]), int(l_idx[pos])
                rw, rl, how = rate_1vs1_safe(env, mp_env, env.create_rating(mus[i], math.sqrt(sig2[i])),
                                             env.create_rating(mus[j], math.sqrt(sig2[j])), bool(drawn[pos]))
                mus[i], sig2[i], mus[j], sig2[j] = rw.mu, rw.sigma ** 2, rl.mu, rl.sigma ** 2
                (mp_used if how == "mpmath" else skipped if how == "skipped" else []).append(pos)
                pos += 1
        sigs = np.sqrt(sig2)
    return TrueSkillResult(mus, sigs, np.array(skipped, dtype=np.int64), np.array(mp_used, dtype=np.int64))


def trueskill_ratings(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int, mu: float = 25.0,
                      sigma: float = 25.0 / 3.0,
                      beta: float | None = None, tau: float | None = None, draw_probability: float = 0.10,
                      method: str = "auto", initial: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """TrueSkill over judgments in order (ties as draws), every agent starting at N(mu, sigma^2).

    a, b: int64[n]; score: float64[n] in {1.0 (a won), 0.0 (b won), 0.5 (tie)}.
    beta, tau: default to the library's sigma/2 and sigma/100. method: "auto" | "library" | "fast" (module doc).
    initial: optional (mu0 float64[n_agents], sigma0 float64[n_agents]) to start from instead of (mu, sigma).
    Returns (mu float64[n_agents], sigma float64[n_agents]).
    """
    res = trueskill_ratings_detail(a, b, score, n_agents, mu, sigma, beta, tau, draw_probability, method, initial)
    return res.mu, res.sigma


def win_probability(mu_a: ArrayLike, sig_a: ArrayLike, mu_b: ArrayLike, sig_b: ArrayLike,
                    beta: float = 25.0 / 6.0) -> float | np.ndarray:
    """P(a beats b) under TrueSkill's model, Phi((mu_a - mu_b) / sqrt(2 beta^2 + sig_a^2 + sig_b^2)).

    (The library has no such function; this ignores draws, as the common recipe does.) Broadcasts over arrays.
    """
    mu_a, sig_a, mu_b, sig_b = (np.asarray(x, dtype=np.float64) for x in (mu_a, sig_a, mu_b, sig_b))
    return ndtr((mu_a - mu_b) / np.sqrt(2.0 * beta * beta + sig_a ** 2 + sig_b ** 2))
