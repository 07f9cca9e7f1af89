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


LN10_400 = np.log(10.0) / 400.0  # Elo points -> natural logit


def elo_win_probability(r_a: float | np.floating | np.ndarray,
                        r_b: float | np.floating | np.ndarray) -> float | np.floating | np.ndarray:
    """The Elo expected score of a against b: P(a beats b) = 1 / (1 + 10^((R_b - R_a)/400)).

    The one place the formula is written, as 10^x = e^(x ln 10): within an ulp of the power, and a third of its
    cost in the numba loops over a million judgments. Floats, NumPy scalars and NumPy arrays (broadcast) go in;
    numba kernels call ``elo_win_probability_nb``, this function compiled and inlined into them.
    """
    return 1.0 / (1.0 + np.exp((r_b - r_a) * LN10_400))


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


@numba.njit(cache=True, inline="always")
def _next(state: np.ndarray) -> np.uint64:  # pragma: no cover - compiled
    """splitmix64 (Steele, Lea & Flood 2014): state uint64[1] advanced in place; a well-mixed 64-bit value."""
    state[0] += np.uint64(0x9E3779B97F4A7C15)
    z = state[0]
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@numba.njit(cache=True, inline="always")
def _below(state: np.ndarray, bound: int) -> int:  # pragma: no cover - compiled
    """A uniform integer in [0, bound), bound < 2^32: Lemire's multiply-shift with rejection (no modulo bias)."""
    ub = np.uint64(bound)
    m = (_next(state) >> np.uint64(32)) * ub
    low = m & np.uint64(0xFFFFFFFF)
    if low < ub:
        t = (np.uint64(0x100000000) - ub) % ub
        while low < t:
            m = (_next(state) >> np.uint64(32)) * ub
            low = m & np.uint64(0xFFFFFFFF)
    return np.int64(m >> np.uint64(32))


@numba.njit(cache=True)
def _shuffle_into(src: np.ndarray, seed: int, dst: np.ndarray, bucket: np.ndarray):  # pragma: no cover - compiled
    """dst = a uniformly random permutation of src, seeded. Rao-Sandelius: every item goes to one of B random
    buckets (B a power of two, ~4096 items each, so each bucket stays in the core's cache), each bucket is
    Fisher-Yates shuffled, the buckets follow each other. Independent buckets + uniform shuffles within them give a
    uniform permutation, with two sequential passes over memory instead of n random swaps across it."""
    n = src.shape[0]
    state = np.empty(1, dtype=np.uint64)
    state[0] = np.uint64(seed)
    bits = 0
    while (n >> (bits + 1)) >= 4096 and bits < 16:
        bits += 1
    B = 1 << bits
    counts = np.zeros(B + 1, dtype=np.int64)
    for i in range(n):
        g = np.int64(_next(state) >> np.uint64(64 - bits)) if bits > 0 else np.int64(0)
        bucket[i] = g
        counts[g + 1] += 1
    for g in range(B):
        counts[g + 1] += counts[g]
    pos = counts[:B].copy()
    for i in range(n):
        g = bucket[i]
        dst[pos[g]] = src[i]
        pos[g] += 1
    for g in range(B):
        lo = counts[g]
        for i in range(counts[g + 1] - 1, lo, -1):
            j = lo + _below(state, i - lo + 1)
            dst[i], dst[j] = dst[j], dst[i]


GROUP = 4  # orders run side by side in one pass: their updates are independent, so the core overlaps them


@numba.njit(cache=True)
def _order_group(code: np.ndarray, score: np.ndarray, packed: bool, sa: int, seeds: np.ndarray, init: float, k: float,
                 out: np.ndarray):  # pragma: no cover - compiled
    # packed: code[t] = (a << 17) | (b << 2) | (2 * score) in 32 bits (fewer than 2^14 agents: half the memory to
    # shuffle and read) or (a << 34) | (b << 2) | (2 * score) in 64, the judgments themselves shuffled and read front to
    # back; else code[t] = (a << 40) | (b << 20) | t and the score is read at t. One pass serves up to GROUP
    # orders: a single order is a chain of dependent updates (each waits for the last exp), several are not.
    n = code.shape[0]
    G = seeds.shape[0]
    bufs = np.empty((G, n), dtype=code.dtype)
    mb = (1 << (sa - 2)) - 1
    bucket = np.empty(n, dtype=np.uint16)
    for g in range(G):
        _shuffle_into(code, seeds[g], bufs[g], bucket)
        out[g, :] = init
    for t in range(n):
        for g in range(G):
            c = bufs[g, t]
            if packed:
                _elo_update(out[g], c >> sa, (c >> 2) & mb, (c & 3) * 0.5, k)
            else:
                _elo_update(out[g], c >> 40, (c >> 20) & 0xFFFFF, score[c & 0xFFFFF], k)


