"""Ratings at scale: 1,000,000 judgments among 20 agents (10% ties).

Prints seconds and peak memory for online Elo, TrueSkill, one Bradley-Terry fit, BT with 1000 bootstrap rounds and
the Elo over 100 random orders (on the first --elo-orders-n judgments, extrapolated: 100 passes over 10^6 judgments
take about a minute).
Targets (issue 6): BT + 1000 bootstrap <= 0.5 s, Elo <= 1 s, TrueSkill <= 60 s, peak memory <= 300 MB.

Each line gives wall seconds (the target) and CPU seconds of this process (all threads; a check when the machine is
shared). Peak memory: tracemalloc's peak of NumPy/Python allocations made during the step (NumPy reports its buffers to
tracemalloc), plus the process's max RSS (resource.getrusage) at the end, which includes the interpreter, NumPy,
SciPy and numba themselves. Timings exclude numba compilation (a warm-up call on 1000 judgments runs first).

    .venv/bin/python benchmarks/ratings.py [--n 1000000] [--agents 20] [--trueskill-library-n 20000]
        [--elo-orders 100] [--elo-orders-n 10000]
"""
from __future__ import annotations

import argparse
import resource
import time
import tracemalloc

import numpy as np

from evalapp.ratings.bradley_terry import aggregate_pairs, bootstrap_bt, fit_bt
from evalapp.ratings.elo import elo_over_orders, online_elo
from evalapp.ratings.trueskill_rating import trueskill_ratings


def make_judgments(n, K, rng):
    strength = np.linspace(1800, 1300, K)
    a = rng.integers(0, K, n)
    b = (a + rng.integers(1, K, n)) % K
    p = 1.0 / (1.0 + 10.0 ** ((strength[b] - strength[a]) / 400.0))
    u = rng.random(n)
    score = np.where(rng.random(n) < 0.10, 0.5, (u < p).astype(np.float64))
    return a, b, score


def measure(label, fn, target=None, trace=True):
    """Time fn() once; trace=False for pure-Python loops, which tracemalloc slows several-fold."""
    if trace:
        tracemalloc.start()
    t0 = time.perf_counter()
    c0 = time.process_time()
    out = fn()
    dt = time.perf_counter() - t0
    cpu = time.process_time() - c0
    peak = 0
    if trace:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    verdict = "" if target is None else ("  (target <= %g s: %s)" % (target, "met" if dt <= target else "MISSED"))
    # CPU seconds too: on a shared machine wall time also counts other people's work
    print(f"{label:<34s} {dt:8.3f} s  (cpu {cpu:7.3f} s)   peak {peak / 2**20:7.1f} MiB{verdict}", flush=True)
    return out, dt, peak


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--agents", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=1000)
    ap.add_argument("--trueskill-library-n", type=int, default=5_000,
                    help="judgments for timing the library's rate_1vs1 loop (extrapolated to --n)")
    ap.add_argument("--elo-orders", type=int, default=100, help="random orders for the Elo over orders")
    ap.add_argument("--elo-orders-n", type=int, default=10_000,
                    help="judgments for timing the Elo over orders (extrapolated to --n)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    a, b, score = make_judgments(args.n, args.agents, rng)
    K = args.agents
    print(f"{args.n:,} judgments, {K} agents, {np.mean(score == 0.5):.1%} ties")
    # warm-up: numba compilation (cached on disk after the first run)
    online_elo(a[:1000], b[:1000], score[:1000], K)
    trueskill_ratings(a[:1000], b[:1000], score[:1000], K, method="fast")
    elo_over_orders(a[:1000], b[:1000], score[:1000], K, np.random.default_rng(0), orders=2)
    peaks = []
    _, _, p = measure("online Elo (K=8)", lambda: online_elo(a, b, score, K), 1.0)
    peaks.append(p)
    (mu, sig), dt_fast, p = measure("TrueSkill (closed form, = library)",
                                    lambda: trueskill_ratings(a, b, score, K, method="fast"), 60.0)
    peaks.append(p)
    m = args.trueskill_library_n
    _, dt_lib, _ = measure(f"TrueSkill library, first {m:,}",
                           lambda: trueskill_ratings(a[:m], b[:m], score[:m], K, method="library"), trace=False)
    print(f"{'  -> library extrapolated to n':<34s} {dt_lib * args.n / m:8.1f} s")
    e = min(args.elo_orders_n, args.n)
    _, dt_orders, p = measure(f"Elo over {args.elo_orders} orders, first {e:,}",
                              lambda: elo_over_orders(a[:e], b[:e], score[:e], K, np.random.default_rng(2),
                                                      orders=args.elo_orders, anchor_index=0))
    peaks.append(p)
    print(f"{'  -> extrapolated to n':<34s} {dt_orders * args.n / e:8.1f} s (random reads grow dearer with n)")
    _, _, p = measure("BT aggregate (bincount)", lambda: aggregate_pairs(a, b, score, K))
    peaks.append(p)

    def bt_once():
        return fit_bt(aggregate_pairs(a, b, score, K))

    _, _, p = measure("BT fit incl. aggregation", bt_once)
    peaks.append(p)

    def bt_boot():
        pc = aggregate_pairs(a, b, score, K)
        r, _ = fit_bt(pc)
        boot = bootstrap_bt(pc, args.rounds, np.random.default_rng(1), point=r)
        return np.quantile(boot, [0.025, 0.975], axis=0)

    _, dt_boot, p = measure(f"BT + {args.rounds} bootstrap rounds", bt_boot, 0.5)
    peaks.append(p)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak traced memory of any step: {max(peaks) / 2**20:.1f} MiB (target <= 300 MB: "
          f"{'met' if max(peaks) <= 300e6 else 'MISSED'}); process max RSS {rss:.0f} MiB")


if __name__ == "__main__":
    main()
