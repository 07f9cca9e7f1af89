"""The compiled core of style-controlled BT: its damped Newton fit on the cells' sparse design, and the bootstrap
(a multinomial resample of the cells, then a refit) round by round.

Why compiled: a million judgments are ~60,000 cells of (pair, outcome, covariates); NumPy's dense design (cells x
(agents + covariates)) made each Newton iteration of 64 rounds ~200 MFLOP and numpy.random.multinomial drew the
resamples at 5 ms a round: 11 s for 1000 rounds, where issue 33 asks 2 s. Here a cell's logit is theta_i - theta_j
plus its covariate row's share, the three outcomes of one (pair, covariates) share one logit, and the rounds can
run in parallel (1.4 s: docs/ratings.md).

Cells are grouped: a *group* is one (i, j, z) with its logit; a *cell* is a group and an outcome (score of i: 0,
0.5, 1) with its count. A round's uniforms come from the caller's generator, so a round's draw is the same whichever
thread runs it.
"""
from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def _grad_hess(theta: np.ndarray, gi: np.ndarray, gj: np.ndarray, z: np.ndarray, n: np.ndarray, s: np.ndarray,
               K: int, l2: float, g: np.ndarray, H: np.ndarray) -> None:  # pragma: no cover - compiled
    """Gradient g[P] and Hessian H[P, P] of the penalised negative log-likelihood at theta (P = K + C)."""
    C = z.shape[1]
    P = K + C
    g[:] = 0.0
    H[:] = 0.0
    for q in range(gi.shape[0]):
        nq = n[q]
        if nq == 0.0:
            continue
        i = gi[q]
        j = gj[q]
        eta = theta[i] - theta[j]
        for c in range(C):
            eta += theta[K + c] * z[q, c]
        p = 1.0 / (1.0 + np.exp(-eta))
        r = nq * p - s[q]
        w = nq * p * (1.0 - p)
        g[i] += r
        g[j] -= r
        H[i, i] += w
        H[j, j] += w
        H[i, j] -= w
        H[j, i] -= w
        for c in range(C):
            zc = z[q, c]
            g[K + c] += r * zc
            wz = w * zc
            H[i, K + c] += wz
            H[j, K + c] -= wz
            for d in range(c, C):
                H[K + c, K + d] += wz * z[q, d]
    for a in range(K):
        for c in range(C):
            H[K + c, a] = H[a, K + c]
    for c in range(C):
        for d in range(c):
            H[K + c, K + d] = H[K + d, K + c]
    # the penalty: l2 on every parameter, and the ratings' mean-zero gauge (1/K) 11^T on the rating block
    mean = 0.0
    for a in range(K):
        mean += theta[a]
    mean /= K
    for a in range(P):
        g[a] += l2 * theta[a]
        H[a, a] += l2
    for a in range(K):
        g[a] += mean
        for b in range(K):
            H[a, b] += 1.0 / K


@numba.njit(cache=True)
def _newton(theta: np.ndarray, gi: np.ndarray, gj: np.ndarray, z: np.ndarray, n: np.ndarray, s: np.ndarray, K: int,
            l2: float, iters: int, tol: float, max_step: float) -> bool:  # pragma: no cover - compiled
    """Damped Newton from theta (updated in place): a step is scaled so no entry moves more than max_step; stops
    once the largest (scaled) step is at most tol. Returns whether it stopped so."""
    P = theta.shape[0]
    g = np.empty(P)
    H = np.empty((P, P))
    for _ in range(iters):
        _grad_hess(theta, gi, gj, z, n, s, K, l2, g, H)
        step = np.linalg.solve(H, g)
        big = np.abs(step).max()
        scale = min(1.0, max_step / max(big, 1e-300))
        theta -= step * scale
        if big * scale <= tol:
            return True
    return False


