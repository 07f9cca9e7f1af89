"""Outlier annotators: does each annotator agree with the consensus of the others as often as the consensus itself
predicts? Pure NumPy/SciPy arrays in and out.

The test, per annotator u: fit Bradley-Terry on every judgment but u's (leave-one-annotator-out), and for each of u's
decided judgments let p be the consensus probability that the agent u chose beats the other. u *agrees* when the
agent chosen is the one the consensus favours. If u judges like the consensus (each vote drawn with the consensus
probabilities), the number of agreements is Poisson-binomial with success probabilities m = max(p, 1 - p); u is
flagged when the lower tail P(agreements <= observed) (normal approximation with continuity correction) is below
``alpha``, so ``alpha`` is the test's false-positive rate for an annotator who judges like the others (lower still
when the consensus itself is diluted by random voters, which pulls every m toward 1/2). A random voter agrees half
the time, so they fall ever further below the expectation as they judge more pairs.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import norm

from .bradley_terry import aggregate_pairs, fit_bt
from .elo import elo_win_probability

__all__ = ["consensus_outliers", "shared_pair_agreement"]


def consensus_outliers(a: ArrayLike, b: ArrayLike, score: ArrayLike, annotator: ArrayLike, n_agents: int,
                       n_annotators: int, alpha: float = 0.01, min_judgments: int = 10) -> dict[str, np.ndarray]:
    """The consensus-agreement test for every annotator (module doc).

    a, b: int64[n] agents; score: float64[n] (1 = a won, 0 = b won, 0.5 = tie: left out of the test);
    annotator: int64[n] in 0..U-1. Returns float64/int64/bool arrays of length U: ``decided`` (judgments tested),
    ``agree`` (those agreeing with the leave-one-out consensus), ``expected`` (sum of m), ``agreement``
    (agree / decided), ``expected_agreement``, ``z``, ``p`` (lower-tail p-value) and ``flagged``
    (p < alpha and decided >= min_judgments; NaN p where too few).
    """
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    score = np.asarray(score, dtype=np.float64)
    who = np.asarray(annotator, dtype=np.int64)
    U = int(n_annotators)
    out = {k: np.zeros(U) for k in ("decided", "agree", "expected", "var")}
    decided = score != 0.5
    for u in range(U):
        mine = who == u
        if not np.any(mine & decided):
            continue
        others = ~mine
        ratings, _ = fit_bt(aggregate_pairs(a[others], b[others], score[others], n_agents))
        sel = mine & decided
        p_a = elo_win_probability(ratings[a[sel]], ratings[b[sel]])  # consensus P(a beats b)
        clear = np.abs(p_a - 0.5) > 1e-9  # no favourite: nothing to agree with
        chose_a = score[sel] == 1.0
        agree = np.where(p_a > 0.5, chose_a, ~chose_a)[clear]
        m = np.maximum(p_a, 1 - p_a)[clear]
        out["decided"][u] = clear.sum()
        out["agree"][u] = agree.sum()
        out["expected"][u] = m.sum()
        out["var"][u] = (m * (1 - m)).sum()
    n = out["decided"]
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (out["agree"] + 0.5 - out["expected"]) / np.sqrt(out["var"])
        p = np.where(n >= max(1, int(min_judgments)), norm.cdf(z), np.nan)
        agreement = np.where(n > 0, out["agree"] / n, np.nan)
        expected_agreement = np.where(n > 0, out["expected"] / n, np.nan)
    flagged = np.nan_to_num(p, nan=1.0) < float(alpha)
    return {"decided": n.astype(np.int64), "agree": out["agree"].astype(np.int64), "expected": out["expected"],
            "agreement": agreement, "expected_agreement": expected_agreement, "z": z, "p": p, "flagged": flagged}


def shared_pair_agreement(item: ArrayLike, label: ArrayLike, annotator: ArrayLike,
                          n_annotators: int) -> tuple[np.ndarray, np.ndarray]:
    """Agreement with the other annotators on shared items: for each annotator, how many of their judgments are of
    an item (a pair of videos) that others judged too, and the share of those on which their label equals the
    others' majority label (ties of the majority count as half). item, label, annotator: int64[n].
    Returns (shared int64[U], agreement float64[U], NaN where none shared)."""
    item = np.asarray(item, dtype=np.int64)
    label = np.asarray(label, dtype=np.int64)
    who = np.asarray(annotator, dtype=np.int64)
    U = int(n_annotators)
    shared = np.zeros(U, dtype=np.int64)
    hits = np.zeros(U)
    if item.size == 0:
        return shared, np.full(U, np.nan)
    C = int(label.max()) + 1
    _, inv = np.unique(item, return_inverse=True)
    table = np.zeros((inv.max() + 1, C))
    np.add.at(table, (inv, label), 1)
    for k in range(item.size):
        rest = table[inv[k]].copy()
        rest[label[k]] -= 1
        if rest.sum() <= 0:
            continue
        top = np.flatnonzero(rest == rest.max())
        shared[who[k]] += 1
        hits[who[k]] += (label[k] in top) / top.size
    with np.errstate(divide="ignore", invalid="ignore"):
        return shared, np.where(shared > 0, hits / shared, np.nan)
