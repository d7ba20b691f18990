"""Sampled output: a trajectory as a controller receives it (time stamps with positions, velocities and
accelerations), certified as the controller will interpolate it.

A controller does not execute :class:`planner.Trajectory` itself but samples of it, interpolated between the
stamps. :func:`certify_samples` certifies such samples under a stated interpolation; :func:`sample_output`
samples a certified trajectory at a controller rate so that the samples pass that check too.

Interpolation of samples (recorded in the certificate's ``settings["interpolation"]``):

* positions, velocities and accelerations: quintic Hermite (scipy ``BPoly.from_derivatives``), which
  matches all three at every stamp;
* positions and velocities: cubic Hermite (scipy ``CubicHermiteSpline``);
* positions only: a not-a-knot cubic spline (scipy ``CubicSpline``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BPoly, CubicHermiteSpline, CubicSpline

from .certificate import Certificate
from .engine import check_points, constraints_of
from .joint_limits import check_position_limits
from .sampling import MAX_SAMPLES
from .trajectory import Trajectory

__all__ = ["SampledOutput", "certify_samples", "interpolate_samples", "sample_output"]

INTERPOLATIONS = {
    "quintic": "quintic Hermite, scipy BPoly.from_derivatives (given positions, velocities, accelerations)",
    "cubic_hermite": "scipy CubicHermiteSpline (given positions and velocities)",
    "cubic_spline": "scipy CubicSpline of the positions (not-a-knot)",
}


def interpolate_samples(t, q, qd=None, qdd=None):
    """The interpolation of timed samples that :func:`certify_samples` checks (module docstring).

    Parameters
    ----------
    t : ndarray (M,)
        Time stamps [s], strictly increasing.
    q : ndarray (M, nq)
        Joint positions [rad].
    qd, qdd : ndarray (M, nq), optional
        Joint velocities [rad/s] and accelerations [rad/s^2] (``qdd`` only with ``qd``).

    Returns
    -------
    spline : scipy piecewise polynomial, ``spline(t, nu)`` the ``nu``-th derivative
    description : str
    """
    t = np.asarray(t, float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"sample times must be finite and strictly increasing, at least 2, got {t!r}")
    if qdd is not None and qd is None:
        raise ValueError("accelerations need velocities too (qd) to be interpolated")
    if qd is not None and qdd is not None:
        return BPoly.from_derivatives(t, np.stack([q, qd, qdd], axis=1)), INTERPOLATIONS["quintic"]
    if qd is not None:
        return CubicHermiteSpline(t, q, qd), INTERPOLATIONS["cubic_hermite"]
    return CubicSpline(t, q), INTERPOLATIONS["cubic_spline"]


def certify_samples(robot, t, q, safety, *, qd=None, qdd=None, rate: float = 1000.0,
                    max_samples: int = MAX_SAMPLES) -> Certificate:
    """Certificate of a timed trajectory given by samples, as a controller interpolates them.

    The samples are interpolated (:func:`interpolate_samples`) and every constraint is checked at every
    stamp and every ``1/rate`` s between the first and the last.

    Parameters
    ----------
    robot : robots.Robot
    t : array_like (M,)
        Time stamps [s], strictly increasing.
    q : array_like (M, nq)
        Joint positions [rad].
    safety : SafetySpec, SafetyConstraint or sequence of them
    qd, qdd : array_like (M, nq), optional
        Joint velocities [rad/s], accelerations [rad/s^2].
    rate : float
        Check rate [Hz].
    max_samples : int
        More checked samples raise ``ValueError`` before anything large is allocated.

    Returns
    -------
    Certificate
        ``worst_gamma`` of its entries is the fraction of the duration (time), not of the path; its settings
        record the interpolation.
    """
    ts = np.asarray(t, float)
    if not (rate > 0 and np.isfinite(rate)):
        raise ValueError(f"rate must be a positive number of Hz, got {rate!r}")
    if ts.ndim != 1 or ts.size < 2:
        raise ValueError(f"need at least 2 timed samples, got shape {ts.shape}")
    n_ticks = (ts[-1] - ts[0]) * rate
    if not n_ticks + ts.size <= max_samples:
        raise ValueError(f"checking {ts[-1] - ts[0]:.4g} s at {rate:g} Hz would take {n_ticks + ts.size:.4g} samples, "
                         f"more than {max_samples}; check it in parts, or at a lower rate")
    constraints = constraints_of(robot, safety)
    spline, interp = interpolate_samples(ts, q, qd, qdd)
    tc = np.unique(np.r_[ts, np.arange(ts[0], ts[-1], 1.0 / rate), ts[-1]])
    qc, qdc, qddc = spline(tc), spline(tc, 1), spline(tc, 2)
    if not (np.all(np.isfinite(qc)) and np.all(np.isfinite(qdc)) and np.all(np.isfinite(qddc))):
        raise ValueError("the interpolated trajectory is not finite")
    try:
        check_position_limits(robot, qc, times=tc)
    except ValueError as exc:
        raise ValueError(str(exc).replace("the path", "the trajectory")) from None
    duration = float(ts[-1] - ts[0])
    cert, _ = check_points(robot, constraints, tc, qc, qdc, qddc, (tc - ts[0]) / duration, interpolation=interp,
                           rate_hz=rate, note="worst_gamma is the fraction of the duration (time), not of the path")
    return cert


@dataclass(frozen=True, eq=False)
class SampledOutput:
    """Samples of a certified trajectory at a controller rate, certified as they will be interpolated.

    Attributes
    ----------
    t : ndarray (n,)
        Time stamps [s] from 0, every ``1/rate`` and the end.
    q, qd, qdd : ndarray (n, nq)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2].
    time_scale : float
        >= 1: the trajectory was slowed uniformly by this factor (only ever safer) so that the interpolated
        samples pass the check too; 1 when they passed as they were.
    certificate : Certificate
        :func:`certify_samples` of these samples (quintic Hermite interpolation).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    time_scale: float
    certificate: Certificate