# The resample. A multinomial draw of N over the cells, exactly, at a few ns a cell: independent Poisson counts of
# mean f * N * p (inverted from tables, one uniform a cell) are, given their sum S, a multinomial draw of S; adding
# N - S independent draws from p (Walker's alias table, one uniform each) makes it a multinomial draw of N. f keeps S
# below N: S > N (about 1e-9 a round) or a round needing more uniforms than it was given falls back to conditional
# binomials, seeded by the round.
MARGIN_SD = 6.0


def poisson_scale(total: int) -> float:
    """f: the Poisson means are f * count, so their sum exceeds ``total`` only MARGIN_SD standard deviations out."""
    return max(0.0, 1.0 - MARGIN_SD / np.sqrt(max(total, 1)))


def uniforms_per_round(cells: int, total: int) -> int:
    """One uniform per cell, and enough for the N - S additions of all but ~1e-9 of the rounds."""
    f = poisson_scale(total)
    return int(cells + np.ceil((1.0 - f) * total + MARGIN_SD * np.sqrt(max(total, 1)))) + 16


@numba.njit(cache=True)
def poisson_tables(lams: np.ndarray) -> tuple:  # pragma: no cover - compiled
    """For each mean: its CDF over [lo, lo + size) (the mass outside is below 1e-20) and a guide table (the first
    index whose CDF reaches t / size), flattened: (lo, start, size) per mean, cdf, guide."""
    m = lams.shape[0]
    lo = np.empty(m, np.int64)
    start = np.empty(m, np.int64)
    size = np.empty(m, np.int64)
    total = 0
    for t in range(m):
        lam = lams[t]
        sd = np.sqrt(lam)
        lo[t] = max(0, int(np.floor(lam - 12.0 * sd - 12.0)))
        size[t] = int(np.ceil(lam + 12.0 * sd + 12.0)) - lo[t] + 1
        start[t] = total
        total += size[t]
    cdf = np.empty(total)
    guide = np.empty(total, np.int64)
    for t in range(m):
        lam, a, L = lams[t], start[t], size[t]
        acc = 0.0
        for k in range(L):
            x = lo[t] + k
            acc += np.exp(x * np.log(lam) - lam - math.lgamma(x + 1.0)) if lam > 0.0 else (1.0 if x == 0 else 0.0)
            cdf[a + k] = acc
        for k in range(L):
            cdf[a + k] /= acc
        cdf[a + L - 1] = 1.0
        k = 0
        for g in range(L):
            while cdf[a + k] < g / L:
                k += 1
            guide[a + g] = k
    return lo, start, size, cdf, guide


@numba.njit(cache=True)
def alias_table(p: np.ndarray) -> tuple:  # pragma: no cover - compiled
    """Walker's alias table of p (Vose's construction): draw u, i = floor(u * n); i if frac < prob[i] else alias[i]."""
    n = p.shape[0]
    prob = p * n
    alias = np.arange(n)
    small = np.empty(n, np.int64)
    large = np.empty(n, np.int64)
    ns = nl = 0
    for i in range(n):
        if prob[i] < 1.0:
            small[ns] = i
            ns += 1
        else:
            large[nl] = i
            nl += 1
    while ns and nl:
        ns -= 1
        s = small[ns]
        g = large[nl - 1]
        alias[s] = g
        prob[g] -= 1.0 - prob[s]
        if prob[g] < 1.0:
            nl -= 1
            small[ns] = g
            ns += 1
    for i in range(ns):
        prob[small[i]] = 1.0
    for i in range(nl):
        prob[large[i]] = 1.0
    return prob, alias


