"""The retime engine: the fastest timing of a path under a list of safety constraints, certified.

1. Each constraint gives its upper bound on ``sdot^2`` at the TOPP-RA grid points (see
   :mod:`planner.constraints`); TOPP-RA (:mod:`planner.toppra_backend`) times the path under the joint limits
   and the smallest of those bounds.
2. The timed trajectory is sampled densely (:func:`planner.sample_times`: every controller tick and at least
   ``samples_per_interval`` per grid interval) and every constraint checks every sample exactly; the joint
   velocity and acceleration limits are bounded over every instant instead, from the trajectory's polynomial
   pieces (:mod:`planner.pieces`), and the path's joint positions over every point of it.
3. Where a sample (or a piece) fails, the bound is lowered on that grid interval by the factor the constraint
   gives, and TOPP-RA runs again, until the dense check passes or ``max_iterations`` runs are spent. The joint
   acceleration and torque depend on ``sddot`` as well, which no bound on ``sdot^2`` holds down (TOPP-RA spends
   on ``sddot`` what a lower bound frees, and lowering one interval steepens its neighbour): an interval over
   one of those limits a second time gets the limit itself, where its largest value is attained, as a
   TOPP-RA constraint (:meth:`planner.JointLimitConstraint.interval_constraints`), kept for the later runs.

Before the first run, the grid gets a point wherever the path's curvature spikes inside a grid interval
(:func:`planner.pieces.refine_grid`: a corner rounded within it), so that TOPP-RA times the spike itself.

Power and force limiting (:class:`planner.PFLConstraint`), speed and separation monitoring
(:class:`planner.ssm.ZoneConstraint`) and any other :class:`planner.SafetyConstraint` combine in one retime.
A failure raises :class:`CertificationError`, which carries the last result (trajectory, certificate, bound)
and says where and why.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable

import numpy as np

import robots

from .blend import PathWarning, grid_of, spline_warnings
from .certificate import Certificate, certificate_settings
from .corridor import PathCorridor
from .constraints import MARGIN, Points, interval_factor
from .joint_limits import JointLimitConstraint, check_path_limits, limit_array
from .pfl import PFLConstraint
from .pieces import path_pieces, refine_grid, trajectory_pieces
from .position_velocity import PositionVelocityConstraint
from .sampling import MAX_SAMPLES, sample_times, too_many_samples
from .spec import SafetySpec
from .toppra_backend import (SdotBound, check_gridpoints, finite_bound, joint_limit_constraints, solve_sdot)
from .trajectory import Trajectory, as_path

__all__ = ["BAD_INPUT", "CERTIFIED", "CertificationError", "MAX_REFINEMENTS", "RetimeResult", "STATUS",
           "TOPPRA_INTERPOLATION", "between_factor", "certify", "check_points", "constraints_of", "dense_check",
           "refined_check", "retime"]

#: How a TOPP-RA trajectory's samples are to be interpolated (recorded in its certificate).
TOPPRA_INTERPOLATION = ("the geometric path q(s) (planner.as_path: a toppra spline through the waypoints, or with a "
                        "path tolerance their polyline with circular corner blends, settings.path) at s(t) with constant sddot per "
                        "TOPP-RA grid "
                        "interval (toppra ParametrizeConstAccel): planner.Trajectory")

#: Status codes of a :class:`RetimeResult`, as scipy's ``solve_ivp`` reports them.
CERTIFIED = 0
STATUS = {CERTIFIED: "certified",
          1: "max_iterations TOPP-RA runs did not reach a certified timing",
          2: "no timing along the path meets the safety bound together with the joint limits",
          3: "a sample fails a check that slowing down does not fix",
          4: "the robot would have to stand still on the path",
          5: "the path was rejected as input (planner.retime_many: the ValueError retime raised, in message)"}
#: Status of a :func:`planner.retime_many` result whose path :func:`retime` rejected as input (no timing).
BAD_INPUT = 5


@dataclass(frozen=True, eq=False)
class RetimeResult:
    """Output of :func:`retime` (and of the speed-and-separation retime).

    Attributes
    ----------
    trajectory : Trajectory or None
        The certified trajectory (``trajectory(t)``, ``.velocity(t)``, ``.acceleration(t)``, ``.sample(rate)``);
        on failure the last one timed (None if none could be).
    certificate : Certificate or None
        Its dense exact check (on failure the last one, which did not pass).
    duration : float
        Duration of ``trajectory`` [s] (``nan`` without one).
    iterations : int
        TOPP-RA runs with the safety bound (1 + tightenings).
    x_upper : ndarray (gridpoints,)
        The final safety bound on ``sdot^2`` at the grid points.
    constraints : tuple of SafetyConstraint
        What was checked, e.g. to :func:`certify` another trajectory against the same requirements.
    success : bool
        The trajectory is certified.
    status : int
        0 certified; otherwise why not (:data:`STATUS`).
    message : str
        What happened, in words: on failure where (gamma, t, site, body region or zone, constraint) and why.
    interval_limits : tuple of ndarray
        ``(interval, s, dq, ddq)``: the path positions between grid points (and their grid intervals, and the path's
        tangent and curvature there, (m, dof)) where the joint acceleration limit was handed to TOPP-RA as a
        constraint of its own (an interval over it twice, see the module docstring); empty arrays when none was.
        With ``x_upper`` they define the discrete problem the last TOPP-RA run solved
        (:func:`planner.time_optimal_reference` takes both).
    jerk_free : Trajectory or None
        With a jerk limit (:func:`retime` ``jerk_limit``): the certified jerk-free TOPP-RA timing whose ``sdot^2``
        the jerk-limited ``trajectory`` stays under at every path position; None otherwise.
    """

    trajectory: Trajectory | None
    certificate: Certificate | None
    duration: float
    iterations: int
    x_upper: np.ndarray
    constraints: tuple = ()
    success: bool = True
    status: int = CERTIFIED
    message: str = STATUS[CERTIFIED]
    kinematic: Callable = field(default=None, repr=False)
    interval_limits: tuple = ()
    jerk_free: Trajectory | None = None

    @cached_property
    def kinematic_trajectory(self) -> Trajectory:
        """The time-optimal trajectory with the joint limits only, same path and grid ("before" retiming).

        Computed when first asked for (one more TOPP-RA run), then kept."""
        return self.kinematic()

    @property
    def kinematic_duration(self) -> float:
        """Duration of :attr:`kinematic_trajectory` [s]."""
        return self.kinematic_trajectory.duration

    @property
    def cycle_time_loss(self) -> float:
        """``duration / kinematic_duration - 1``."""
        return self.duration / self.kinematic_duration - 1.0

    @property
    def hazards(self) -> tuple:
        """The (site, body region, orientation) hazards of the power-and-force-limiting constraints
        (:class:`planner.spec.Hazard`)."""
        return tuple(h for c in self.constraints if c.kind == "pfl" for h in c.hazards)


class CertificationError(ValueError):
    """No certified timing was found; ``.result`` is the :class:`RetimeResult` with the evidence."""

    def __init__(self, result: RetimeResult):
        super().__init__(result.message)
        self.result = result


def constraints_of(robot, safety, joint_limits: JointLimitConstraint | None = None) -> tuple:
    """The safety constraints of ``safety``: a :class:`SafetySpec` (power and force limiting of its hazards), a
    constraint (:class:`planner.SafetyConstraint`), or a sequence of either; all for ``robot``.

    The robot's joint limits at every checked sample (:class:`planner.JointLimitConstraint`) are always one
    of them: ``joint_limits`` if given, else the one in ``safety``, else the robot's own limits; so is its
    position-dependent speed limit when it has one (:class:`planner.position_velocity.PositionVelocityConstraint`)."""
    items = list(safety) if isinstance(safety, (list, tuple)) else [safety]
    if not items:
        raise ValueError("no safety constraint given: pass a planner.SafetySpec or constraints")
    out = []
    for c in items:
        if isinstance(c, SafetySpec):
            c = PFLConstraint(robot, c)
        elif not (hasattr(c, "grid_bound") and hasattr(c, "check")):
            raise ValueError(f"expected a planner.SafetySpec or a safety constraint, got {type(c).__name__}")
        if c.robot is not robot:
            raise ValueError(f"a {c.kind} constraint was built for another robot object ({c.robot.name!r}) than the "
                             f"one it is used with ({robot.name!r}): build it with the same robot")
        out.append(c)
    if joint_limits is not None:
        out = [c for c in out if c.kind != "joint_limits"] + [joint_limits]
    elif not any(c.kind == "joint_limits" for c in out):
        out.append(JointLimitConstraint(robot))
    if getattr(robot, "position_velocity_limit", None) is not None and all(c.kind != "position_velocity" for c in out):
        out.append(PositionVelocityConstraint(robot))  # a robot's position-dependent speed limits: always kept
    return tuple(out)


def _joints(constraints):
    return tuple(sorted({j for c in constraints for j in c.joints}))


def check_points(robot, constraints, t, q, qd, qdd, gamma, *, states=None, pieces=None, **sampling):
    """Every constraint's exact check at given timed samples: the core of every certificate.

    Parameters
    ----------
    robot : robots.Robot
    constraints : sequence of SafetyConstraint
    t : ndarray (n,)
        Sample times [s].
    q, qd, qdd : ndarray (n, nq)
        Joint positions [rad], velocities [rad/s] and accelerations [rad/s^2] at ``t``.
    gamma : ndarray (n,)
        Normalised path position (or time fraction) of each sample, reported for the worst ones.
    states : robots.JointStates, optional
        The pinocchio pass at ``q`` if the caller has it (else computed here, once for every constraint).
    pieces : planner.pieces.TimedPieces, optional
        The trajectory between the samples (:func:`planner.pieces.trajectory_pieces`,
        :func:`planner.pieces.spline_pieces`): the joint velocity and acceleration limits are then bounded over
        every instant; without it they are judged at the samples only (their certificate entries say so).
    **sampling
        How the samples were taken, recorded in the settings (:func:`planner.certificate_settings`).

    Returns
    -------
    certificate : Certificate
    factor : ndarray (n,)
        Per sample, the factor by which ``sdot^2`` must shrink for it to pass (0 where it passes).
    """
    cert, checks = _check_points(robot, constraints, t, q, qd, qdd, gamma, states, sampling, pieces)
    return cert, np.max([c.factor for c in checks], axis=0)


def _check_points(robot, constraints, t, q, qd, qdd, gamma, states, sampling, pieces=None):
    """:func:`check_points` with every constraint's own :class:`planner.Check`."""
    if states is None:
        states = robots.joint_states(robot, q, _joints(constraints))
    points = Points(q, qd, gamma, t, states, qdd, pieces)
    checks = [c.check(points) for c in constraints]
    cert = Certificate(passed=all(c.passed for c in checks), entries=sum((c.entries for c in checks), ()),
                       samples=int(t.size), settings=certificate_settings(robot, constraints, **sampling))
    return cert, checks


