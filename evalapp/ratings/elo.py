"""Online Elo exactly as the GROOT paper (appendix "Rating System"), plus bootstrap Elo over shuffled orders.

Paper: in each judgment the winner A gains K / (1 + 10^((R_A - R_B)/400)) and the loser B loses the same, K = 8;
afterwards all ratings are shifted so that VPT(bc) sits at 1500. We use the standard expected-score form
``R_a += K * (S - E_a)``, ``E_a = 1 / (1 + 10^((R_b - R_a)/400))``, which is the paper's formula for a win (S = 1) and
scores a tie as S = 0.5 for each side.

Online Elo depends on the order of the judgments (why Chatbot Arena moved to Bradley-Terry; with K = 8 especially,
"Elo Uncovered", arXiv 2311.17295); ``bootstrap_elo`` shows how much, by re-running it over shuffled orders of the
same judgments, and ``elo_over_orders`` summarises those runs (median and 95% range) for the leaderboard, beside the
paper's number.

The loop over judgments is a numba kernel (a Python loop over 1e6 judgments takes seconds); ``online_elo_reference``
is the plain Python/NumPy version the tests compare against.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike

from ._validate import check_judgments

__all__ = ["online_elo", "online_elo_reference", "elo_history", "anchor_shift", "bootstrap_elo", "elo_win_probability",
           "elo_win_probability_nb", "elo_over_orders", "EloOrders", "shuffled_order", "order_seeds"]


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


@numba.njit(cache=True)
def _shuffled(n: int, seed: int) -> np.ndarray:  # pragma: no cover - compiled
    # Fisher-Yates with numba's own generator, seeded per order: no (orders x n) index array is ever allocated
    np.random.seed(seed)
    p = np.arange(n)
    for i in range(n - 1, 0, -1):
        j = np.random.randint(0, i + 1)
        p[i], p[j] = p[j], p[i]
    return p


@numba.njit(cache=True)
def _elo_orders_kernel(ab: np.ndarray, score: np.ndarray, seeds: np.ndarray, init: float, k: float,
                       out: np.ndarray):  # pragma: no cover - compiled
    # ab: int64[n], (a << 32) | b, so a random read touches one array instead of two; out: (R, n_agents).
    # Serial on purpose: the leaderboard runs this in the web's request threads, and numba's fallback threading
    # layer (workqueue) aborts the process when two threads enter a parallel function at once.
    for r in range(seeds.shape[0]):
        order = _shuffled(ab.shape[0], seeds[r])
        ratings = out[r]
        ratings[:] = init
        for t in order:
            c = ab[t]
            _elo_update(ratings, c >> 32, c & 0xFFFFFFFF, score[t], k)


def shuffled_order(n: int, seed: int) -> np.ndarray:
    """The permutation int64[n] that ``bootstrap_elo`` uses for an order with this seed (for checking it)."""
    return _shuffled(int(n), int(seed))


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
                  k: float = 8.0, init: float = 1000.0) -> np.ndarray:
    """Online Elo over ``rounds`` random orders of the same judgments (how order-dependent is online Elo?).

    rng: a seeded numpy Generator; it draws one seed per order (``order_seeds``), and order r is
    ``shuffled_order(n, seeds[r])``. Returns float64[rounds, n_agents] (not anchored).
    """
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    seeds = order_seeds(rng, rounds)
    out = np.empty((int(rounds), n_agents))
    _elo_orders_kernel((a << 32) | b, score, seeds, float(init), float(k), out)
    return out


def order_seeds(rng: np.random.Generator, rounds: int) -> np.ndarray:
    """int64[rounds] seeds of the orders, drawn from ``rng`` (numba's generator takes 32-bit seeds)."""
    return rng.integers(0, 2**32, size=int(rounds), dtype=np.int64)


@dataclass(frozen=True)
class EloOrders:
    """Online Elo over random orders of the same judgments, summarised per agent (float64[K] each):
    median, low, high (the (1 - level)/2 and 1 - (1 - level)/2 percentiles, NumPy's "weibull"); orders: how many."""

    median: np.ndarray
    low: np.ndarray
    high: np.ndarray
    orders: int


def elo_over_orders(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int, rng: np.random.Generator,
                    orders: int = 100, k: float = 8.0, anchor_index: int | None = None, anchor_value: float = 1500.0,
                    level: float = 0.95) -> EloOrders:
    """The paper's online Elo rerun over ``orders`` random orders of the same judgments (``bootstrap_elo``), each
    order anchored on its own (``anchor_shift``: the anchor at exactly ``anchor_value``), then per agent the median
    and the ``level`` range. The judgments are the same in every order (shuffled, not resampled), so the spread is
    what the order alone does to online Elo. With ``orders`` = 0 the summary is the online Elo in the given order.
    """
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    runs = bootstrap_elo(a, b, score, n_agents, orders, rng, k=k) if orders > 0 else online_elo(a, b, score, n_agents,
                                                                                                k=k)[None, :]
    if anchor_index is not None:
        runs = anchor_shift(runs, anchor_index, anchor_value)
    q = [(1.0 - level) / 2.0, 1.0 - (1.0 - level) / 2.0]
    low, high = np.quantile(runs, q, axis=0, method="weibull")
    median = np.median(runs, axis=0)
    if anchor_index is not None:  # exactly the anchor's value, not a quantile of values equal to it
        median[anchor_index] = low[anchor_index] = high[anchor_index] = anchor_value
    return EloOrders(median, low, high, int(orders))