@numba.njit(cache=True)
def _resample(u: np.ndarray, seed: int, total: int, lo: np.ndarray, start: np.ndarray, size: np.ndarray,
              cdf: np.ndarray, guide: np.ndarray, prob: np.ndarray, alias: np.ndarray, p: np.ndarray,
              rest: np.ndarray, cell_group: np.ndarray, cell_score: np.ndarray, n: np.ndarray,
              s: np.ndarray) -> None:  # pragma: no cover - compiled
    """One multinomial draw of ``total`` over the cells, summed into the groups: n[group] judgments, s[group] their
    score of i. u: this round's uniforms (``uniforms_per_round``)."""
    U = p.shape[0]
    n[:] = 0.0
    s[:] = 0.0
    S = 0
    for k in range(U):
        L = size[k]
        a = start[k]
        v = u[k]
        j = guide[a + min(int(v * L), L - 1)]
        while cdf[a + j] < v:
            j += 1
        c = lo[k] + j
        if c:
            S += c
            q = cell_group[k]
            n[q] += c
            s[q] += c * cell_score[k]
    need = total - S
    if 0 <= need <= u.shape[0] - U:
        for m in range(need):
            w = u[U + m] * U
            i = min(int(w), U - 1)
            k = i if w - i < prob[i] else alias[i]
            q = cell_group[k]
            n[q] += 1.0
            s[q] += cell_score[k]
        return
    # the rare round: conditional binomials
    n[:] = 0.0
    s[:] = 0.0
    np.random.seed(seed)
    left = total
    for k in range(U):
        share = p[k] / rest[k] if rest[k] > 0.0 else 1.0
        c = 0 if left <= 0 else (left if share >= 1.0 else np.random.binomial(left, share))
        left -= c
        q = cell_group[k]
        n[q] += c
        s[q] += c * cell_score[k]


@numba.njit(cache=True)
def _chord(theta: np.ndarray, seg: np.ndarray, gi: np.ndarray, gj: np.ndarray, zrow: np.ndarray, zrows: np.ndarray,
           n: np.ndarray, s: np.ndarray, K: int, l2: float, Hinv: np.ndarray, iters: int,
           tol: float) -> bool:  # pragma: no cover - compiled
    """Chord iterations from theta (in place): Newton steps with one fixed inverse Hessian (the point fit's; a
    resample's differs from it by O(1/sqrt(n))), so an iteration is a gradient only. Returns whether they settled.

    Groups are sorted by pair (``seg``: each pair's first group, and the end), and their covariates take few
    distinct values (``zrows``; group q has row ``zrow[q]``): an iteration computes each row's share of the logit
    once, and sums the residuals by pair and by row before they meet the covariates."""
    C = zrows.shape[1]
    R = zrows.shape[0]
    P = K + C
    g = np.empty(P)
    zb = np.empty(R)
    rz = np.empty(R)
    last = np.inf
    prev_rate = 0.0
    for _ in range(iters):
        g[:] = 0.0
        rz[:] = 0.0
        for m in range(R):
            acc = 0.0
            for c in range(C):
                acc += theta[K + c] * zrows[m, c]
            zb[m] = acc
        for t in range(seg.shape[0] - 1):
            a, b = seg[t], seg[t + 1]
            i = gi[a]
            j = gj[a]
            d = theta[i] - theta[j]
            rsum = 0.0
            for q in range(a, b):
                nq = n[q]
                if nq == 0.0:
                    continue
                m = zrow[q]
                r = nq / (1.0 + np.exp(-(d + zb[m]))) - s[q]
                rsum += r
                rz[m] += r
            g[i] += rsum
            g[j] -= rsum
        for m in range(R):
            for c in range(C):
                g[K + c] += rz[m] * zrows[m, c]
        mean = 0.0
        for a in range(K):
            mean += theta[a]
        mean /= K
        for a in range(P):
            g[a] += l2 * theta[a] + (mean if a < K else 0.0)
        big = 0.0
        step = Hinv @ g
        for a in range(P):
            theta[a] -= step[a]
            big = max(big, abs(step[a]))
        # Stop once the distance left is within tol: for a contraction at rate rho it is at most
        # big * rho / (1 - rho) (the simplified-Newton test of Hairer & Wanner, IV.8), rho the larger of the last two
        # step ratios (the first step, from the point fit, says little about the rate: no test before the third).
        rate = big / last
        rho = max(rate, prev_rate)
        if big <= tol or (0.0 < prev_rate and rho < 1.0 and big * rho / (1.0 - rho) <= tol):
            return True
        prev_rate = rate
        last = big
    return False