def dense_check(robot, trajectory: Trajectory, constraints, samples_per_interval: int = 10, rate: float = 1000.0,
                max_samples: int = MAX_SAMPLES, grid_states=None):
    """The dense exact check of :func:`certify`, with what the engine needs to tighten its bound.

    Parameters
    ----------
    robot, trajectory, samples_per_interval, rate, max_samples
        As in :func:`certify`.
    constraints : sequence of SafetyConstraint
        (:func:`constraints_of`).
    grid_states : robots.JointStates, optional
        The pinocchio pass at the trajectory's grid points, reused for the samples on them.

    Returns
    -------
    certificate : Certificate
    factor : ndarray (N,)
        Per grid interval, the largest factor by which ``sdot^2`` must shrink for its samples to pass (0
        where they pass).
    """
    check_path_limits(robot, path_pieces(trajectory.path))
    cert, checks, _, interval, pieces = _dense_check(robot, trajectory, constraints, samples_per_interval, rate,
                                                     max_samples, grid_states)
    n_int = trajectory.times.size - 1
    factor = interval_factor(np.max([c.factor for c in checks], axis=0), interval, n_int)
    for c in checks:
        pf = getattr(c, "pieces", None)
        if pf is not None:
            factor = np.maximum(factor, interval_factor(pf.factor, pieces.interval, n_int))
    between = between_factor(checks)
    if between is not None:
        factor = np.maximum(factor, interval_factor(between, interval[:-1], n_int))
    return cert, factor


