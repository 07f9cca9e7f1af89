"""Simulated studies with known truth: judgments drawn from known Bradley-Terry strengths, through the real
scheduler (``scheduling``), the real live ratings (``LiveRatings``) and the real BT + bootstrap code.

Annotator model per judgment: with probability ``position_bias`` the annotator answers "left" whatever the videos;
otherwise with probability ``annotator_noise`` a random side; otherwise the BT outcome
P(left wins) = 1 / (1 + 10^((s_right - s_left)/400)). Forced choice (the paper's protocol): no ties.

Studies run in batches of ``batch`` judgments (the web's precomputed queue): the scheduler picks a batch, outcomes are
drawn, BT is refitted once (warm-started Newton), and Kendall tau to the truth is recorded at that checkpoint.
"Judgments needed" is the first checkpoint from which tau >= ``tau_target`` at EVERY later checkpoint up to the
horizon (reach AND hold); a study that is below the target at the horizon failed (None).

Coverage is that of the anchored leaderboard: the final 95% BT intervals (every bootstrap round anchored at
``anchor_value`` on agent ``anchor``) against the anchored truth (true strengths shifted so the anchor sits at its
value), counted over the non-anchor agents (the anchor's interval is its value by construction).
"""
from __future__ import annotations

import multiprocessing as mp
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import kendalltau

from .bradley_terry import bt_with_intervals
from .elo import anchor_shift, elo_win_probability
from .minimums import PROVISIONAL_JUDGMENTS, PROVISIONAL_WIDTH, provisional
from .scheduling import SchedulerState, get_rule

__all__ = ["SimConfig", "StudyResult", "simulate_study", "simulate_studies", "compare_schedulers", "strengths_between",
           "reach_and_hold", "run_studies", "needed_ratios", "sim_anchor", "stability"]


def strengths_between(top: float, bottom: float, k: int) -> np.ndarray:
    """k equally spaced Elo strengths from top down to bottom: float64[k]."""
    return np.linspace(float(top), float(bottom), int(k))


@dataclass
class SimConfig:
    """One simulated study. strengths: true Elo-scale strengths float64[K]."""

    strengths: np.ndarray
    judgments: int = 3000            # horizon: judgments per study
    scheduler: str = "uniform"
    n_tasks: int = 30                # tasks, spread over n_groups groups (all agents have videos for all)
    n_groups: int = 6
    annotator_noise: float = 0.0     # chance of a random answer
    position_bias: float = 0.0       # extra chance of answering "left"
    batch: int = 10                  # queue size = judgments between BT refits = checkpoint spacing
    tau_target: float = 0.9
    bootstrap: int = 1000            # rounds for the final BT intervals (0: skip intervals)
    level: float = 0.95
    anchor: int | None = None        # agent pinned at anchor_value in the coverage check; None: the middle one (K // 2)
    anchor_value: float = 1500.0
    scheduler_options: dict = field(default_factory=dict)
    provisional_judgments: int = PROVISIONAL_JUDGMENTS  # the stability rule checked in the summary
    provisional_width: float = PROVISIONAL_WIDTH


@dataclass
class StudyResult:
    """checkpoints int64[c] (judgments so far), taus float64[c]; needed: judgments to reach and hold the target
    (None = failed); final_tau (scipy kendalltau of the final BT fit vs truth); covered bool[K - 1] (the anchored
    truth inside the final anchored 95% BT interval, for each non-anchor agent in order); anchor: the anchor's index;
    bt, ci_low, ci_high float64[K] (anchored; without a bootstrap, bt is the live fit, mean zero)."""

    checkpoints: np.ndarray
    taus: np.ndarray
    needed: int | None
    final_tau: float
    covered: np.ndarray | None
    bt: np.ndarray
    ci_low: np.ndarray | None
    ci_high: np.ndarray | None
    left_share: float
    anchor: int = 0
    games: np.ndarray | None = None  # int64[K] judgments of each agent
    truth: np.ndarray | None = None  # float64[K] the anchored truth the intervals are checked against


def _tau_fast(est: np.ndarray, truth_sign: np.ndarray, iu: np.ndarray, ju: np.ndarray) -> float:
    """Kendall tau (no ties in the truth) from the sign of estimated differences; equals scipy's tau-b there."""
    d = np.sign(est[iu] - est[ju])
    return float(np.mean(d * truth_sign))


def reach_and_hold(checkpoints: Sequence[int] | np.ndarray, taus: ArrayLike, target: float = 0.9) -> int | None:
    """First checkpoint from which every later tau >= target; None if the last one is below."""
    ok = np.asarray(taus) >= target
    if ok.size == 0 or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return int(checkpoints[0] if bad.size == 0 else checkpoints[bad[-1] + 1])


