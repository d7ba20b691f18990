"""Shared timing helper of the benchmark scripts (run as ``python benchmarks/NAME.py``)."""

from __future__ import annotations

import statistics
import time


def median_time(fn, repeat: int = 5, warmup: bool = True):
    """Median wall time [s] of ``repeat`` calls of ``fn`` (after one warm-up call), and the last result."""
    out = fn() if warmup else None
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def timed_pair(before, after):
    """Wall times [s] and results of ``before()`` and ``after()``, the two ways of one job: ``before`` runs first,
    then ``after``, then ``before`` again and is timed on that run, once both have run in this process (shared
    caches). Returns ``(seconds_before, result_before, seconds_after, result_after)``."""
    old = before()
    t0 = time.perf_counter()
    new = after()
    t_after = time.perf_counter() - t0
    t0 = time.perf_counter()
    before()
    return time.perf_counter() - t0, old, t_after, new