#: Halvings of an interval between checked instants where a constraint's bound between them exceeds its limit while
#: both pass (:func:`refined_check`): down to 1/64 of the sample spacing; what is still open after that is tightened.
MAX_REFINEMENTS = 6


def _open_intervals(checks) -> np.ndarray | None:
    """Intervals between consecutive samples (n - 1,) where some constraint's bound exceeds its limit
    (:attr:`planner.Check.between`); None when no constraint bounds between samples."""
    out = None
    for c in checks:
        between = getattr(c, "between", None)
        if between is None:
            continue
        # an interval the stated quantities give no bound on (inf) is not made one by halving it: its entry says so
        open_ = (between > 1.0) & np.isfinite(between)
        out = open_ if out is None else (out | open_)
    return out


def between_factor(checks) -> np.ndarray | None:
    """Per interval between consecutive samples (n - 1,), the largest bound ratio over 1 of the constraints'
    bounds between samples (:attr:`planner.Check.between`; 0 where none exceeds 1): by what ``sdot^2`` must shrink
    there."""
    out = None
    for c in checks:
        between = getattr(c, "between", None)
        if between is None:
            continue
        # a bound the stated quantities do not give (inf) is no reason to slow down: its entry says so instead
        f = np.where((between > 1.0) & np.isfinite(between), np.maximum(between, 1.0 + 1e-6), 0.0)
        out = f if out is None else np.maximum(out, f)
    return out


