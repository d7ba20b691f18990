"""A timed trajectory played through a scaled-trajectory controller driven by :func:`speed_override`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sampled import interpolate_samples
from ..spec import SafetySpec
from ._validate import finite_array
from .override import speed_override
from .separation import SeparationModel

__all__ = ["Replay", "replay"]


@dataclass(frozen=True, eq=False)
class Replay:
    """The controller's course during a replay.

    Attributes
    ----------
    t : ndarray (n,)
        Wall time of each controller tick [s], from 0.
    tau : ndarray (n,)
        Trajectory time reached at each tick [s].
    override : ndarray (n,)
        Speed-override factor in [0, 1] applied at each tick.
    finished : bool
        The trajectory reached its end before the replay's time limit.
    time_limit : float
        Wall time [s] after which the replay stops: ``max(T, last frame) + 5 T``, T the nominal duration.
    """

    t: np.ndarray
    tau: np.ndarray
    override: np.ndarray
    finished: bool
    time_limit: float


def replay(robot, t, q, human_times, human_points, spec: SafetySpec, separation: SeparationModel | None = None, *,
           qd=None, rate: float = 1000.0, pfl: bool = True) -> Replay:
    """Play a timed trajectory through a scaled-trajectory controller driven by :func:`speed_override`.

    The trajectory is the interpolation of its samples (:func:`planner.interpolate_samples`: cubic Hermite
    with velocities, else a not-a-knot cubic spline). At every controller tick ``t_n = n / rate`` (wall time)
    the controller is at trajectory time ``tau_n``; the override ``k_n`` is computed from the nominal state
    there and the person's latest frame at or before ``t_n`` (the first frame before the track starts, the
    last one after it ends: the person is held there), and the trajectory time advances by ``k_n / rate``.
    The replay runs until the trajectory ends, at most until :attr:`Replay.time_limit`.

    Parameters
    ----------
    robot : robots.Robot
    t : array_like (M,)
        Trajectory time stamps [s], strictly increasing.
    q : array_like (M, nq)
        Joint positions [rad].
    human_times : array_like (F,)
        Frame times of the human track [s], strictly increasing.
    human_points : array_like (F, P, 3)
        World positions [m] of the P tracked points in each frame.
    spec : SafetySpec
    separation : SeparationModel, optional
    qd : array_like (M, nq), optional
        Joint velocities [rad/s] at the stamps.
    rate : float
        Controller rate [Hz].
    pfl : bool
        As in :func:`speed_override`.

    Returns
    -------
    Replay
    """
    ts = finite_array("t", t, (None,))
    hq = finite_array("q", q, (ts.size, robot.nq))
    ht = finite_array("human_times", human_times, (None,))
    hp = finite_array("human_points", human_points, (ht.size, None, 3))
    if ht.size < 1 or np.any(np.diff(ht) <= 0):
        raise ValueError("human_times must hold at least one frame time, strictly increasing")
    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rate must be a positive number of Hz, got {rate!r}")
    spline, _ = interpolate_samples(ts, hq, None if qd is None else finite_array("qd", qd, hq.shape))
    dspline = spline.derivative()
    t0, t1 = float(ts[0]), float(ts[-1])
    t_limit = max(t1 - t0, float(ht[-1])) + 5.0 * (t1 - t0)
    dt = 1.0 / rate
    n_max = int(math.ceil(t_limit * rate)) + 1
    t_out, tau_out, k_out = [], [], []
    tau, finished = t0, False
    for n in range(n_max + 1):
        now = n * dt
        frame = max(int(np.searchsorted(ht, now, side="right")) - 1, 0)
        k = speed_override(robot, spline(tau), dspline(tau), hp[frame], spec, separation, pfl=pfl)
        t_out.append(now)
        tau_out.append(tau)
        k_out.append(k)
        if tau >= t1:
            finished = True
            break
        tau = min(tau + k * dt, t1)
    return Replay(np.array(t_out), np.array(tau_out), np.array(k_out), finished, t_limit)
