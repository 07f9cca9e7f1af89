"""Annotator quality: agreement on repeated judgments, position bias, gold accuracy, time per judgment.

Labels are small integers (categories), e.g. 0 = b better, 1 = tie, 2 = a better, always expressed about the same
two videos (a repeat served with sides swapped is mapped back before comparing). Pure NumPy/SciPy; the tests compare
with statsmodels and, for Krippendorff's alpha, the ``krippendorff`` package (test-only dependencies) to 1e-9.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import beta as beta_dist
from scipy.stats import norm

__all__ = ["raw_agreement", "cohens_kappa", "fleiss_kappa", "krippendorff_alpha_nominal",
           "krippendorff_alpha_pairs", "position_bias",
           "binomial_interval", "gold_accuracy", "per_annotator_gold", "ratings_table", "time_per_judgment"]


def raw_agreement(r1: ArrayLike, r2: ArrayLike) -> float:
    """Share of items on which two ratings agree. r1, r2: int64[n] labels of the same n items."""
    r1 = np.asarray(r1)
    r2 = np.asarray(r2)
    if r1.shape != r2.shape:
        raise ValueError("r1 and r2 must rate the same items")
    return float(np.mean(r1 == r2)) if r1.size else float("nan")


def cohens_kappa(r1: ArrayLike, r2: ArrayLike, n_categories: int | None = None) -> float:
    """Cohen's kappa of two raters (unweighted): (p_o - p_e) / (1 - p_e). r1, r2: int64[n] labels 0..C-1."""
    r1 = np.asarray(r1, dtype=np.int64)
    r2 = np.asarray(r2, dtype=np.int64)
    C = int(n_categories or (max(r1.max(), r2.max()) + 1))
    table = np.bincount(r1 * C + r2, minlength=C * C).reshape(C, C).astype(np.float64)
    n = table.sum()
    po = np.trace(table) / n
    pe = float(table.sum(axis=1) @ table.sum(axis=0)) / (n * n)
    return float((po - pe) / (1.0 - pe))


def ratings_table(item: ArrayLike, label: ArrayLike, n_categories: int) -> np.ndarray:
    """Counts table int64[n_items, C] from long-form (item int64[m], label int64[m]): raters per item and category."""
    item = np.asarray(item, dtype=np.int64)
    label = np.asarray(label, dtype=np.int64)
    n_items = int(item.max()) + 1
    return np.bincount(item * n_categories + label, minlength=n_items * n_categories).reshape(n_items, n_categories)


def fleiss_kappa(table: ArrayLike) -> float:
    """Fleiss' kappa. table: int[n_items, C] raters per item and category; every item has the same number of raters."""
    t = np.asarray(table, dtype=np.float64)
    n_raters = t.sum(axis=1)
    if not np.all(n_raters == n_raters[0]):
        raise ValueError("Fleiss' kappa needs the same number of ratings for every item (use Krippendorff's alpha)")
    m = n_raters[0]
    N = t.shape[0]
    p_j = t.sum(axis=0) / (N * m)
    P_i = (np.sum(t * t, axis=1) - m) / (m * (m - 1))
    p_bar = P_i.mean()
    pe = np.sum(p_j * p_j)
    return float((p_bar - pe) / (1.0 - pe))


def krippendorff_alpha_nominal(table: ArrayLike) -> float:
    """Krippendorff's alpha for nominal labels; items may have different numbers of ratings (missing data).

    table: int[n_items, C] ratings per item and category. Items with fewer than 2 ratings are not pairable and drop.
    alpha = 1 - D_o / D_e from the coincidence matrix.
    """
    t = np.asarray(table, dtype=np.float64)
    m = t.sum(axis=1)
    t = t[m >= 2]
    m = m[m >= 2]
    # coincidence matrix o_ck = sum_u n_uc (n_uk - [c == k]) / (m_u - 1)
    o = np.einsum("uc,uk,u->ck", t, t, 1.0 / (m - 1)) - np.diag((t / (m - 1)[:, None]).sum(axis=0))
    n_c = o.sum(axis=1)
    n = n_c.sum()
    d_o = (n - np.trace(o)) / n
    d_e = (n * n - np.sum(n_c * n_c)) / (n * (n - 1))
    return float(1.0 - d_o / d_e)


