"""Throughput of the exact virtual collision sensor (prints figures; no assertions).

Target: >= 100 000 energy-method peak queries per second, vectorised, after the one-off
per-contact precomputation. For comparison the paper needed 0.59 s in MATLAB for one time-domain peak.

Run: ``python benchmarks/vsensor_speed.py`` (or ``make bench``). Figures are medians of repeated runs.
:func:`measure` returns them as a dict (``benchmarks/speed.py`` uses it).
"""

from __future__ import annotations

import os
import platform

import numpy as np
import scipy

import vsensor as vs
from _timing import median_time


def machine() -> str:
    """CPU model, core count and the Python / numpy / scipy versions."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}, "
            f"scipy {scipy.__version__}")


def _fresh_contact():
    region = vs.regions.FOREHEAD
    return region.contact(vs.Cylinder(radius=0.0375))


def measure(sizes=(1_000, 100_000, 1_000_000), paper_repeat: int = 3, verbose: bool = True) -> dict:
    """Exact-peak timings on the forehead / 37.5 mm cylinder contact [s], medians of repeated runs.

    Keys: ``table_s`` (per-contact precomputation), ``energy`` (``{n: seconds}`` for n vectorised queries),
    ``max_safe_speed_100k_s``, ``adaptive_s`` (DOP853 via ``scipy.integrate.solve_ivp``, one query),
    ``paper_one_s`` (RK4 0.2 ms to 20 ms, n = 30 elements, one query), ``paper_100_s`` (100 queries
    vectorised).
    """
    say = print if verbose else (lambda *a, **k: None)
    out = {}
    out["table_s"] = median_time(lambda: _fresh_contact().table, repeat=5, warmup=False)[0]
    out["table_depths"] = int(len(_fresh_contact().table.delta))
    say(f"per-contact precomputation (force/energy table, {out['table_depths']} depths): {out['table_s'] * 1e3:.0f} ms")

    contact = _fresh_contact()
    contact.table  # noqa: B018 - build once
    rng = np.random.default_rng(0)
    out["energy"] = {}
    for n in sizes:
        masses = rng.uniform(0.5, 30.0, n)
        speeds = rng.uniform(0.0, 1.5, n)
        t = median_time(lambda: vs.peak(contact, masses, 4.4, speeds), warmup=False)[0]
        out["energy"][n] = t
        say(f"energy method, {n:>9,d} queries: {t * 1e3:8.2f} ms  -> {n / t:12,.0f} queries/s")

    masses = rng.uniform(0.5, 30.0, 100_000)
    t = median_time(lambda: vs.max_safe_speed(contact, masses, 4.4, 130.0, 1.3e6), warmup=False)[0]
    out["max_safe_speed_100k_s"] = t
    say(f"max_safe_speed, 100,000 masses: {t * 1e3:.2f} ms -> {1e5 / t:,.0f} masses/s")

    t = median_time(lambda: vs.peak(contact, 5.0, 4.4, 0.5, method="adaptive"), repeat=7, warmup=False)[0]
    out["adaptive_s"] = t
    say(f"\nadaptive DOP853 time domain (scipy solve_ivp): {t * 1e3:.1f} ms per query")
    t1 = median_time(lambda: vs.peak(contact, 5.0, 4.4, 0.5, method="paper"), repeat=paper_repeat, warmup=False)[0]
    out["paper_one_s"] = t1
    say(f"paper method (RK4 0.2 ms to 20 ms, n = 30 elements): {t1 * 1e3:.0f} ms for one query")
    m100 = rng.uniform(0.5, 30.0, 100)
    v100 = rng.uniform(0.05, 1.0, 100)
    t100 = median_time(lambda: vs.peak(contact, m100, 4.4, v100, method="paper"), repeat=paper_repeat,
                       warmup=False)[0]
    out["paper_100_s"] = t100
    say(f"paper method vectorised over 100 queries: {t100:.2f} s -> {t100 * 10:.1f} ms per query")
    say("(paper, MATLAB, Intel i7-7700: 0.59 s for one peak)")
    return out


def main() -> None:
    print(f"machine: {machine()}")
    print("case: UR5 link cylinder R = 37.5 mm on the forehead preset (sphere 91.4 mm, h = 5.3 mm, neo-Hookean)\n")
    measure()


if __name__ == "__main__":
    main()
