"""Incremental ratings for a running study: each judgment is O(1) for Elo and TrueSkill and O(1) for the counts;
Bradley-Terry is refitted (warm-started K x K Newton) every ``refit_every`` judgments or on demand.

The web layer keeps one ``LiveRatings`` per study (rebuilt from the stored judgments on start, with
``LiveRatings.from_judgments``, and fed what arrives since with ``add`` or ``replay``) and the scheduler reads its BT
estimate and covariance, so ``/api/next`` never recomputes everything. Plain Python + NumPy, no database.
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ._validate import check_judgments
from .bradley_terry import fit_bt_matrix
from .elo import _elo_kernel, elo_win_probability
from .trueskill_rating import _ts_kernel, make_env, rate_1vs1_safe
import trueskill

__all__ = ["LiveRatings"]


class LiveRatings:
    """Ratings that follow judgments one at a time.

    Attributes (K = n_agents): elo float64[K] (unanchored, online, K-factor ``k``); ts_mu, ts_sigma float64[K];
    points, games float64[K, K] (points[i, j] = wins of i over j + half ties); n (judgments so far);
    left_wins, left_games: for the position share.
    """

    def __init__(self, n_agents: int, k: float = 8.0, init: float = 1000.0, refit_every: int = 25,
                 trueskill: bool = True, mu: float = 25.0, sigma: float = 25.0 / 3.0, draw_probability: float = 0.10):
        self.n_agents = int(n_agents)
        self.k = float(k)
        self.refit_every = max(1, int(refit_every))
        self.elo = np.full(self.n_agents, float(init))
        self.use_trueskill = bool(trueskill)
        self._env = make_env(mu, sigma, draw_probability=draw_probability)
        self._mp_env = None
        self._eps = float(_draw_margin(self._env))
        self.ts_mu = np.full(self.n_agents, float(mu))
        self._ts_sig2 = np.full(self.n_agents, float(sigma) ** 2)
        self.points = np.zeros((self.n_agents, self.n_agents))
        self.games = np.zeros((self.n_agents, self.n_agents))
        self.n = 0
        self.left_wins = 0.0
        self.left_games = 0
        self._bt = np.zeros(self.n_agents)
        self._cov = None
        self._fitted_at = -1

    @classmethod
    def from_judgments(cls, a: ArrayLike, b: ArrayLike, score: ArrayLike, n_agents: int, left: ArrayLike | None = None,
                       **kw) -> "LiveRatings":
        """Replay stored judgments (int64[n], int64[n], float64[n], optional bool[n] a-on-left) in order."""
        live = cls(n_agents, **kw)
        live.replay(a, b, score, left)
        return live

    @property
    def ts_sigma(self) -> np.ndarray:
        return np.sqrt(self._ts_sig2)

    def add(self, a: int, b: int, score: float, a_left: bool | None = None) -> None:
        """One judgment: a, b agent indices, score 1.0 (a won) / 0.0 / 0.5; a_left: was a shown on the left."""
        if not (0 <= a < self.n_agents and 0 <= b < self.n_agents) or a == b:
            raise ValueError(f"bad pair ({a}, {b}) for {self.n_agents} agents")
        if score not in (0.0, 0.5, 1.0):
            raise ValueError(f"score must be 1.0, 0.0 or 0.5, got {score}")
        ea = elo_win_probability(self.elo[a], self.elo[b])
        d = self.k * (score - ea)
        self.elo[a] += d
        self.elo[b] -= d
        if self.use_trueskill:
            self._ts_step(a, b, score)
        self.points[a, b] += score
        self.points[b, a] += 1.0 - score
        self.games[a, b] += 1.0
        self.games[b, a] += 1.0
        if a_left is not None:
            self.left_games += 1
            self.left_wins += score if a_left else 1.0 - score
        self.n += 1

    def replay(self, a: ArrayLike, b: ArrayLike, score: ArrayLike, left: ArrayLike | None = None) -> None:
        """Many judgments in order: the same end state as ``add`` for each, with Elo in one compiled pass.

        a, b: int64[n] agent indices; score: float64[n] of 1.0 / 0.0 / 0.5; left: optional bool[n], a shown on the
        left. Everything is checked before anything changes.
        """
        a, b, score, _ = check_judgments(a, b, score, self.n_agents)
        bad = ~((score == 0.0) | (score == 0.5) | (score == 1.0))
        if bad.any():
            raise ValueError(f"score must be 1.0, 0.0 or 0.5, got {score[np.flatnonzero(bad)[0]]}")
        lf = None if left is None else np.asarray(left, dtype=bool).reshape(-1)
        if lf is not None and lf.shape != a.shape:
            raise ValueError(f"left must have one entry per judgment ({a.shape[0]}), got {lf.shape[0]}")
        _elo_kernel(a, b, score, self.elo, self.k)
        if self.use_trueskill:
            for t in range(a.shape[0]):
                self._ts_step(int(a[t]), int(b[t]), float(score[t]))
        np.add.at(self.points, (a, b), score)
        np.add.at(self.points, (b, a), 1.0 - score)
        np.add.at(self.games, (a, b), 1.0)
        np.add.at(self.games, (b, a), 1.0)
        if lf is not None:
            self.left_games += int(a.shape[0])
            self.left_wins += float(np.where(lf, score, 1.0 - score).sum())
        self.n += int(a.shape[0])

    def _ts_step(self, a: int, b: int, score: float):
        i, j = (b, a) if score == 0.0 else (a, b)  # winner, loser (a, b on a tie)
        wi = np.array([i], dtype=np.int64)
        li = np.array([j], dtype=np.int64)
        dr = np.array([score == 0.5])
        env = self._env
        if _ts_kernel(wi, li, dr, self.ts_mu, self._ts_sig2, env.beta ** 2, env.tau ** 2, self._eps, 0) == 0:
            if self._mp_env is None:
                self._mp_env = make_env(env.mu, env.sigma, env.beta, env.tau, env.draw_probability, backend="mpmath")
            rw, rl, _ = rate_1vs1_safe(env, self._mp_env, env.create_rating(self.ts_mu[i], math.sqrt(self._ts_sig2[i])),
                                       env.create_rating(self.ts_mu[j], math.sqrt(self._ts_sig2[j])), bool(dr[0]))
            self.ts_mu[i], self._ts_sig2[i] = rw.mu, rw.sigma ** 2
            self.ts_mu[j], self._ts_sig2[j] = rl.mu, rl.sigma ** 2

    def refit(self, cold: bool = False) -> None:
        """Refit BT now (warm start from the last fit; ``cold``: from zero, so that the result depends on the
        counts only, not on when earlier fits ran: bit for bit the same in every process with the same counts)."""
        self._bt, self._cov = fit_bt_matrix(self.points, self.games, theta0=None if cold else self._bt)
        self._fitted_at = self.n

    def _maybe_refit(self):
        if self._cov is None or self.n - self._fitted_at >= self.refit_every:
            self.refit()

    @property
    def bt(self) -> np.ndarray:
        """float64[K] BT ratings (mean zero, Elo points), at most ``refit_every`` judgments stale."""
        self._maybe_refit()
        return self._bt

    @property
    def bt_cov(self) -> np.ndarray:
        """float64[K, K] covariance of ``bt`` (inverse Fisher information), Elo points^2."""
        self._maybe_refit()
        return self._cov


def _draw_margin(env: trueskill.TrueSkill) -> float:
    return trueskill.calc_draw_margin(env.draw_probability, 2, env)