def krippendorff_alpha_pairs(r1: ArrayLike, r2: ArrayLike, n_categories: int) -> float:
    """Krippendorff's alpha (nominal) of paired ratings: item u rated r1[u] and r2[u] (int64[n], labels 0..C-1),
    e.g. a judgment and its repeat. NaN when every rating falls in one category (no disagreement is possible)."""
    r1 = np.asarray(r1, dtype=np.int64).reshape(-1)
    r2 = np.asarray(r2, dtype=np.int64).reshape(-1)
    if r1.shape != r2.shape:
        raise ValueError("r1 and r2 must rate the same items")
    table = np.zeros((r1.shape[0], int(n_categories)), dtype=np.int64)
    np.add.at(table, (np.arange(r1.shape[0]), r1), 1)
    np.add.at(table, (np.arange(r2.shape[0]), r2), 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return krippendorff_alpha_nominal(table)


def binomial_interval(k: int, n: int, level: float = 0.95, method: str = "wilson") -> tuple[float, float]:
    """Interval for a binomial proportion k / n: "wilson" (score interval) or "clopper-pearson" (exact)."""
    if n <= 0:
        return float("nan"), float("nan")
    alpha = 1.0 - level
    if method == "wilson":
        z = norm.isf(alpha / 2.0)
        p = k / n
        denom = 1.0 + z * z / n
        centre = (p + z * z / (2 * n)) / denom
        half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
        return float(centre - half), float(centre + half)
    if method == "clopper-pearson":
        lo = 0.0 if k == 0 else float(beta_dist.ppf(alpha / 2.0, k, n - k + 1))
        hi = 1.0 if k == n else float(beta_dist.isf(alpha / 2.0, k + 1, n - k))
        return lo, hi
    raise ValueError(f"method must be 'wilson' or 'clopper-pearson', got {method!r}")


def position_bias(left_won: ArrayLike, level: float = 0.95, method: str = "wilson") -> dict:
    """Share of decided judgments won by the LEFT video, with a binomial interval (0.5 = no bias).

    left_won: float64[n] 1.0 left won, 0.0 right won, 0.5 tie (ties are left out). Returns
    {"left": k, "decided": n, "share": k/n, "ci_low", "ci_high", "biased": interval excludes 0.5}.
    """
    s = np.asarray(left_won, dtype=np.float64)
    dec = s != 0.5
    n = int(dec.sum())
    k = int((s[dec] == 1.0).sum())
    lo, hi = binomial_interval(k, n, level, method)
    return {"left": k, "decided": n, "share": k / n if n else float("nan"), "ci_low": lo, "ci_high": hi,
            "biased": bool(n and (lo > 0.5 or hi < 0.5))}


def gold_accuracy(answer: ArrayLike, expected: ArrayLike) -> float:
    """Share of gold judgments answered as the admin expected. answer, expected: label arrays of the same length."""
    answer = np.asarray(answer)
    expected = np.asarray(expected)
    return float(np.mean(answer == expected)) if answer.size else float("nan")


def per_annotator_gold(annotator: ArrayLike, answer: ArrayLike, expected: ArrayLike, level: float = 0.95) -> dict:
    """{annotator: {"gold": n, "correct": k, "accuracy": k/n, "ci_low", "ci_high"}} (Wilson interval)."""
    annotator = np.asarray(annotator, dtype=object)
    answer = np.asarray(answer)
    expected = np.asarray(expected)
    out = {}
    for name in sorted(set(annotator.tolist()), key=str):
        m = annotator == name
        n = int(m.sum())
        k = int((answer[m] == expected[m]).sum())
        lo, hi = binomial_interval(k, n, level)
        out[name] = {"gold": n, "correct": k, "accuracy": k / n, "ci_low": lo, "ci_high": hi}
    return out


def time_per_judgment(seconds: ArrayLike, too_fast: float = 30.0) -> dict:
    """Seconds per judgment (float64[n], NaN = unknown): {"n", "median", "p10", "p90", "too_fast" (share under
    ``too_fast`` seconds: BASALT rejects answers faster than 30 s)}; None values when no time is known."""
    t = np.asarray(seconds, dtype=np.float64)
    t = t[np.isfinite(t)]
    if t.size == 0:
        return {"n": 0, "median": None, "p10": None, "p90": None, "too_fast": None}
    p10, med, p90 = np.quantile(t, [0.1, 0.5, 0.9])
    return {"n": int(t.size), "median": float(med), "p10": float(p10), "p90": float(p90),
            "too_fast": float(np.mean(t < too_fast))}