@numba.njit(cache=True)
def _round(u: np.ndarray, seed: int, draw: tuple, fit: tuple, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """One bootstrap round into out: draw the resample (``draw``: the Resampler's arrays and the cells' groups and
    scores), then refit from theta0 (``fit``: the groups and the fit's settings)."""
    total, lo, start, size, cdf, guide, prob, alias, p, rest, cell_group, cell_score = draw
    seg, gi, gj, z, zrow, zrows, K, l2, theta0, Hinv, tol, max_step = fit
    G = gi.shape[0]
    n = np.empty(G)
    s = np.empty(G)
    _resample(u, seed, total, lo, start, size, cdf, guide, prob, alias, p, rest, cell_group, cell_score, n, s)
    out[:] = theta0
    if not _chord(out, seg, gi, gj, zrow, zrows, n, s, K, l2, Hinv, 30, tol):
        out[:] = theta0  # a small or separated resample: full damped Newton
        _newton(out, gi, gj, z, n, s, K, l2, 100, tol, max_step)


@numba.njit(cache=True)
def _rounds(u: np.ndarray, seeds: np.ndarray, draw: tuple, fit: tuple,
            out: np.ndarray) -> None:  # pragma: no cover - compiled
    # Serial: the leaderboard runs this in the web's request threads (see elo._elo_orders_kernel for why)
    for r in range(seeds.shape[0]):
        _round(u[r], seeds[r], draw, fit, out[r])


@numba.njit(cache=True, parallel=True)
def _rounds_parallel(u: np.ndarray, seeds: np.ndarray, draw: tuple, fit: tuple,
                     out: np.ndarray) -> None:  # pragma: no cover - compiled
    for r in numba.prange(seeds.shape[0]):
        _round(u[r], seeds[r], draw, fit, out[r])


class Groups:
    """Cells (i, j, z, score, count) grouped by (i, j, z), sorted by pair: gi, gj int64[G], z float64[G, C] (the
    distinct rows of z: zrows float64[R, C], group q's zrow[q]); n, s
    float64[G] (the judgments and their score of i); seg int64[pairs + 1], each pair's first group; cell_group
    int64[U], cell_score float64[U], count float64[U] per cell."""

    def __init__(self, i: np.ndarray, j: np.ndarray, z: np.ndarray, score: np.ndarray, count: np.ndarray) -> None:
        # one integer key per cell: the pair, then each covariate's rank among its values (a row-wise np.unique of
        # the floats took 0.1 s on a million judgments' cells)
        K = int(max(i.max(), j.max())) + 1 if i.size else 1
        key = i.astype(np.int64) * K + j
        for c in range(z.shape[1]):
            values, rank = np.unique(z[:, c], return_inverse=True)
            key = key * values.shape[0] + rank.reshape(-1)
        first, inverse = np.unique(key, return_index=True, return_inverse=True)[1:]
        inverse = inverse.reshape(-1)
        self.gi = np.ascontiguousarray(i[first], dtype=np.int64)
        self.gj = np.ascontiguousarray(j[first], dtype=np.int64)
        self.z = np.ascontiguousarray(z[first], dtype=np.float64)
        zrows, zrow = np.unique(self.z, axis=0, return_inverse=True)
        self.zrows, self.zrow = np.ascontiguousarray(zrows), np.ascontiguousarray(zrow.reshape(-1), dtype=np.int64)
        # cells in group order, so a round's draw adds into its groups in turn (the multinomial does not care)
        order = np.argsort(inverse, kind="stable")
        self.cell_group = np.ascontiguousarray(inverse[order], dtype=np.int64)
        self.cell_score = np.ascontiguousarray(score[order], dtype=np.float64)
        self.count = np.ascontiguousarray(count[order], dtype=np.float64)
        G = first.shape[0]
        new_pair = np.flatnonzero((np.diff(self.gi) != 0) | (np.diff(self.gj) != 0)) + 1
        self.seg = np.concatenate([[0], new_pair, [G]]).astype(np.int64)  # the keys sort the groups by pair
        self.n = np.bincount(self.cell_group, weights=self.count, minlength=G)
        self.s = np.bincount(self.cell_group, weights=self.count * self.cell_score, minlength=G)


def newton_fit(groups: Groups, K: int, theta: np.ndarray, l2: float, iters: int = 100, tol: float = 1e-10,
               max_step: float = 2.0) -> np.ndarray:
    """The penalised maximum-likelihood (ratings in logits, then coefficients) from ``theta``: float64[K + C]."""
    theta = np.array(theta, dtype=np.float64)
    _newton(theta, groups.gi, groups.gj, groups.z, groups.n, groups.s, K, l2, iters, tol, max_step)
    return theta


class Resampler:
    """What every round's draw over these cells needs, built once: the Poisson tables of each cell's mean, the alias
    table of p, and p's tail sums for the rare fallback."""

    def __init__(self, count: np.ndarray) -> None:
        self.total = int(round(count.sum()))
        self.p = count / count.sum()
        self.rest = np.cumsum(self.p[::-1])[::-1].copy()
        f = poisson_scale(self.total)
        distinct, table = np.unique(count, return_inverse=True)  # one table per distinct count
        lo, start, size, self.cdf, self.guide = poisson_tables(distinct * f)
        # each cell's own (lo, start, size): read in turn, not looked up through its table's number
        table = table.reshape(-1)
        self.lo, self.start, self.size = lo[table], start[table], size[table]
        self.prob, self.alias = alias_table(self.p)
        self.per_round = uniforms_per_round(count.shape[0], self.total)

    def args(self) -> tuple:
        return (self.total, self.lo, self.start, self.size, self.cdf, self.guide, self.prob, self.alias,
                self.p, self.rest)


def bootstrap_rounds(groups: Groups, K: int, theta0: np.ndarray, rng: np.random.Generator, rounds: int, l2: float,
                     parallel: bool, tol: float = 1e-7, max_step: float = 2.0, batch: int = 64) -> np.ndarray:
    """One refit per round, each on its own multinomial resample of the cells, from theta0: float64[R, K + C]. The
    uniforms come from ``rng`` a batch of rounds at a time, so a round's draw does not depend on the threads."""
    res = Resampler(groups.count)
    theta0 = np.asarray(theta0, dtype=np.float64)
    g, H = np.empty(theta0.shape[0]), np.empty((theta0.shape[0], theta0.shape[0]))
    _grad_hess(theta0, groups.gi, groups.gj, groups.z, groups.n, groups.s, int(K), float(l2), g, H)
    Hinv = np.linalg.inv(H)
    out = np.empty((int(rounds), theta0.shape[0]))
    kernel = _rounds_parallel if parallel else _rounds
    buf = np.empty((min(int(rounds), batch), res.per_round))  # one buffer: fresh pages cost 4x the draws
    for a in range(0, int(rounds), batch):
        b = min(int(rounds), a + batch)
        u = buf[:b - a]
        rng.random(out=u)
        seeds = rng.integers(0, 2**32, b - a, dtype=np.uint32)
        kernel(u, seeds, res.args() + (groups.cell_group, groups.cell_score),
               (groups.seg, groups.gi, groups.gj, groups.z, groups.zrow, groups.zrows, int(K), float(l2), theta0,
                Hinv, float(tol), float(max_step)), out[a:b])
    return out


def resample_counts(count: np.ndarray, rng: np.random.Generator, rounds: int) -> np.ndarray:
    """The cell counts int64[rounds, U] that ``bootstrap_rounds`` would draw over cells of these counts (the draw
    alone, for checking it against the multinomial)."""
    count = np.asarray(count, dtype=np.float64)
    res = Resampler(count)
    U = count.shape[0]
    cell_group = np.arange(U, dtype=np.int64)
    out = np.empty((int(rounds), U), np.int64)
    n, s = np.empty(U), np.empty(U)
    for r in range(int(rounds)):
        u = rng.random(res.per_round)
        seed = rng.integers(0, 2**32, dtype=np.uint32)
        _resample(u, seed, *res.args(), cell_group, np.zeros(U), n, s)
        out[r] = n
    return out