def refined_check(robot, constraints, t, evaluate, pieces, sampling, states=None):
    """Every constraint's check at the time-ordered samples ``t``, and more instants where a bound between two of them
    exceeds its limit while both pass (their midpoint, halving up to :data:`MAX_REFINEMENTS` times).

    Each halving checks only what it adds: the constraints that bound between samples, on the runs of intervals
    still open and their new midpoints (:func:`_local_runs`); the certificate is then one check of every constraint
    at the final samples.

    Parameters
    ----------
    robot : robots.Robot
    constraints : sequence of SafetyConstraint
    t : ndarray (n,)
        Increasing sample times [s].
    evaluate : callable
        ``evaluate(t) -> (q, qd, qdd, gamma, s)`` at any times (``s`` the path position, or None).
    pieces : planner.pieces.TimedPieces
    sampling : dict
        How the samples were taken (the certificate's settings).
    states : robots.JointStates, optional
        The pinocchio pass at ``t`` if the caller has it.

    Returns
    -------
    certificate, checks, t, s (or None), states
        Of the final sample set.
    """
    joints = _joints(constraints)
    q, qd, qdd, gamma, s = evaluate(t)
    if states is None:
        states = robots.joint_states(robot, q, joints)
    cert, checks = _check_points(robot, constraints, t, q, qd, qdd, gamma, states, dict(sampling, refinements=0),
                                 pieces)
    bounding = [c for c, k in zip(constraints, checks) if k.between is not None]
    open_ = _open_intervals(checks)
    excess = _excess(checks)
    rounds = 0
    while open_ is not None and open_.any() and rounds < MAX_REFINEMENTS:
        rounds += 1
        idx = np.nonzero(open_)[0]
        parent = excess[idx]
        tn = 0.5 * (t[idx] + t[idx + 1])
        qn, qdn, qddn, gn, sn = evaluate(tn)
        statesn = robots.joint_states(robot, qn, joints)
        # the merged sample set: every old sample, each new one after the start of its interval
        order = np.argsort(np.r_[np.arange(t.size, dtype=float), idx + 0.5], kind="stable")
        t = np.r_[t, tn][order]
        q, qd, qdd, gamma = (np.r_[q, qn][order], np.r_[qd, qdn][order], np.r_[qdd, qddn][order],
                             np.r_[gamma, gn][order])
        s = None if s is None else np.r_[s, sn][order]
        states = robots.JointStates.concatenate([states, statesn]).take(order)
        # the halves of each open interval, in the merged set: k and k + 1 for its midpoint at merged index k
        mid = np.nonzero(order >= order.size - idx.size)[0]
        halves = np.zeros(t.size - 1, dtype=bool)
        halves[mid - 1] = halves[mid] = True
        local, inner = _local_runs(halves)
        sub = Points(q[local], qd[local], gamma[local], t[local], states.take(local), qdd[local], pieces, inner)
        sub_checks = [c.check(sub) for c in bounding]
        open_ = np.zeros(t.size - 1, dtype=bool)
        open_[local[:-1][inner]] = _open_intervals(sub_checks)[inner]
        excess = np.zeros(t.size - 1)
        excess[local[:-1][inner]] = _excess(sub_checks)[inner]
        # a half whose excess over the limit did not shrink to 3/4 of its interval's is not halved again: what is
        # left there does not come from the interval's length (the engine slows the motion there instead)
        before = np.zeros(t.size - 1)
        before[mid - 1] = before[mid] = parent
        open_ &= excess <= 0.75 * before
    if rounds:  # the certificate of the final samples (the bounds between them are the constraints' own again)
        cert, checks = _check_points(robot, constraints, t, q, qd, qdd, gamma, states,
                                     dict(sampling, refinements=rounds), pieces)
    return cert, checks, t, s, states


