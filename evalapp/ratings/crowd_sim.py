"""A simulated crowd study with random voters: does the outlier check (:mod:`evalapp.ratings.outliers`) find them,
and does leaving them out bring the ranking back?

Each of ``annotators`` annotators judges ``per_annotator`` uniformly drawn pairs of distinct agents; a share
``random_share`` of them answer with a fair coin, the rest by Bradley-Terry from the true strengths. The *clean*
study is the same pairs with every annotator honest. Kendall tau to the truth is measured for the clean study, the
study as judged, and the study without the flagged annotators (BT fits of ``evalapp.ratings.bradley_terry``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import kendalltau

from .bradley_terry import aggregate_pairs, fit_bt
from .elo import elo_win_probability
from .outliers import consensus_outliers

__all__ = ["CrowdSimConfig", "simulate_crowd", "simulate_crowd_studies"]


@dataclass
class CrowdSimConfig:
    strengths: np.ndarray  # true Elo-scale strengths float64[K]
    annotators: int = 50
    per_annotator: int = 60
    random_share: float = 0.2
    alpha: float = 0.01  # the outlier test's false-positive rate
    min_judgments: int = 10


def _tau(a: np.ndarray, b: np.ndarray, score: np.ndarray, s: np.ndarray) -> float:
    ratings, _ = fit_bt(aggregate_pairs(a, b, score, s.shape[0]))
    return float(kendalltau(ratings, s).statistic)


def simulate_crowd(cfg: CrowdSimConfig, rng: np.random.Generator) -> dict:
    """One study: counts of random and honest annotators flagged, and the three Kendall taus."""
    s = np.asarray(cfg.strengths, dtype=np.float64)
    K, U, m = s.shape[0], int(cfg.annotators), int(cfg.per_annotator)
    n_random = int(round(cfg.random_share * U))
    is_random = np.zeros(U, dtype=bool)
    is_random[rng.choice(U, n_random, replace=False)] = True
    who = np.repeat(np.arange(U), m)
    a = rng.integers(0, K, who.size)
    b = (a + rng.integers(1, K, who.size)) % K  # a different agent
    honest = (rng.random(who.size) < elo_win_probability(s[a], s[b])).astype(np.float64)
    coin = (rng.random(who.size) < 0.5).astype(np.float64)
    score = np.where(is_random[who], coin, honest)
    res = consensus_outliers(a, b, score, who, K, U, alpha=cfg.alpha, min_judgments=cfg.min_judgments)
    flagged = res["flagged"]
    keep = ~flagged[who]
    return {"random": n_random, "honest": U - n_random, "random_flagged": int((flagged & is_random).sum()),
            "honest_flagged": int((flagged & ~is_random).sum()), "tau_clean": _tau(a, b, honest, s),
            "tau_judged": _tau(a, b, score, s), "tau_excluded": _tau(a[keep], b[keep], score[keep], s)}


def simulate_crowd_studies(cfg: CrowdSimConfig, studies: int, seed: int = 0) -> dict:
    """``studies`` independent studies (study k seeded [seed, k]): the share of random annotators flagged, the
    share of honest ones flagged (false flags), and the mean of each tau."""
    runs = [simulate_crowd(cfg, np.random.default_rng([int(seed), k])) for k in range(int(studies))]
    tot = {k: sum(r[k] for r in runs) for k in ("random", "honest", "random_flagged", "honest_flagged")}
    out = {"studies": int(studies), "annotators": int(cfg.annotators), "per_annotator": int(cfg.per_annotator),
           "random_share": float(cfg.random_share), "alpha": float(cfg.alpha),
           "random_flagged_share": tot["random_flagged"] / tot["random"] if tot["random"] else None,
           "false_flag_share": tot["honest_flagged"] / tot["honest"] if tot["honest"] else None, **tot}
    for k in ("tau_clean", "tau_judged", "tau_excluded"):
        out[k] = float(np.mean([r[k] for r in runs]))
    out["tau_gap_excluded"] = out["tau_clean"] - out["tau_excluded"]
    return out
