"""Ratings at scale: 1,000,000 judgments among 20 agents (10% ties).

Prints seconds and peak memory for online Elo, TrueSkill, one Bradley-Terry fit, BT with 1000 bootstrap rounds, the
Elo over 100 random orders (numba, serial and parallel over orders), the Davidson ties model and the style-controlled
BT with 1000 bootstrap rounds (sides random, 10% of the videos ending early at a whole second; serial and parallel over
rounds), each beside the plain figure of the same run (plain online Elo, plain BT + bootstrap) as a ratio.
Targets (issue 6): BT + 1000 bootstrap <= 0.5 s, Elo <= 1 s, TrueSkill <= 60 s, peak memory <= 300 MB;
(issue 33): Elo over 100 orders >= 20x FastChat's bootstrap of online Elo, style-controlled BT + 1000 bootstrap
rounds <= 2 s.

``--fastchat FILE`` also times FastChat's ``compute_bootstrap_elo(df, num_round=100)`` on the same judgments, from a
copy of ``fastchat/serve/monitor/rating_systems.py`` that you fetched yourself (never committed here; it needs
pandas, which the test extra brings, and imports tqdm, which is stubbed when absent since that function does not
use it), and prints the ratio. ``--fastchat-n`` times it on the first N judgments and scales to --n (its loop is one
Python iteration per judgment).

Each line gives wall seconds (the target) and CPU seconds of this process (all threads; a check when the machine is
shared). Peak memory: tracemalloc's peak of NumPy/Python allocations made during the step (NumPy reports its buffers to
tracemalloc), plus the process's max RSS (resource.getrusage) at the end, which includes the interpreter, NumPy,
SciPy and numba themselves. Timings exclude numba compilation (a warm-up call on 1000 judgments runs first).

    .venv/bin/python benchmarks/ratings.py [--n 1000000] [--agents 20] [--trueskill-library-n 20000]
        [--elo-orders 100] [--elo-orders-n 1000000] [--fastchat /tmp/rating_systems.py] [--fastchat-n 1000000]
"""
from __future__ import annotations

import argparse
import importlib.util
import resource
import sys
import time
import tracemalloc
import types

import numba
import numpy as np

from evalapp.ratings.bradley_terry import aggregate_pairs, bootstrap_bt, bt_with_intervals, fit_bt
from evalapp.ratings.elo import elo_over_orders, online_elo
from evalapp.ratings.style import style_covariates, style_with_intervals
from evalapp.ratings.trueskill_rating import trueskill_ratings
from evalapp.sim.threads import choose_threading_layer


def make_judgments(n, K, rng):
    strength = np.linspace(1800, 1300, K)
    a = rng.integers(0, K, n)
    b = (a + rng.integers(1, K, n)) % K
    p = 1.0 / (1.0 + 10.0 ** ((strength[b] - strength[a]) / 400.0))
    u = rng.random(n)
    score = np.where(rng.random(n) < 0.10, 0.5, (u < p).astype(np.float64))
    return a, b, score


def style_inputs(n, rng):
    """Sides at random; 10% of each side's videos end early at a whole second (20 fps, 600-frame episodes)."""
    left = rng.random(n) < 0.5
    fa = np.where(rng.random(n) < 0.10, 20 * rng.integers(1, 30, n), 600)
    fb = np.where(rng.random(n) < 0.10, 20 * rng.integers(1, 30, n), 600)
    return style_covariates(n, left=left, frames_a=fa, frames_b=fb)


