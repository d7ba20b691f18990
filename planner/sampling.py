"""Where a timed trajectory is checked: the dense sample times of every certificate.

A certificate evaluates the exact model at every controller tick ``k / rate`` and at least
``samples_per_interval`` times in every TOPP-RA grid interval (grid points included).
"""

from __future__ import annotations

import math

import numpy as np

from .trajectory import Trajectory

__all__ = ["MAX_SAMPLES", "sample_times", "too_many_samples"]

#: Most dense samples a certificate evaluates by default (about 33 min of motion at 1 kHz); more usually
#: means a limit that allows almost no speed.
MAX_SAMPLES = 2_000_000


def too_many_samples(n, what, max_samples) -> ValueError:
    """The error for a check that would need ``n`` samples, more than ``max_samples``."""
    return ValueError(
        f"the dense check would need {n:.4g} samples ({what}), more than max_samples = {max_samples}: a motion "
        f"this slow or this finely gridded usually means a limit that allows almost no speed (check the robot's "
        f"masses, payload and armature) or more grid points than needed; raise max_samples (of planner.retime "
        f"and planner.certify) to check it anyway")


def sample_times(trajectory: Trajectory, samples_per_interval: int = 10, rate: float = 1000.0, *,
                 max_samples: int = MAX_SAMPLES) -> np.ndarray:
    """Times [s] at which a trajectory is checked densely, shape (n,), increasing.

    Every controller tick ``k / rate``, every grid point and the end; then, on each grid interval that
    holds fewer than ``samples_per_interval`` of those, equally spaced interior times to make up the
    number. Each interval thus has at least ``samples_per_interval`` samples (its start included), and
    no more than it needs when the ticks already cover it. More than ``max_samples`` raises
    ``ValueError`` (before anything large is allocated).
    """
    if not (isinstance(samples_per_interval, (int, np.integer)) and samples_per_interval >= 1):
        raise ValueError(f"samples_per_interval must be an integer >= 1, got {samples_per_interval!r}")
    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rate must be a positive number of Hz, got {rate!r}")
    t_grid = trajectory.times
    n_int = t_grid.size - 1
    ticks = trajectory.duration * rate
    if not ticks + t_grid.size <= max_samples:
        raise too_many_samples(ticks + t_grid.size, f"{trajectory.duration:.4g} s at {rate:g} Hz", max_samples)
    base = np.unique(np.r_[t_grid, np.arange(0.0, trajectory.duration, 1.0 / rate), trajectory.duration])

    def count(t):
        return np.bincount(np.clip(np.searchsorted(t_grid, t, side="right") - 1, 0, n_int - 1), minlength=n_int)

    need = np.maximum(samples_per_interval - count(base[:-1]), 0)
    if not need.any():
        return base
    rows = np.nonzero(need)[0]
    k = need[rows]
    # interior fractions (j + 1) / (k + 1), j < k, of each short interval, flattened
    j = np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)
    extra = np.repeat(t_grid[rows], k) + np.repeat(np.diff(t_grid)[rows] / (k + 1), k) * (j + 1)
    t = np.unique(np.r_[base, extra])
    short = np.nonzero(count(t[:-1]) < samples_per_interval)[0]
    if short.size:  # an extra time coincided with a tick: fill those intervals evenly as well
        frac = np.arange(samples_per_interval) / samples_per_interval
        t = np.unique(np.r_[t, (t_grid[short, None] + np.diff(t_grid)[short, None] * frac).ravel()])
    if t.size > max_samples:
        raise too_many_samples(t.size, f"{trajectory.duration:.4g} s at {rate:g} Hz and {samples_per_interval} "
                                        f"per grid interval", max_samples)
    return t
