"""The benchmarks' one latency percentile: the nearest-rank value of the sorted sample (no interpolation), NaN for
an empty one."""
from __future__ import annotations


def pct(xs: list[float], p: float) -> float:
    """The ``p``-th percentile (0..100) of ``xs``, nearest rank."""
    if not xs:
        return float("nan")
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(p / 100 * (len(xs) - 1))))]