def _excess(checks) -> np.ndarray | None:
    """Per interval between consecutive samples, how far the largest finite bound of the constraints that bound
    between samples exceeds its limit (0 where none does); None when none bounds between samples."""
    out = None
    for c in checks:
        between = getattr(c, "between", None)
        if between is None:
            continue
        e = np.where(np.isfinite(between), np.maximum(between - 1.0, 0.0), 0.0)
        out = e if out is None else np.maximum(out, e)
    return out


def _local_runs(marked):
    """The samples of the runs of marked intervals (n - 1,) of a time-ordered set: their indices (m,) in order, and
    which of the m - 1 consecutive pairs are marked intervals (not the step from one run to the next)."""
    start = np.nonzero(marked)[0]
    local = np.unique(np.r_[start, start + 1])
    inner = np.diff(local) == 1
    inner &= marked[local[:-1]]
    return local, inner


def _dense_check(robot, trajectory, constraints, samples_per_interval, rate, max_samples, grid_states):
    """:func:`dense_check` with every constraint's own check, each sample's path position and grid interval, and the
    trajectory's pieces (:func:`planner.pieces.trajectory_pieces`)."""
    t = sample_times(trajectory, samples_per_interval, rate, max_samples=max_samples)
    at_grid = np.searchsorted(t, trajectory.times)  # sample_times holds every grid time exactly
    s0, s1 = trajectory.gridpoints[0], trajectory.gridpoints[-1]

    def evaluate(tt, exact_grid=None):
        s, sd, sdd = trajectory.path_state(tt)
        if exact_grid is not None:
            s[exact_grid] = trajectory.gridpoints
        dq_ds = trajectory.path(s, 1)
        qdd = trajectory.path(s, 2) * (sd * sd)[:, None] + dq_ds * sdd[:, None]
        return trajectory.path(s), dq_ds * sd[:, None], qdd, (s - s0) / (s1 - s0), s

    q, qd, qdd, gamma, s = evaluate(t, at_grid)
    joints = _joints(constraints)
    if grid_states is not None:  # the grid points' pinocchio pass is reused: only the other samples need one
        rest = np.ones(t.size, dtype=bool)
        rest[at_grid] = False
        first = np.r_[at_grid, np.nonzero(rest)[0]]  # grid points first, then every other sample
        states = robots.joint_states(robot, q[first], joints, known=grid_states)
        states = states.take(np.argsort(first))  # back in time order
    else:
        states = robots.joint_states(robot, q, joints)
    known = {"t": t, "values": (q, qd, qdd, gamma, s)}

    def evaluate_once(tt):  # the initial samples are computed above (grid points exactly on the grid)
        if tt is known["t"]:
            return known["values"]
        return evaluate(tt)

    # a TOPP-RA timing's pieces, or those a timing of another kind gives itself (planner.jerk.JerkTrajectory)
    pieces = trajectory.pieces() if hasattr(trajectory, "pieces") else trajectory_pieces(trajectory)
    cert, checks, t, s, _ = refined_check(robot, constraints, t, evaluate_once, pieces,
                                          dict(samples_per_interval=samples_per_interval, rate_hz=rate,
                                               interpolation=getattr(trajectory, "interpolation",
                                                                     TOPPRA_INTERPOLATION)), states)
    interval = np.clip(np.searchsorted(trajectory.gridpoints, s, side="right") - 1, 0, trajectory.times.size - 2)
    return cert, checks, s, interval, pieces


def certify(robot, trajectory: Trajectory, safety, *, samples_per_interval: int = 10, rate: float = 1000.0,
            max_samples: int = MAX_SAMPLES) -> Certificate:
    """Exact dense check of a TOPP-RA timed trajectory against safety constraints.

    Parameters
    ----------
    robot : robots.Robot
    trajectory : Trajectory
    safety : SafetySpec, SafetyConstraint or sequence of them
        E.g. ``result.constraints`` of a retime.
    samples_per_interval, rate : int, float
        At least this many samples per grid interval, and every ``1/rate`` s (:func:`planner.sample_times`).
    max_samples : int
        More samples raise ``ValueError`` (before anything large is allocated).

    Returns
    -------
    Certificate
    """
    _check_sampling(samples_per_interval, rate)
    return dense_check(robot, trajectory, constraints_of(robot, safety), samples_per_interval, rate, max_samples)[0]