@numba.njit(cache=True)
def _elo_orders_kernel(code: np.ndarray, score: np.ndarray, packed: bool, sa: int, seeds: np.ndarray, init: float,
                       k: float,
                       out: np.ndarray):  # pragma: no cover - compiled
    # Serial: the leaderboard runs this in the web's request threads, and numba's fallback threading layer
    # (workqueue) aborts the process when two threads enter a parallel function at once.
    for r in range(0, seeds.shape[0], GROUP):
        _order_group(code, score, packed, sa, seeds[r:r + GROUP], init, k, out[r:r + GROUP])


@numba.njit(cache=True, parallel=True)
def _elo_orders_parallel(code: np.ndarray, score: np.ndarray, packed: bool, sa: int, seeds: np.ndarray, init: float,
                         k: float, out: np.ndarray):  # pragma: no cover - compiled
    for q in numba.prange((seeds.shape[0] + GROUP - 1) // GROUP):
        r = q * GROUP
        _order_group(code, score, packed, sa, seeds[r:r + GROUP], init, k, out[r:r + GROUP])


def shuffled_order(n: int, seed: int) -> np.ndarray:
    """The permutation int64[n] that ``bootstrap_elo`` uses for an order with this seed (for checking it)."""
    n = int(n)
    out = np.empty(n, dtype=np.int64)
    _shuffle_into(np.arange(n, dtype=np.int64), int(seed), out, np.empty(n, dtype=np.uint16))
    return out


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
                  k: float = 8.0, init: float = 1000.0, parallel: bool = False) -> np.ndarray:
    """Online Elo over ``rounds`` random orders of the same judgments (how order-dependent is online Elo?).

    rng: a seeded numpy Generator; it draws one seed per order (``order_seeds``), and order r is
    ``shuffled_order(n, seeds[r])``. Returns float64[rounds, n_agents] (not anchored). ``parallel``: run the orders
    on numba's threads (same numbers); only from one Python thread at a time unless numba's threading layer is
    TBB (the web's request threads keep the serial kernel).
    """
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    seeds = order_seeds(rng, rounds)
    out = np.empty((int(rounds), n_agents))
    twice = np.rint(score * 2.0)
    packed = bool(np.array_equal(twice * 0.5, score)) and n_agents < 2**30
    if packed:  # the judgments themselves are shuffled: (a, b, outcome) in one word
        code = (a << 34) | (b << 2) | twice.astype(np.int64)
        if n_agents < 2**14:
            code = ((a << 17) | (b << 2) | twice.astype(np.int64)).astype(np.int32)
    elif a.shape[0] < 2**20 and n_agents < 2**20:  # fractional scores: (a, b, index of the score)
        code = (a << 40) | (b << 20) | np.arange(a.shape[0], dtype=np.int64)
    else:
        raise ValueError("Elo over orders of fractional scores takes at most 2^20 judgments and agents")
    kernel = _elo_orders_parallel if parallel else _elo_orders_kernel
    kernel(code, score, packed, 17 if code.dtype == np.int32 else 34, seeds, float(init), float(k), out)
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
                    level: float = 0.95, parallel: bool = False) -> EloOrders:
    """The paper's online Elo rerun over ``orders`` random orders of the same judgments (``bootstrap_elo``), each
    order anchored on its own (``anchor_shift``: the anchor at exactly ``anchor_value``), then per agent the median
    and the ``level`` range. The judgments are the same in every order (shuffled, not resampled), so the spread is
    what the order alone does to online Elo. With ``orders`` = 0 the summary is the online Elo in the given order.
    ``parallel``: see ``bootstrap_elo``.
    """
    a, b, score, n_agents = check_judgments(a, b, score, n_agents)
    runs = bootstrap_elo(a, b, score, n_agents, orders, rng, k=k, parallel=parallel) if orders > 0 else online_elo(a, b, score, n_agents,
                                                                                                k=k)[None, :]
    if anchor_index is not None:
        runs = anchor_shift(runs, anchor_index, anchor_value)
    q = [(1.0 - level) / 2.0, 1.0 - (1.0 - level) / 2.0]
    low, high = np.quantile(runs, q, axis=0, method="weibull")
    median = np.median(runs, axis=0)
    if anchor_index is not None:  # exactly the anchor's value, not a quantile of values equal to it
        median[anchor_index] = low[anchor_index] = high[anchor_index] = anchor_value
    return EloOrders(median, low, high, int(orders))
