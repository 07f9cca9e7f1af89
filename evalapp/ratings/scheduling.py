"""Pair schedulers for a study: which task and which two agents to show next, and who goes on the left.

All three are pure functions of a ``SchedulerState`` (availability, coverage counts, live ratings) and a seeded rng,
returning ``[(task, left_agent, right_agent), ...]``. The web layer asks for a few at a time to fill a small queue.

* ``uniform``  - the paper's rule: a random task, then two different agents that both have videos for it; sides random.
* ``balanced`` - the least-covered agent pair first, then its least-covered task (ties: least-covered task group);
  sides counterbalanced per pair.
* ``active``   - the pair whose judgment adds the most information about the rating differences that are still
  undecided: for every target pair, the information gained about its difference (rank-one Fisher update of the BT
  covariance per candidate) weighted by phi(z / kappa) + stability, z = |R_k - R_l| / sd(R_k - R_l) of the current
  fit, so undecided pairs (what Kendall tau counts) dominate. kappa = 0.7 sharpens the focus on the least decided
  pairs; ``stability`` (0.02, only for pairs adjacent in the estimated order) keeps every neighbour in the running
  once all look decided - without it the rule starves exactly the neighbours whose gap happens to be overestimated,
  which biases the fitted spread outward and makes the 95% BT intervals cover only ~90% (docs/ratings.md).
  Every pair is a target, not only neighbours in the estimated order, and an exploration floor serves any pair whose
  count falls below ``floor`` x the mean pair count (plus a warm-up of ``warmup`` judgments per pair) - the two
  guards against BASALT's failure, where a greedy rule stops showing pairs across a misplaced group and the wrong
  order freezes (REFERENCE.md). Batches use "fantasy" covariance updates, which need no outcome.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numba
import numpy as np
from numpy.typing import ArrayLike
from scipy.special import ndtr

from ..suggest import did_you_mean
from .bradley_terry import ALPHA
from .elo import elo_win_probability, elo_win_probability_nb
from .live import LiveRatings

__all__ = ["SchedulerState", "uniform", "balanced", "active", "choose_pairs", "RULES", "get_rule"]


class SchedulerState:
    """What a scheduler may look at.

    has_video: bool[T, K], agent k has at least one video for task t; task_group: int64[T] group index per task
    (default: all one group); live: the study's ``LiveRatings`` (created without TrueSkill if not given).
    Kept up to date by ``record``: pair_task int64[K, K, T] judgments per (pair, task), symmetric;
    pair_left int64[K, K], [i, j] = times i was shown on the left against j.
    """

    def __init__(self, has_video: ArrayLike, task_group: ArrayLike | None = None, live: LiveRatings | None = None,
                 refit_every: int = 10):
        hv = np.asarray(has_video, dtype=bool)
        if hv.ndim != 2:
            raise ValueError("has_video must be bool[T, K]")
        self.has_video = hv
        T, K = hv.shape
        self.n_tasks, self.n_agents = T, K
        self.task_group = np.zeros(T, dtype=np.int64) if task_group is None else np.asarray(task_group, np.int64)
        if self.task_group.shape != (T,):
            raise ValueError(f"task_group must have one entry per task ({T})")
        self.n_groups = int(self.task_group.max()) + 1 if T else 0
        self.group_onehot = (self.task_group[None, :] == np.arange(self.n_groups)[:, None]).astype(np.int64)
        self.live = LiveRatings(K, trueskill=False, refit_every=refit_every) if live is None else live
        self.pair_task = np.zeros((K, K, T), dtype=np.int64)
        self.pair_left = np.zeros((K, K), dtype=np.int64)
        both = hv[:, :, None] & hv[:, None, :]  # (T, K, K)
        self.pair_tasks_ok = np.transpose(both, (1, 2, 0)).copy()  # (K, K, T)
        iu, ju = np.triu_indices(K, 1)
        ok = self.pair_tasks_ok[iu, ju].any(axis=1)
        self.pairs = np.stack([iu[ok], ju[ok]], axis=1)  # (m, 2) valid pairs i < j
        self.tasks_ok = hv.sum(axis=1) >= 2  # tasks with videos of at least two agents
        self.agents_of_task = [np.flatnonzero(hv[t]) for t in range(T)]
        if self.pairs.shape[0] == 0:
            raise ValueError("no task has videos of two different agents")

    @property
    def pair_counts(self) -> np.ndarray:
        """int64[m]: judgments so far for each valid pair (rows of ``pairs``)."""
        return self.pair_task[self.pairs[:, 0], self.pairs[:, 1]].sum(axis=1)

    def record(self, task: int, left: int, right: int, score_left: float) -> None:
        """A judgment came back: score_left 1.0 = left won, 0.0 = right won, 0.5 = tie."""
        self.pair_task[left, right, task] += 1
        self.pair_task[right, left, task] += 1
        self.pair_left[left, right] += 1
        self.live.add(left, right, score_left, a_left=True)

    def record_many(self, task: ArrayLike, left: ArrayLike, right: ArrayLike, score_left: ArrayLike) -> None:
        """Many judgments in order (int64[n] task, left, right; float64[n] score_left): the same end state as
        ``record`` for each, in array operations. Everything is checked before anything changes."""
        t = np.ascontiguousarray(task, dtype=np.int64).reshape(-1)
        left = np.ascontiguousarray(left, dtype=np.int64).reshape(-1)
        right = np.ascontiguousarray(right, dtype=np.int64).reshape(-1)
        if t.shape != left.shape:
            raise ValueError(f"task must have one entry per judgment ({left.shape[0]}), got {t.shape[0]}")
        if t.size and (t.min() < 0 or t.max() >= self.n_tasks):
            raise ValueError(f"task indices must lie in 0..{self.n_tasks - 1}, got {t.min()}..{t.max()}")
        self.live.replay(left, right, score_left, left=np.ones(left.shape[0], dtype=bool))
        np.add.at(self.pair_task, (left, right, t), 1)
        np.add.at(self.pair_task, (right, left, t), 1)
        np.add.at(self.pair_left, (left, right), 1)


def _pick_min(values: ArrayLike, rng: np.random.Generator) -> int:
    """Index of a minimum, ties broken at random."""
    values = np.asarray(values)
    idx = np.flatnonzero(values == values.min())
    return int(idx[int(rng.random() * idx.size)]) if idx.size > 1 else int(idx[0])


def _task_for(state: SchedulerState, i: int, j: int, pair_task: np.ndarray, rng: np.random.Generator) -> int:
    cnt = pair_task[i, j]
    # least-covered task of this pair; ties -> the group this pair has seen least; then random
    gcnt = state.group_onehot @ cnt  # (G,)
    key = np.where(state.pair_tasks_ok[i, j], cnt * 1e6 + gcnt[state.task_group], np.inf)
    return _pick_min(key, rng)


def _sides(state: SchedulerState, i: int, j: int, pair_left: np.ndarray, rng: np.random.Generator) -> tuple[int, int]:
    li, lj = pair_left[i, j], pair_left[j, i]
    if li == lj:
        return (i, j) if rng.random() < 0.5 else (j, i)
    return (i, j) if li < lj else (j, i)


def uniform(state: SchedulerState, n: int, rng: np.random.Generator) -> list[tuple[int, int, int]]:
    """The paper's rule: a uniformly random task (with >= 2 agents), two different agents with videos for it,
    sides at random."""
    tasks = np.flatnonzero(state.tasks_ok)
    out = []
    ts = tasks[rng.integers(tasks.size, size=int(n))]
    u = rng.random((int(n), 2))
    for q in range(int(n)):
        t = int(ts[q])
        agents = state.agents_of_task[t]
        x = int(u[q, 0] * agents.size)
        y = int(u[q, 1] * (agents.size - 1))
        y += y >= x  # a second, different agent, uniformly
        out.append((t, int(agents[x]), int(agents[y])))
    return out


def balanced(state: SchedulerState, n: int, rng: np.random.Generator) -> list[tuple[int, int, int]]:
    """Least-covered pair first, then its least-covered task; sides counterbalanced."""
    pair_task = state.pair_task.copy()
    pair_left = state.pair_left.copy()
    out = []
    for _ in range(int(n)):
        counts = pair_task[state.pairs[:, 0], state.pairs[:, 1]].sum(axis=1)
        e = _pick_min(counts, rng)
        out.append(_commit(state, e, pair_task, pair_left, rng))
    return out


def _commit(state: SchedulerState, e: int, pair_task: np.ndarray, pair_left: np.ndarray,
            rng: np.random.Generator) -> tuple[int, int, int]:
    i, j = (int(x) for x in state.pairs[e])
    t = _task_for(state, i, j, pair_task, rng)
    left, right = _sides(state, i, j, pair_left, rng)
    pair_task[i, j, t] += 1
    pair_task[j, i, t] += 1
    pair_left[left, right] += 1
    return (t, left, right)


def adjacent_in_order(ratings: Sequence[float] | np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """bool[m]: whether each pair (rows of ``pairs``) is adjacent in the order of ``ratings`` (float64[K])."""
    rank = np.empty(len(ratings), dtype=np.int64)
    rank[np.argsort(-np.asarray(ratings, dtype=np.float64), kind="stable")] = np.arange(len(ratings))
    return np.abs(rank[pairs[:, 0]] - rank[pairs[:, 1]]) == 1


def expected_discordance_gain(ratings: ArrayLike, cov: np.ndarray, pairs: np.ndarray, kappa: float = 1.0,
                              criterion: str = "sign", stability: float = 0.0) -> tuple[np.ndarray, float]:
    """For each candidate pair (rows of ``pairs``, int64[m, 2]), how much one more judgment of it is expected to
    lower sum_{targets} Phi(-|dR| / sd(dR)) (targets = the same pairs). ratings float64[K], cov float64[K, K]
    in Elo points. ``stability`` (sign criterion only) is added to the weight of every target that is adjacent in
    the estimated order. Returns (gain float64[m], the current expected discordance float)."""
    r = np.asarray(ratings, dtype=np.float64)
    i, j = pairs[:, 0], pairs[:, 1]
    delta = np.abs(r[i] - r[j])
    SB = cov[:, i] - cov[:, j]  # (K, m): Sigma b_e
    T = SB[i, :] - SB[j, :]  # (m_target, m_cand): c_kl' Sigma b_e
    q = np.diag(T).copy()  # b_e' Sigma b_e
    v = np.maximum(q, 1e-12)
    p = elo_win_probability(r[i], r[j])
    w = ALPHA * ALPHA * p * (1.0 - p)  # Fisher information of one judgment, per Elo point^2
    v_new = np.maximum(v[:, None] - w[None, :] * T * T / (1.0 + w * q)[None, :], 1e-12)
    now = ndtr(-delta / (kappa * np.sqrt(v)))
    if criterion == "sign":
        # phi(z) * information gained about the difference: largest for undecided pairs (z ~ 0), zero once decided
        z = delta / (kappa * np.sqrt(v))
        weight = np.exp(-0.5 * z * z) + stability * adjacent_in_order(r, pairs)
        gain = (weight[:, None] * 0.5 * np.log(v[:, None] / v_new)).sum(axis=0)
        return gain, float(now.sum())
    after = ndtr(-delta[:, None] / (kappa * np.sqrt(v_new)))
    return now.sum() - after.sum(axis=0), float(now.sum())


@numba.njit(cache=True)
def _active_kernel(r: np.ndarray, cov: np.ndarray, pi: np.ndarray, pj: np.ndarray, counts: np.ndarray, n: int,
                   floor: float, warmup: float, kappa: float, sign_criterion: bool, stab: np.ndarray,
                   u: np.ndarray):  # pragma: no cover
    """Pick n candidate indices (rows of pairs pi, pj) in sequence with fantasy updates; the compiled twin of
    ``expected_discordance_gain`` + the floor rule (the tests check they agree). stab: float64[m], the stability
    weight of each target (0 where not adjacent in the estimated order); u: float64[n] for tie-breaking."""
    m = pi.shape[0]
    K = r.shape[0]
    cov = cov.copy()
    counts = counts.astype(np.float64).copy()
    out = np.empty(n, dtype=np.int64)
    alpha2 = (math.log(10.0) / 400.0) ** 2
    v = np.empty(m)
    weight = np.empty(m)
    sb = np.empty(K)
    for step in range(n):
        cmin = counts.min()
        if cmin < warmup or cmin < floor * counts.mean():
            n_min = 0
            for e in range(m):
                if counts[e] == cmin:
                    n_min += 1
            pick = int(u[step] * n_min)
            for e in range(m):
                if counts[e] == cmin:
                    if pick == 0:
                        best = e
                        break
                    pick -= 1
        else:
            for t in range(m):
                vt = cov[pi[t], pi[t]] + cov[pj[t], pj[t]] - 2.0 * cov[pi[t], pj[t]]
                v[t] = max(vt, 1e-12)
                z = abs(r[pi[t]] - r[pj[t]]) / (kappa * math.sqrt(v[t]))
                weight[t] = math.exp(-0.5 * z * z) + stab[t] if sign_criterion else z
            best = 0
            best_gain = -1.0
            for e in range(m):
                i = pi[e]
                j = pj[e]
                for k in range(K):
                    sb[k] = cov[k, i] - cov[k, j]
                q = sb[i] - sb[j]
                p = elo_win_probability_nb(r[i], r[j])
                w = alpha2 * p * (1.0 - p)
                g = 0.0
                for t in range(m):
                    c = sb[pi[t]] - sb[pj[t]]
                    vn = max(v[t] - w * c * c / (1.0 + w * q), 1e-12)
                    if sign_criterion:
                        g += weight[t] * 0.5 * math.log(v[t] / vn)
                    else:
                        zt = weight[t]
                        zn = abs(r[pi[t]] - r[pj[t]]) / (kappa * math.sqrt(vn))
                        g += 0.5 * (math.erfc(zt / math.sqrt(2.0)) - math.erfc(zn / math.sqrt(2.0)))
                if g > best_gain * (1.0 + 1e-12):
                    best_gain = g
                    best = e
        i = pi[best]
        j = pj[best]
        p = elo_win_probability_nb(r[i], r[j])
        w = alpha2 * p * (1.0 - p)
        for k in range(K):
            sb[k] = cov[k, i] - cov[k, j]
        q = sb[i] - sb[j]
        for k in range(K):
            for h in range(K):
                cov[k, h] -= w * sb[k] * sb[h] / (1.0 + w * q)
        counts[best] += 1.0
        out[step] = best
    return out


def active(state: SchedulerState, n: int, rng: np.random.Generator, floor: float = 0.10, warmup: int = 2,
           kappa: float = 0.7, criterion: str = "sign", stability: float = 0.02) -> list[tuple[int, int, int]]:
    """Uncertainty-driven pairs with an exploration floor (module doc). floor: every pair keeps at least this
    share of the mean pair count; warmup: judgments per pair before the rule starts; kappa: scales the standard
    deviations in the criterion (< 1 focuses on the least decided pairs, > 1 hedges against an over-confident
    plug-in estimate; 0.7 measured best, docs/ratings.md); criterion: "sign" (default: phi(z)-weighted information
    about each pair's difference) or "discordance" (plug-in expected discordant pairs, which gives no credit for
    resolving a pair whose estimate is exactly tied); stability: weight every pair adjacent in the estimated order
    keeps however decided it looks, so the allocation between neighbours settles instead of starving the ones
    whose gap happens to be overestimated (which biases BT outward and makes its intervals under-cover)."""
    if criterion not in ("sign", "discordance"):
        raise ValueError(f"criterion must be 'sign' or 'discordance', got {criterion!r}")
    live = state.live
    pairs = state.pairs
    bt = np.ascontiguousarray(live.bt)
    stab = float(stability) * adjacent_in_order(bt, pairs)
    picks = _active_kernel(bt, np.ascontiguousarray(live.bt_cov), pairs[:, 0].copy(), pairs[:, 1].copy(),
                           state.pair_counts, int(n), float(floor), float(warmup), float(kappa), criterion == "sign",
                           stab, rng.random(int(n)))
    pair_task = state.pair_task.copy()
    pair_left = state.pair_left.copy()
    return [_commit(state, int(e), pair_task, pair_left, rng) for e in picks]


# The rules by name, for the simulator; the arena's registry of the schedulers a study may name
# (evalapp.arena.schedulers) serves the same names over videos.
RULES = {"uniform": uniform, "balanced": balanced, "active": active}


def get_rule(name: str) -> Callable[..., list[tuple[int, int, int]]]:
    """The rule function by name, with a "did you mean" on a typo."""
    try:
        return RULES[name]
    except KeyError:
        raise ValueError(f"unknown scheduler {name!r} (choose {', '.join(RULES)}){did_you_mean(name, RULES)}"
                         ) from None


def choose_pairs(state: SchedulerState, n: int, rng: np.random.Generator,
                 scheduler: str = "active") -> list[tuple[int, int, int]]:
    """The next ``n`` assignments as [(task, left_agent, right_agent)] from the named scheduler."""
    return get_rule(scheduler)(state, n, rng)
