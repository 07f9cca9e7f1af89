"""Online Elo exactly as the GROOT paper (appendix "Rating System"), plus bootstrap Elo over shuffled orders.

Paper: in each judgment the winner A gains K / (1 + 10^((R_A - R_B)/400)) and the loser B loses the same, K = 8;
afterwards all ratings are shifted so that VPT(bc) sits at 1500. We use the standard expected-score form
``R_a += K * (S - E_a)``, ``E_a = 1 / (1 + 10^((R_b - R_a)/400))``, which is the paper's formula for a win (S = 1) and
scores a tie as S = 0.5 for each side.

Online Elo depends on the order of the judgments (why Chatbot Arena moved to Bradley-Terry); ``bootstrap_elo``
shows how much, by re-running it over shuffled orders.

The loop over judgments is a numba kernel (a Python loop over 1e6 judgments takes seconds); ``online_elo_reference``
is the plain Python/NumPy version the tests compare against.
"""
from __future__ import annotations

import numba
import numpy as np
from numpy.typing import ArrayLike

from ._validate import check_judgments

__all__ = ["online_elo", "online_elo_reference", "elo_history", "anchor_shift", "bootstrap_elo", "elo_win_probability",
           "elo_win_probability_nb"]


def elo_win_probability(r_a: float | np.floating | np.ndarray,
                        r_b: float | np.floating | np.ndarray) -> float | np.floating | np.ndarray:
    """The Elo expected score of a against b: P(a beats b) = 1 / (1 + 10^((R_b - R_a)/400)).

    The one place the formula is written. Floats, NumPy scalars and NumPy arrays (broadcast) go in as they are, so
    each caller keeps its own arithmetic; numba kernels call ``elo_win_probability_nb``, this function compiled and
    inlined into them.
    """
    return 1.0 / (1.0 + 10.0 ** ((r_b - r_a) / 400.0))


elo_win_probability_nb = numba.njit(cache=True, inline="always")(elo_win_probability)


@numba.njit(cache=True, inline="always")
def _elo_update(ratings: np.ndarray, i: int, j: int, s: float, k: float):  # pragma: no cover - compiled
    """One judgment: the paper's update (expected-score form; a tie scores 0.5)."""
    ea = elo_win_probability_nb(ratings[i], ratings[j])
    d = k * (s - ea)
    ratings[i] += d
    ratings[j] -= d


@numba.njit(cache=True)
def _elo_kernel(a: np.ndarray, b: np.ndarray, score: np.ndarray, ratings: np.ndarray,
                k: float):  # pragma: no cover - compiled
    for t in range(a.shape[0]):
        _elo_update(ratings, a[t], b[t], score[t], k)


@numba.njit(cache=True)
def _elo_history_kernel(a: np.ndarray, b: np.ndarray, score: np.ndarray, ratings: np.ndarray, k: float,
                        out: np.ndarray):  # pragma: no cover - compiled
    for t in range(a.shape[0]):
        _elo_update(ratings, a[t], b[t], score[t], k)
        out[t, :] = ratings


@numba.njit(cache=True, parallel=True)
def _elo_orders_kernel(a: np.ndarray, b: np.ndarray, score: np.ndarray, orders: np.ndarray, init: float, k: float,
                       out: np.ndarray):  # pragma: no cover - compiled
    # orders: (R, n) int64 permutations; out: (R, n_agents); rounds are independent -> parallel over rounds.
    for r in numba.prange(orders.shape[0]):
        ratings = out[r]
        ratings[:] = init
        for s in range(orders.shape[1]):
            t = orders[r, s]
            _elo_update(ratings, a[t], b[t], score[t], k)


def online_elo(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int, k: float = 8.0,
               init: float = 1000.0) -> np.ndarray:
    """Online Elo over judgments in the order given.

    a, b: int64[n] agent indices (0..n_agents-1); score: float64[n], 1.0 = a won, 0.0 = b won, 0.5 = tie.
    Returns float64[n_agents], ratings after the last judgment (not anchored: see ``anchor_shift``).
    """
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    ratings = np.full(n_agents, float(init))
    _elo_kernel(a, b, score, ratings, float(k))
    return ratings


def online_elo_reference(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int, k: float = 8.0,
                         init: float = 1000.0) -> np.ndarray:
    """Plain-Python reference for ``online_elo`` (same contract), written in the paper's win/loss form."""
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    r = np.full(n_agents, float(init))
    for i, j, s in zip(a.tolist(), b.tolist(), score.tolist()):
        if s == 1.0:  # paper: winner i gains K / (1 + 10^((R_i - R_j)/400)) = K * P(j beats i)
            d = k * elo_win_probability(r[j], r[i])
        elif s == 0.0:  # j won: j gains K / (1 + 10^((R_j - R_i)/400)) = K * P(i beats j)
            d = -k * elo_win_probability(r[i], r[j])
        else:
            d = k * (s - elo_win_probability(r[i], r[j]))
        r[i] += d
        r[j] -= d
    return r


def elo_history(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int, k: float = 8.0,
                init: float = 1000.0) -> np.ndarray:
    """Ratings after each judgment, for the "Elo over time" plot.

    Returns float64[n, n_agents]; row t holds the ratings after judgment t (8 * n * n_agents bytes).
    """
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    ratings = np.full(n_agents, float(init))
    out = np.empty((a.shape[0], n_agents))
    _elo_history_kernel(a, b, score, ratings, float(k), out)
    return out


def anchor_shift(ratings: ArrayLike, anchor_index: int, value: float = 1500.0) -> np.ndarray:
    """Shift ratings so that agent ``anchor_index`` sits at exactly ``value``.

    ratings: float64[..., n_agents] (one rating vector, a history or bootstrap rounds); each row is shifted by its
    own constant. Returns a new array of the same shape. The anchor is exact: the anchor's entry is set to ``value``,
    not computed as x - x + value (which may differ from value by rounding).
    """
    r = np.asarray(ratings, dtype=np.float64)
    out = r - r[..., anchor_index : anchor_index + 1] + float(value)
    out[..., anchor_index] = float(value)
    return out


def bootstrap_elo(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int, rounds: int, rng: np.random.Generator,
                  k: float = 8.0, init: float = 1000.0, chunk_bytes: int = 64 << 20) -> np.ndarray:
    """Online Elo over ``rounds`` random orders of the same judgments (how order-dependent is online Elo?).

    rng: a seeded numpy Generator (the orders). Returns float64[rounds, n_agents] (not anchored).
    Rounds run in parallel in the numba kernel; orders are drawn in chunks of at most ``chunk_bytes``.
    """
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    n = a.shape[0]
    out = np.empty((int(rounds), n_agents))
    per_chunk = max(1, int(chunk_bytes // max(1, 8 * n)))
    for start in range(0, int(rounds), per_chunk):
        stop = min(int(rounds), start + per_chunk)
        orders = rng.permuted(np.broadcast_to(np.arange(n, dtype=np.int64), (stop - start, n)), axis=1)
        _elo_orders_kernel(a, b, score, np.ascontiguousarray(orders), float(init), float(k), out[start:stop])
    return out

