"""Style control: Bradley-Terry with covariates, so that a ranking is not bought with the side a video was shown on,
its length, or ending early.

Model (natural logits; a tie is half a win, as BT's):
    logit P(a beats b) = theta_a - theta_b + sum_c beta_c z_c
with z the covariates of the judgment, each written about a against b:
  - ``left``: +1 when a was shown on the left, -1 when b was (beta: the left video's advantage);
  - ``length``: (frames_a - frames_b) / (frames_a + frames_b), in [-1, 1] (Chatbot Arena's normalised difference,
    not standardised, so that beta is a property of the videos, not of this data set's spread);
  - ``ended_early``: +1 when a's video is the shorter one (it was padded to its partner's length), -1 when b's is;
  - ``difficulty``: difficulty of a's world seed minus b's (a seed's difficulty: the mean programmatic level of all
    agents' videos on it, where known). Two videos on the same seed give 0: it cannot move the odds of one pair.
The controlled ratings (theta / ALPHA, Elo points) are what is left of each agent's strength with the covariates
held at zero (the same side, the same length); Chatbot Arena's style-controlled leaderboard.

Judgments are aggregated into cells of (pair, outcome, covariate values) with every covariate taken to a grid
(``GRID``: 0.01 for the continuous ones), so that a million judgments are a few thousand cells; a covariate that
is zero in every judgment (no sides recorded, all lengths equal) is left out and named in ``not_fitted``.
The point fit is damped Newton; the bootstrap is multinomial resampling of the cells (as BT's), each round refitted
by damped Newton from the point fit (both compiled: ``style_kernel``). Every round is anchored on its own, as BT's
(``bradley_terry.anchored_summary``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validate import check_judgments
from .bradley_terry import ALPHA, anchored_summary
from .style_kernel import Groups, bootstrap_rounds, newton_fit

__all__ = ["STYLE_COVARIATES", "GRID", "StyleCounts", "StyleResult", "style_covariates", "aggregate_style",
           "fit_style", "bootstrap_style", "style_with_intervals"]

STYLE_COVARIATES = ("left", "length", "ended_early", "difficulty")
GRID = {"left": 1.0, "length": 0.01, "ended_early": 1.0, "difficulty": 0.01}


def style_covariates(n: int, left: ArrayLike | None = None, frames_a: ArrayLike | None = None,
                     frames_b: ArrayLike | None = None, difficulty_a: ArrayLike | None = None,
                     difficulty_b: ArrayLike | None = None) -> dict[str, np.ndarray]:
    """The covariates ``fit_style`` takes, from what is known about n judgments: {name: float64[n]}.

    left: bool[n], a shown on the left; frames_a, frames_b: float64[n] video lengths (NaN where unknown: 0 there);
    difficulty_a, difficulty_b: float64[n] seed difficulties of the two videos (NaN where unknown: 0 there).
    Covariates whose inputs are not given are not in the dict.
    """
    out: dict[str, np.ndarray] = {}
    if left is not None:
        out["left"] = np.where(np.asarray(left, dtype=bool).reshape(-1), 1.0, -1.0)
    if frames_a is not None and frames_b is not None:
        fa = np.asarray(frames_a, dtype=np.float64).reshape(-1)
        fb = np.asarray(frames_b, dtype=np.float64).reshape(-1)
        known = np.isfinite(fa) & np.isfinite(fb) & (fa + fb > 0)
        with np.errstate(invalid="ignore", divide="ignore"):
            out["length"] = np.where(known, (fa - fb) / np.where(known, fa + fb, 1.0), 0.0)
        out["ended_early"] = np.where(known, (fa < fb).astype(np.float64) - (fb < fa), 0.0)
    if difficulty_a is not None and difficulty_b is not None:
        d = np.asarray(difficulty_a, dtype=np.float64).reshape(-1) - np.asarray(difficulty_b, dtype=np.float64)
        out["difficulty"] = np.where(np.isfinite(d), d, 0.0)
    for name, z in out.items():
        if z.shape[0] != n:
            raise ValueError(f"covariate {name!r} must have one entry per judgment ({n}), got {z.shape[0]}")
    return out


@dataclass(frozen=True)
class StyleCounts:
    """Judgments aggregated by (a, b, outcome, covariates), a < b. i, j: int64[U]; z: float64[U, C] covariates
    about i against j; score: float64[U] of i (0, 0.5, 1); count: float64[U]; names: the C covariates;
    not_fitted: {covariate: why it was left out}."""

    i: np.ndarray
    j: np.ndarray
    z: np.ndarray
    score: np.ndarray
    count: np.ndarray
    n_agents: int
    names: tuple[str, ...]
    not_fitted: dict[str, str]


def aggregate_style(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int,
                    covariates: dict[str, ArrayLike]) -> StyleCounts:
    """Cells of (pair, outcome, covariates on ``GRID``): one integer key per judgment, one ``np.unique``."""
    a, b, score, K = check_judgments(a, b, score, n_agents)
    out = np.rint(score * 2.0).astype(np.int64)
    if not np.allclose(out * 0.5, score):
        raise ValueError("style control needs outcomes: score must be 1.0, 0.0 or 0.5")
    flip = a > b
    sign = np.where(flip, -1.0, 1.0)
    key = np.where(flip, b, a) * K + np.where(flip, a, b)
    key = key * 3 + np.where(flip, 2 - out, out)
    names, not_fitted, levels = [], {}, []
    for name, z in covariates.items():
        z = np.asarray(z, dtype=np.float64).reshape(-1)
        if z.shape != a.shape:
            raise ValueError(f"covariate {name!r} must have one entry per judgment ({a.shape[0]}), got {z.shape[0]}")
        if not np.all(np.isfinite(z)):
            raise ValueError(f"covariate {name!r} has a NaN or infinite value")
        step = GRID.get(name, 0.01)
        q = np.rint(z * sign / step).astype(np.int64)
        if not q.any():
            not_fitted[name] = "zero in every judgment (nothing to separate it from the ratings)"
            continue
        lo, width = q.min(), int(q.max() - q.min()) + 1
        if width > 1 and key.size and key.max() > np.iinfo(np.int64).max // width:
            raise ValueError(f"too many distinct covariate values to aggregate ({name!r})")
        key = key * width + (q - lo)
        names.append(name)
        levels.append((lo, width, step))
    cells, count = np.unique(key, return_counts=True)
    zs = np.empty((cells.shape[0], len(names)))
    rest = cells
    for c in range(len(names) - 1, -1, -1):
        lo, width, step = levels[c]
        rest, q = np.divmod(rest, width)
        zs[:, c] = (q + lo) * step
    pair, o = np.divmod(rest, 3)
    ci, cj = np.divmod(pair, K)
    return StyleCounts(ci.astype(np.int64), cj.astype(np.int64), zs, o * 0.5, count.astype(np.float64), K,
                       tuple(names), not_fitted)


def _groups(sc: StyleCounts) -> Groups:
    return Groups(sc.i, sc.j, sc.z, sc.score, sc.count)


def fit_style(sc: StyleCounts, l2: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """(controlled ratings float64[K] Elo points, mean zero; coefficients float64[C] in natural logits)."""
    K = sc.n_agents
    theta = np.zeros(K + sc.z.shape[1])
    if sc.count.size:
        theta = newton_fit(_groups(sc), K, theta, l2)
    return theta[:K] / ALPHA, theta[K:]


def bootstrap_style(sc: StyleCounts, rounds: int, rng: np.random.Generator, l2: float = 1e-3,
                    point: tuple[np.ndarray, np.ndarray] | None = None, parallel: bool = False) -> np.ndarray:
    """Style-controlled BT on ``rounds`` multinomial resamples of the cells, each refitted by damped Newton from the
    point fit. Returns float64[rounds, K + C]: ratings (Elo points, each round mean zero) then coefficients
    (logits). ``parallel``: the rounds on every core (not from the web's request threads: see elo.bootstrap_elo)."""
    K = sc.n_agents
    P = K + sc.z.shape[1]
    if sc.count.sum() == 0 or rounds <= 0:
        return np.zeros((max(int(rounds), 0), P))
    r0, c0 = fit_style(sc, l2) if point is None else point
    theta0 = np.concatenate([np.asarray(r0) * ALPHA, np.asarray(c0)])
    out = bootstrap_rounds(_groups(sc), K, theta0, rng, int(rounds), l2, parallel)
    out[:, :K] /= ALPHA
    return out


@dataclass(frozen=True)
class StyleResult:
    """Style-controlled BT, anchored like ``BTResult``: ratings, ci_low, ci_high float64[K] (Elo points);
    rank_low, rank_high int64[K]; names: fitted covariates; coef float64[C] (logits) with coef_ci float64[C, 2];
    not_fitted: {covariate: why}; boot: float64[rounds, K] anchored; games int64[K]; cells: aggregated cells."""

    ratings: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    rank_low: np.ndarray
    rank_high: np.ndarray
    names: tuple[str, ...]
    coef: np.ndarray
    coef_ci: np.ndarray
    not_fitted: dict[str, str]
    boot: np.ndarray
    games: np.ndarray
    cells: int


def style_with_intervals(a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int,
                         covariates: dict[str, ArrayLike], rng: np.random.Generator | None = None,
                         rounds: int = 1000, level: float = 0.95, anchor_index: int | None = None,
                         anchor_value: float = 1500.0, l2: float = 1e-3, parallel: bool = False) -> StyleResult:
    """Aggregate, fit, bootstrap, anchor: the style-controlled column of a leaderboard in one call (``parallel``:
    see ``bootstrap_style``)."""
    rng = np.random.default_rng(0) if rng is None else rng
    sc = aggregate_style(a, b, score, n_agents, covariates)
    r, coef = fit_style(sc, l2)
    boot = bootstrap_style(sc, rounds, rng, l2, point=(r, coef), parallel=parallel)
    K = n_agents
    games = (np.bincount(sc.i, weights=sc.count, minlength=K) + np.bincount(sc.j, weights=sc.count, minlength=K))
    ratings, lo, hi, rl, rh, anchored = anchored_summary(r, boot[:, :K], games, rounds, level, anchor_index,
                                                         anchor_value)
    q = [(1.0 - level) / 2.0, 1.0 - (1.0 - level) / 2.0]
    if rounds > 0 and coef.size:
        coef_ci = np.quantile(boot[:, K:], q, axis=0, method="weibull").T
    else:
        coef_ci = np.stack([coef, coef], axis=1)
    return StyleResult(ratings, lo, hi, rl, rh, sc.names, coef, coef_ci, sc.not_fitted, anchored,
                       games.astype(np.int64), int(sc.count.size))