def _check_sampling(samples_per_interval, rate):
    if not (isinstance(samples_per_interval, (int, np.integer)) and samples_per_interval >= 1):
        raise ValueError(f"samples_per_interval must be an integer >= 1, got {samples_per_interval!r}")
    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rate must be a positive number of Hz, got {rate!r}")


def retime(robot, waypoints, safety, *, times=None, path_tolerance=None, gridpoints: int = 1000, velocity_limit=None,
           acceleration_limit=None, torque_limit=None, jerk_limit=None, samples_per_interval: int = 10,
           rate: float = 1000.0, max_iterations: int = 20, max_samples: int = MAX_SAMPLES) -> RetimeResult:
    """The fastest trajectory along the path that every safety constraint certifies.

    Parameters
    ----------
    robot : robots.Robot
    waypoints : array_like (M, dof), toppra path, or callable q(s)
        The geometric path (see :func:`planner.as_path`).
    safety : SafetySpec, SafetyConstraint or sequence of them
        A spec: every hypothetical collision of its sites with its body regions within the ISO/TS 15066
        limits (:class:`planner.PFLConstraint`). Constraints combine, e.g.
        ``[spec, planner.ssm.ZoneConstraint(robot, spec, zones)]``.
    times : array_like (M,), optional
        Waypoint time stamps [s] (parametrise the spline only; the timing is recomputed).
    path_tolerance : float, optional
        [rad]. The geometric path keeps within this distance (infinity norm in joint space: the largest joint
        difference) of the polyline through the waypoints at every point: it runs on the straight segments and
        turns each corner on a circular blend, as a planner's collision-checked path needs; noise and over-dense
        samples within it are smoothed away (:mod:`planner.blend`). The certificate checks the distance at every
        dense sample (:class:`planner.corridor.PathCorridor`, entries of kind ``"path"``). Waypoints only.
        Default None: a cubic spline through every waypoint, the faithful choice for dense samples of a smooth
        path such as inverse kinematics along a Cartesian line; a :class:`planner.blend.PathWarning` says when
        that spline leaves the polyline by more than :data:`planner.blend.CORRIDOR_WARNING` or follows noise.
    gridpoints : int
        Number of TOPP-RA grid points (>= 3).
    velocity_limit, acceleration_limit : float or array_like (dof,), optional
        Joint limits [rad/s], [rad/s^2]; default the robot's own.
    torque_limit : float or array_like (dof,), optional
        Joint torque limits [N m] (pinocchio inverse dynamics); default none.
    jerk_limit : float or array_like (dof,), optional
        Joint jerk limits [rad/s^3] (e.g. ``robot.jerk_limit``, the Panda's and FR3's from libfranka; Universal
        Robots and KUKA publish none). The certified TOPP-RA timing is then timed again with a continuous
        acceleration, every joint jerk within its limit and zero velocity and acceleration at both ends, never faster
        than the TOPP-RA timing at any point of the path (:mod:`planner.jerk`), and certified the same way, the jerk
        over every instant; the path must be C^2 (a spline through waypoints is; with ``path_tolerance`` the corners
        get C^2 polynomial blends). Default none: TOPP-RA's timing, whose acceleration steps.
    samples_per_interval, rate : int, float
        Dense re-check: at least this many samples per grid interval, and at ``rate`` [Hz].
    max_iterations : int
        TOPP-RA runs with the safety bound before giving up (>= 1).
    max_samples : int
        Most dense samples the certificate may evaluate (:data:`planner.MAX_SAMPLES`); beyond it a clear
        ``ValueError`` instead of an hour-long check or an exhausted memory.

    Returns
    -------
    RetimeResult
        Certified (``success`` True). ``kinematic_duration`` (the joint-limits-only optimum) is computed
        when first read.

    Raises
    ------
    CertificationError
        (a ``ValueError``) when no certified timing is found; its ``result`` holds the last trajectory,
        certificate and bound, with ``status`` and ``message``.
    ValueError
        On bad input, or a path that cannot be timed within the joint limits alone.
    """
    check_gridpoints(gridpoints)
    if not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
        raise ValueError(f"max_iterations must be an integer >= 1, got {max_iterations!r}")
    _check_sampling(samples_per_interval, rate)
    if (gridpoints - 1) * samples_per_interval + 1 > max_samples:
        raise too_many_samples((gridpoints - 1) * samples_per_interval + 1,
                               f"{gridpoints - 1} grid intervals x {samples_per_interval}", max_samples)
    jerk = None if jerk_limit is None else limit_array(robot, "jerk_limit", jerk_limit, None)
    path = as_path(waypoints, robot.nq, times, path_tolerance, smooth=jerk is not None)
    constraints = constraints_of(robot, safety, JointLimitConstraint(robot, velocity_limit, acceleration_limit,
                                                                     torque_limit))
    if path_tolerance is not None:
        constraints = constraints + (PathCorridor(robot, path.waypoints, path.tolerance, path),)
    elif not callable(waypoints):  # waypoints (a toppra path and q(s) are callables): the spline through them
        for line in spline_warnings(np.asarray(waypoints, float), path):
            warnings.warn(line, PathWarning, stacklevel=2)
    s0, s1 = path.path_interval
    pp = path_pieces(path)
    check_path_limits(robot, pp, None if callable(waypoints) else waypoints)
    joint_limits = next(c for c in constraints if c.kind == "joint_limits")
    grid = refine_grid(pp, grid_of(path, gridpoints), joint_limits.velocity_limit, joint_limits.acceleration_limit,
                       max_new=gridpoints)
    gamma = (grid - s0) / (s1 - s0)
    q, dq = path(grid), path(grid, 1)
    kinematic = joint_limit_constraints(robot, velocity_limit, acceleration_limit, torque_limit)

    def kinematic_only():
        sd = solve_sdot(kinematic, path, grid)
        if sd is None:
            raise ValueError("the path cannot be timed even with the joint limits alone (velocity, acceleration"
                             + (", torque" if torque_limit is not None else "") + "): toppra found no solution")
        return Trajectory.from_sdot(path, grid, sd)

    grid_states = robots.joint_states(robot, q, _joints(constraints))
    points = Points(q, dq, gamma, None, grid_states)
    bounds = [c.grid_bound(points) for c in constraints]
    per = np.array([b.x_upper for b in bounds])
    which = np.argmin(per, axis=0)
    x_upper = finite_bound(robot, velocity_limit, dq, np.min(per, axis=0))  # finite where nothing limits

    def where(i):
        return f"at gamma = {gamma[i]:.3f} ({pp.describe(grid[i])}), where {bounds[which[i]].describe(i)},"

    def result(trajectory, cert, iteration, status, message):
        positions = tuple(np.concatenate([empty[m]] + [held[k][m] for k in exact]) for m in range(4))
        return RetimeResult(trajectory, cert, trajectory.duration if trajectory is not None else math.nan, iteration,
                            x_upper.copy(), constraints, status == CERTIFIED, status, message, kinematic_only,
                            positions)

    # constraints that can hand TOPP-RA their own limits at path positions between grid points (the joint
    # acceleration and torque, which depend on sddot: JointLimitConstraint.interval_constraints); per such
    # constraint the grid intervals already tightened for it, and the (interval, s, dq, ddq) positions handed over
    exact = [k for k, c in enumerate(constraints) if hasattr(c, "interval_constraints")]
    n_int = grid.size - 1
    empty = (np.zeros(0, dtype=int), np.zeros(0), np.zeros((0, robot.nq)), np.zeros((0, robot.nq)))
    tightened = {k: np.zeros(0, dtype=int) for k in exact}
    held = {k: empty for k in exact}
    trajectory = cert = None
    for iteration in range(1, max_iterations + 1):
        rows = [r for k in exact if held[k][0].size for r in constraints[k].interval_constraints(path, grid, *held[k])]
        sd = solve_sdot(kinematic + rows + [SdotBound(x_upper)], path, grid)
        if sd is None:
            kinematic_only()  # raises if the joint limits alone cannot time the path
            i = int(np.argmin(x_upper[1:-1])) + 1
            raise CertificationError(result(trajectory, cert, iteration, 2, (
                f"cannot certify: {where(i)} allows sdot^2 <= {x_upper[i]:.3g} only, and no motion along the path "
                f"meets that together with the joint limits")))
        stuck = (sd[:-1] + sd[1:]) <= 0
        if stuck.any():
            i = int(np.argmax(stuck))
            i = i if x_upper[i] <= x_upper[i + 1] else i + 1
            raise CertificationError(result(trajectory, cert, iteration, 4, (
                f"cannot certify: the robot must stand still {where(i)} since any motion there exceeds that limit")))
        trajectory = Trajectory.from_sdot(path, grid, sd)
        cert, checks, s, interval, pieces = _dense_check(robot, trajectory, constraints, samples_per_interval, rate,
                                                         max_samples, grid_states)
        if cert.passed:
            out = result(trajectory, cert, iteration, CERTIFIED, STATUS[CERTIFIED])
            if jerk is None:
                return out
            from .jerk import certified_jerk_timing  # the jerk-limited timing under this one's sdot^2

            return certified_jerk_timing(robot, out, jerk, samples_per_interval=samples_per_interval, rate=rate,
                                         max_iterations=max_iterations, max_samples=max_samples)
        piece_checks = [getattr(c, "pieces", None) for c in checks]
        between = between_factor(checks)
        if not (np.any(np.max([c.factor for c in checks], axis=0) > 0)
                or any(pf is not None and np.any(pf.factor > 0) for pf in piece_checks)
                or (between is not None and np.any(between > 0))):
            failed = max((e for e in cert.entries if not e.passed), key=lambda e: e.ratio)
            raise CertificationError(result(trajectory, cert, iteration, 3, (
                f"cannot certify: {failed.summary()}, and slowing down does not remove it")))
        factor = np.zeros(s.size)  # per sample, by what sdot^2 must shrink: the bound's tightening
        on_pieces = np.zeros(n_int)  # per grid interval, the same from the pieces' exact bounds
        for k, c in enumerate(checks):
            pf = piece_checks[k]
            if pf is not None and np.any(pf.factor > 0):
                f = pf.factor
                if k in exact and pf.dynamic.any():
                    # an interval over the acceleration limit again gets the limit itself where its largest
                    # value is attained (see below); a place already handed over is tightened instead
                    p, s_w, d1, d2 = pf.held
                    again = np.isin(pieces.interval[p], tightened[k]) & ~np.isin(s_w, held[k][1])
                    newly = np.zeros(pieces.size, dtype=bool)
                    newly[p[again]] = True
                    f = np.where(newly, pf.velocity_factor, pf.factor)
                    held[k] = tuple(np.concatenate([old, new]) for old, new in
                                    zip(held[k], (pieces.interval[p[again]], s_w[again], d1[again], d2[again])))
                    tightened[k] = np.union1d(tightened[k], pieces.interval[pf.dynamic & ~newly])
                on_pieces = np.maximum(on_pieces, interval_factor(f, pieces.interval, n_int))
            dynamic = getattr(c, "dynamic", None) if k in exact else None
            if dynamic is None or not dynamic.any():
                factor = np.maximum(factor, c.factor)
                continue
            # Over an acceleration or torque limit. The first time on an interval its bound is tightened by the
            # factor, as for every limit. A lower bound on sdot^2 does not hold sddot down, though: TOPP-RA
            # spends what it frees on sddot, and a neighbour's tightening steepens the interval. So an interval
            # over the limit again hands TOPP-RA the limit itself at the failing samples' path positions (exact
            # for the constant-sddot timing), whatever the bound; its bound is then tightened for the velocity
            # only. A grid point or a position TOPP-RA already has (only round-off can fail there) is tightened.
            s_held = held[k][1]
            again = dynamic & np.isin(interval, tightened[k])
            new = again & ~np.isin(s, s_held) & (s != grid[interval])
            factor = np.maximum(factor, np.where(new, c.velocity_factor, c.factor))
            held[k] = tuple(np.concatenate([old, add]) for old, add in
                            zip(held[k], (interval[new], s[new], path(s[new], 1).reshape(-1, robot.nq),
                                          path(s[new], 2).reshape(-1, robot.nq))))
            tightened[k] = np.union1d(tightened[k], interval[dynamic & ~new])
        factor = np.maximum(interval_factor(factor, interval, n_int), on_pieces)
        if between is not None:  # bounds still over the limit between samples after the refinements
            factor = np.maximum(factor, interval_factor(between, interval[:-1], n_int))
        for i in np.nonzero(factor > 0)[0]:
            for j in (i, i + 1):
                x_upper[j] = min(x_upper[j], sd[j] ** 2 / factor[i] * (1.0 - MARGIN))
    failed = max((e for e in cert.entries if not e.passed), key=lambda e: e.ratio)
    raise CertificationError(result(trajectory, cert, max_iterations, 1, (
        f"cannot certify after {max_iterations} tightenings: {failed.summary()}")))