def fastchat_bootstrap_elo(path, a, b, score, rounds):
    """FastChat's compute_bootstrap_elo on these judgments (its own preprocessing from a DataFrame included)."""
    import pandas as pd

    if importlib.util.find_spec("tqdm") is None:  # imported at the top of FastChat's module, unused by this function
        sys.modules["tqdm"] = types.SimpleNamespace(tqdm=lambda x, **_: x)
    spec = importlib.util.spec_from_file_location("fastchat_rating_systems", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    names = np.array([f"m{i:02d}" for i in range(int(max(a.max(), b.max())) + 1)])
    winner = np.where(score == 1.0, "model_a", np.where(score == 0.0, "model_b", "tie"))
    df = pd.DataFrame({"model_a": names[a], "model_b": names[b], "winner": winner})
    np.random.seed(0)
    return lambda: mod.compute_bootstrap_elo(df, num_round=rounds, k=8.0)


CPU: list[float] = []  # CPU seconds of every step so far, in order (the ratios use them)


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
    CPU.append(cpu)
    return out, dt, peak


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--agents", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=1000)
    ap.add_argument("--trueskill-library-n", type=int, default=5_000,
                    help="judgments for timing the library's rate_1vs1 loop (extrapolated to --n)")
    ap.add_argument("--elo-orders", type=int, default=100, help="random orders for the Elo over orders")
    ap.add_argument("--elo-orders-n", type=int, default=1_000_000,
                    help="judgments for timing the Elo over orders")
    ap.add_argument("--fastchat", default=None, metavar="FILE",
                    help="a copy of FastChat's rating_systems.py: time its compute_bootstrap_elo on the same data")
    ap.add_argument("--fastchat-n", type=int, default=None, help="time FastChat on the first N (scaled to --n)")
    ap.add_argument("--skip-trueskill-library", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    layer = choose_threading_layer()  # TBB where installed: the parallel orders must not spin on a shared machine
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
    if not args.skip_trueskill_library:
        _, dt_lib, _ = measure(f"TrueSkill library, first {m:,}",
                               lambda: trueskill_ratings(a[:m], b[:m], score[:m], K, method="library"), trace=False)
        print(f"{'  -> library extrapolated to n':<34s} {dt_lib * args.n / m:8.1f} s")
    e = min(args.elo_orders_n, args.n)
    elo_over_orders(a[:1000], b[:1000], score[:1000], K, np.random.default_rng(0), orders=8, parallel=True)
    _, dt_elo, _ = measure(f"online Elo, first {e:,} (baseline)", lambda: online_elo(a[:e], b[:e], score[:e], K))
    _, dt_orders, p = measure(f"Elo over {args.elo_orders} orders, first {e:,}",
                              lambda: elo_over_orders(a[:e], b[:e], score[:e], K, np.random.default_rng(2),
                                                      orders=args.elo_orders, anchor_index=0))
    peaks.append(p)
    _, dt_par, p = measure(f"  same, parallel ({layer}, {numba.get_num_threads()} thr)",
                           lambda: elo_over_orders(a[:e], b[:e], score[:e], K, np.random.default_rng(2),
                                                   orders=args.elo_orders, anchor_index=0, parallel=True))
    peaks.append(p)
    print(f"{'  -> over orders / one online Elo':<34s} serial {dt_orders / dt_elo:6.1f}x, parallel "
          f"{dt_par / dt_elo:6.1f}x the plain pass (CPU: {CPU[-2] / CPU[-3]:.1f}x, {CPU[-1] / CPU[-3]:.1f}x)")
    if args.fastchat:
        f = min(args.fastchat_n or e, e)
        _, dt_fc, _ = measure(f"FastChat bootstrap Elo x{args.elo_orders}, first {f:,}",
                              fastchat_bootstrap_elo(args.fastchat, a[:f], b[:f], score[:f], args.elo_orders),
                              trace=False)
        fc_wall, fc_cpu = dt_fc * e / f, CPU[-1] * e / f
        print(f"{'  -> FastChat at ' + format(e, ',') + ' / ours':<34s} wall {fc_wall:8.1f} s: serial "
              f"{fc_wall / dt_orders:5.1f}x, parallel {fc_wall / dt_par:5.1f}x; CPU {fc_cpu:8.1f} s: serial "
              f"{fc_cpu / CPU[-3]:5.1f}x, parallel {fc_cpu / CPU[-2]:5.1f}x")
    measure("Davidson ties model + 1000 rounds", lambda: bt_with_intervals(a, b, score, K, np.random.default_rng(1),
                                                                           args.rounds, ties="davidson"))
    _, _, p = measure("BT aggregate (bincount)", lambda: aggregate_pairs(a, b, score, K))
    peaks.append(p)

    def bt_once():
        return fit_bt(aggregate_pairs(a, b, score, K))

    _, _, p = measure("BT fit incl. aggregation", bt_once)
    peaks.append(p)

    bt_cells = aggregate_pairs(a, b, score, K)

    def bt_boot():
        pc = aggregate_pairs(a, b, score, K)
        r, _ = fit_bt(pc)
        boot = bootstrap_bt(pc, args.rounds, np.random.default_rng(1), point=r)
        return np.quantile(boot, [0.025, 0.975], axis=0)

    _, dt_boot, p = measure(f"BT + {args.rounds} bootstrap rounds", bt_boot, 0.5)
    peaks.append(p)
    cov = style_inputs(args.n, np.random.default_rng(3))
    style_with_intervals(a[:1000], b[:1000], score[:1000], K, {k: v[:1000] for k, v in cov.items()}, rounds=8,
                         parallel=True)  # compiled (cached on disk after the first run)
    res, dt_style, p = measure(f"style BT + {args.rounds} rounds", lambda: style_with_intervals(
        a, b, score, K, cov, rng=np.random.default_rng(1), rounds=args.rounds, anchor_index=0))
    peaks.append(p)
    _, dt_style_par, p = measure(f"  same, parallel ({layer}, {numba.get_num_threads()} thr)",
                                 lambda: style_with_intervals(a, b, score, K, cov, rng=np.random.default_rng(1),
                                                              rounds=args.rounds, anchor_index=0, parallel=True), 2.0)
    peaks.append(p)
    print(f"{'  -> style / plain BT + bootstrap':<34s} serial {dt_style / dt_boot:6.1f}x, parallel "
          f"{dt_style_par / dt_boot:6.1f}x (CPU {CPU[-2] / CPU[-3]:.1f}x, {CPU[-1] / CPU[-3]:.1f}x; {res.cells:,} "
          f"cells of (pair, outcome, covariates) against BT's {len(bt_cells.count):,})")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak traced memory of any step: {max(peaks) / 2**20:.1f} MiB (target <= 300 MB: "
          f"{'met' if max(peaks) <= 300e6 else 'MISSED'}); process max RSS {rss:.0f} MiB")


if __name__ == "__main__":
    main()