def _slowdown(entry) -> float:
    """Time-scale factor that brings a failed entry to its limit: a speed falls as 1/k, an acceleration or a
    torque (mostly) as 1/k^2, a peak force or pressure more slowly than the speed (nonlinear tissue)."""
    r = min(entry.ratio, 2.0)
    if entry.kind == "joint_limits" and entry.limit != "velocity":
        return r ** 0.5
    return r if entry.kind == "joint_limits" else r ** 1.5


def sample_output(robot, trajectory: Trajectory, safety, rate: float, *, max_rounds: int = 12,
                  max_samples: int = MAX_SAMPLES) -> SampledOutput:
    """Samples of ``trajectory`` at ``rate`` [Hz] that pass :func:`certify_samples` (what a controller
    interpolating them executes).

    Where interpolating between samples overshoots a limit (at the acceleration switches of the TOPP-RA
    timing), the whole trajectory is slowed uniformly by a small factor, which lowers every collision speed,
    and sampled again.

    Parameters
    ----------
    robot : robots.Robot
    trajectory : Trajectory
        Usually a certified ``RetimeResult.trajectory``.
    safety : SafetySpec, SafetyConstraint or sequence of them
        E.g. ``RetimeResult.constraints``.
    rate : float
        Output rate [Hz].
    max_rounds : int
        Slow-downs tried before giving up (ValueError).

    Returns
    -------
    SampledOutput
    """
    if not (rate > 0 and np.isfinite(rate)):
        raise ValueError(f"rate must be a positive number of Hz, got {rate!r}")
    constraints = constraints_of(robot, safety)
    scale = 1.0
    for _ in range(max_rounds):
        T = trajectory.duration * scale
        if T * rate + 1 > max_samples:
            raise ValueError(f"sampling {T:.4g} s at {rate:g} Hz would take {T * rate + 1:.4g} samples, more than "
                             f"{max_samples}; use a lower rate")
        t = np.r_[np.arange(0.0, T, 1.0 / rate), T]
        tau = np.minimum(t / scale, trajectory.duration)
        q = trajectory(tau)
        qd, qdd = trajectory.velocity(tau) / scale, trajectory.acceleration(tau) / scale**2
        if not all(np.all(np.isfinite(a)) for a in (q, qd, qdd)):
            raise ValueError("the trajectory has non-finite samples")
        cert = certify_samples(robot, t, q, constraints, qd=qd, qdd=qdd, max_samples=max_samples)
        if cert.passed:
            return SampledOutput(t, q, qd, qdd, scale, cert)
        scale *= max(_slowdown(e) for e in cert.entries if not e.passed) * (1.0 + 1e-4)
    raise ValueError(f"the trajectory sampled at {rate:g} Hz does not pass the check of its samples even slowed by "
                     f"{100 * (scale - 1):.2g} %; use a higher rate")