def simulate_study(cfg: SimConfig, rng: np.random.Generator) -> StudyResult:
    """Run one study (module doc)."""
    s = np.asarray(cfg.strengths, dtype=np.float64)
    K = s.shape[0]
    anchor = sim_anchor(cfg)
    T = int(cfg.n_tasks)
    state = SchedulerState(np.ones((T, K), dtype=bool), np.arange(T) % max(1, int(cfg.n_groups)),
                           refit_every=cfg.batch)
    sched = get_rule(cfg.scheduler)
    iu, ju = np.triu_indices(K, 1)
    truth_sign = np.sign(s[iu] - s[ju])
    n_batches = -(-int(cfg.judgments) // int(cfg.batch))
    A = np.empty(n_batches * cfg.batch, dtype=np.int64)
    B = np.empty_like(A)
    S = np.empty(n_batches * cfg.batch)
    checkpoints = np.empty(n_batches, dtype=np.int64)
    taus = np.empty(n_batches)
    pos = 0
    for c in range(n_batches):
        m = min(int(cfg.batch), int(cfg.judgments) - pos)
        picks = sched(state, m, rng, **cfg.scheduler_options)
        left = np.array([p[1] for p in picks], dtype=np.int64)
        right = np.array([p[2] for p in picks], dtype=np.int64)
        p_left = elo_win_probability(s[left], s[right])
        u = rng.random(m)
        coin = rng.random(m) < 0.5
        bt_win = rng.random(m) < p_left
        left_won = np.where(u < cfg.position_bias, True,
                            np.where(u < cfg.position_bias + cfg.annotator_noise, coin, bt_win))
        score = left_won.astype(np.float64)
        for q, (t, lt, rt) in enumerate(picks):
            state.record(t, lt, rt, score[q])
        A[pos:pos + m], B[pos:pos + m], S[pos:pos + m] = left, right, score
        pos += m
        state.live.refit()
        checkpoints[c] = pos
        taus[c] = _tau_fast(state.live.bt, truth_sign, iu, ju)
    A, B, S = A[:pos], B[:pos], S[:pos]
    final = state.live.bt
    final_tau = float(kendalltau(final, s).statistic)
    covered = lo = hi = None
    bt = final
    if cfg.bootstrap > 0:
        res = bt_with_intervals(A, B, S, K, rng=rng, rounds=cfg.bootstrap, level=cfg.level, anchor_index=anchor,
                                anchor_value=cfg.anchor_value)
        truth = anchor_shift(s, anchor, cfg.anchor_value)
        bt, lo, hi = res.ratings, res.ci_low, res.ci_high
        covered = np.delete((lo <= truth) & (truth <= hi), anchor)
    games = np.bincount(A, minlength=K) + np.bincount(B, minlength=K)
    return StudyResult(checkpoints, taus, reach_and_hold(checkpoints, taus, cfg.tau_target), final_tau, covered,
                       bt, lo, hi, float(S.mean()) if pos else float("nan"), anchor, games,
                       anchor_shift(s, anchor, cfg.anchor_value))


def sim_anchor(cfg: SimConfig) -> int:
    """The anchor's index: ``cfg.anchor``, or the middle agent (K // 2) when None; checked against K."""
    K = len(cfg.strengths)
    anchor = K // 2 if cfg.anchor is None else int(cfg.anchor)
    if not 0 <= anchor < K:
        raise ValueError(f"anchor must be an agent index in 0..{K - 1}, got {anchor}")
    return anchor


def stability(results: list[StudyResult], judgments: int = PROVISIONAL_JUDGMENTS,
              width: float = PROVISIONAL_WIDTH) -> dict | None:
    """How the stability rule (provisional until >= ``judgments`` judgments and an interval narrower than ``width``)
    sorts the non-anchor agents of finished studies: the share marked provisional, and for the agents it calls
    stable the coverage of the anchored truth by their intervals and the 95th percentile of |error| (Elo)."""
    stable_cov, stable_err, n_prov, n_all = [], [], 0, 0
    for r in results:
        if r.ci_low is None or r.games is None:
            return None
        for k in range(len(r.bt)):
            if k == r.anchor:
                continue
            n_all += 1
            if provisional(r.games[k], r.ci_low[k], r.ci_high[k], False, judgments, width):
                n_prov += 1
                continue
            stable_cov.append(r.ci_low[k] <= r.truth[k] <= r.ci_high[k])
            stable_err.append(abs(r.bt[k] - r.truth[k]))
    return {"judgments": int(judgments), "width": float(width),
            "provisional_share": n_prov / n_all if n_all else None, "stable_agents": len(stable_cov),
            "stable_coverage": float(np.mean(stable_cov)) if stable_cov else None,
            "stable_error_p95": float(np.quantile(stable_err, 0.95)) if stable_err else None}


def _summary(results: list[StudyResult], horizon: int) -> dict:
    needed = np.array([np.inf if r.needed is None else r.needed for r in results], dtype=np.float64)
    ok = np.isfinite(needed)
    cov = [r.covered for r in results if r.covered is not None]
    return {
        "studies": len(results),
        "reached_and_held": int(ok.sum()),
        "failed": int((~ok).sum()),
        # failures count as "more than the horizon" in the quantiles (reported as None when the quantile is one)
        "needed_median": _q(needed, 0.5),
        "needed_p90": _q(needed, 0.9),
        "needed": [None if not np.isfinite(x) else int(x) for x in needed],
        "final_tau_mean": float(np.mean([r.final_tau for r in results])),
        # of the non-anchor agents' anchored intervals (the anchor's is its value by construction)
        "coverage": float(np.mean(np.concatenate(cov))) if cov else None,
        "anchor": results[0].anchor if results else None,
        "left_share_mean": float(np.mean([r.left_share for r in results])),
        "horizon": int(horizon),
    }


def _q(x: ArrayLike, q: float) -> float | None:
    v = float(np.quantile(x, q, method="higher"))
    return None if not np.isfinite(v) else v


def _run_one(args: tuple[SimConfig, int, int]) -> StudyResult:
    cfg, seed, m = args
    return simulate_study(cfg, np.random.default_rng([int(seed), int(m)]))


def run_studies(cfg: SimConfig, studies: int, seed: int = 0, workers: int = 1) -> list[StudyResult]:
    """``studies`` independent studies, study m seeded [seed, m], in order. ``workers`` > 1 runs them in that many
    processes; each study owns its seed, so the results are the same for any number of workers."""
    jobs = [(cfg, int(seed), m) for m in range(int(studies))]
    if int(workers) <= 1 or len(jobs) <= 1:
        return [_run_one(j) for j in jobs]
    # spawn, not fork: a forked child would inherit numba's threading state from a parent that may have rendered
    with ProcessPoolExecutor(max_workers=int(workers), mp_context=mp.get_context("spawn")) as pool:
        return list(pool.map(_run_one, jobs, chunksize=max(1, len(jobs) // (8 * int(workers)))))


def simulate_studies(cfg: SimConfig, studies: int, seed: int = 0, workers: int = 1,
                     extra_widths: Sequence[float] = ()) -> dict:
    """``studies`` independent studies (study m uses seed [seed, m]); returns a JSON-ready summary. ``workers``:
    processes to spread the studies over (the summary does not depend on it). ``extra_widths``: further interval
    widths of the stability rule to check on the same studies ("stability_more")."""
    results = run_studies(cfg, studies, seed, workers)
    out = _summary(results, cfg.judgments)
    out["stability"] = stability(results, cfg.provisional_judgments, cfg.provisional_width)
    if extra_widths:
        out["stability_more"] = [stability(results, cfg.provisional_judgments, w) for w in extra_widths]
    out["config"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(cfg).items()}
    return out


def compare_schedulers(strengths: ArrayLike, studies: int, judgments: int, seed: int = 0,
                       schedulers: Sequence[str] = ("uniform", "active"),
                       workers: int = 1, **cfg_kw) -> dict:
    """Run the same number of studies per scheduler (study m seeded [seed, m] for each) and compare with the first:
    ratios of median and 90th-percentile judgments needed, and studies where the first succeeded but another failed.
    """
    out = {"schedulers": {}}
    for name in schedulers:
        cfg = SimConfig(strengths=np.asarray(strengths, dtype=np.float64), judgments=judgments, scheduler=name,
                        **cfg_kw)
        out["schedulers"][name] = simulate_studies(cfg, studies, seed, workers)
    base = out["schedulers"][schedulers[0]]
    for name in schedulers[1:]:
        out["schedulers"][name].update(needed_ratios(base["needed"], out["schedulers"][name]["needed"]))
    return out


def needed_ratios(base_needed: Sequence[int | None], needed: Sequence[int | None]) -> dict:
    """Compare two schedulers' "judgments needed" lists (one entry per study, same seeds, None = failed):
    ratio_median and ratio_p90 (this / base, failures counted as above the horizon; None when a quantile is a
    failure) and fails_where_baseline_succeeds."""
    def q(x: Sequence[int | None], p: float) -> float | None:
        return _q(np.array([np.inf if v is None else v for v in x], dtype=np.float64), p)
    out = {}
    for key, p in (("ratio_median", 0.5), ("ratio_p90", 0.9)):
        b, c = q(base_needed, p), q(needed, p)
        out[key] = c / b if c is not None and b else None
    out["fails_where_baseline_succeeds"] = int(sum(1 for x, y in zip(base_needed, needed)
                                                   if x is not None and y is None))
    return out
