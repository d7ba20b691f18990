"""Offline speed and separation monitoring: TOPP-RA retiming of a path under v_allow for every site and zone,
and the dense certificate (speed, and the exact PFL contact force and pressure) of a timed trajectory."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import vsensor as vs

from ..retime import (MARGIN, _check_gridpoints, _finite_bound, _kinematic_constraints, _SafetyBound, _solve,
                      check_position_limits, sample_times)
from ..spec import SafetySpec
from ..trajectory import Trajectory, as_path
from .approach import _approach, _pairs, _pfl_closing, _site_states
from .separation import DEFAULT_SEPARATION, SeparationModel, _allowed, _model, contact_speed
from .zones import _zones

__all__ = ["SPEED_TOLERANCE", "SSMCertificate", "SSMRetimeResult", "ZoneReport", "certify", "retime"]


@dataclass(frozen=True)
class ZoneReport:
    """Certificate entry of one (site, zone) pair.

    Attributes
    ----------
    site, zone : str
    speed_ratio : float
        Worst closing speed / v_allow(d) over the dense samples (<= 1 passes; 0 if never closing).
    worst_time, worst_gamma : float
        Time [s] and normalised path position of that sample.
    worst_distance, worst_closing_speed, worst_allowed_speed, worst_pfl_speed : float
        Separation [m], closing speed [m/s], v_allow [m/s] and v_PFL [m/s] there.
    min_distance : float
        Smallest separation along the motion [m].
    contact_speed : float
        Largest speed [m/s] at which the site would reach the person if it braked as modelled.
    force_ratio, pressure_ratio : float
        Worst exact peak force / limit and pressure / limit of those contacts (:func:`vsensor.peak`),
        over the exposed body regions; 0 with ``pfl=False`` (no contact allowed: the speed ratio is the check).
    passed : bool
    """

    site: str
    zone: str
    speed_ratio: float
    worst_time: float
    worst_gamma: float
    worst_distance: float
    worst_closing_speed: float
    worst_allowed_speed: float
    worst_pfl_speed: float
    min_distance: float
    contact_speed: float
    force_ratio: float
    pressure_ratio: float
    passed: bool


@dataclass(frozen=True)
class SSMCertificate:
    """Dense re-check of a trajectory against speed and separation (and PFL at contact).

    Attributes
    ----------
    passed : bool
    reports : tuple of ZoneReport
        One per (site, zone).
    samples : int
        Number of time samples checked.
    settings : dict
        Separation model, PFL on/off, tolerance, sampling, spec.
    """

    passed: bool
    reports: tuple
    samples: int
    settings: dict = field(default_factory=dict)

    def worst(self) -> ZoneReport:
        """The entry with the largest speed ratio."""
        return max(self.reports, key=lambda r: r.speed_ratio)


@dataclass(frozen=True)
class SSMRetimeResult:
    """Output of :func:`retime` (the attributes of :class:`planner.RetimeResult` that apply).

    Attributes
    ----------
    trajectory : Trajectory
    certificate : SSMCertificate
    duration, kinematic_duration : float
        Safe and kinematic-only time-optimal durations [s].
    kinematic_trajectory : Trajectory
    iterations : int
    x_upper : ndarray (gridpoints,)
        Final bound on sdot^2 at the grid points.
    zones : tuple
    separation : SeparationModel
    """

    trajectory: Trajectory
    certificate: SSMCertificate
    duration: float
    kinematic_duration: float
    kinematic_trajectory: Trajectory
    iterations: int
    x_upper: np.ndarray
    zones: tuple = ()
    separation: SeparationModel = DEFAULT_SEPARATION

    @property
    def cycle_time_loss(self) -> float:
        """``duration / kinematic_duration - 1``."""
        return self.duration / self.kinematic_duration - 1.0


#: Relative tolerance of the dense speed check (round-off of the closed form).
SPEED_TOLERANCE = 1e-9


def _evaluate(robot, q, dq, spec, zones, m, pfl):
    """Per zone: (pairs, approach quantities (:func:`_approach`), v_PFL as a closing speed, v_allow), (N, S)."""
    out = []
    cache = {}
    for z in zones:
        pairs = _pairs(robot, spec, z.body_region)
        key = pairs.sites
        if key not in cache:
            cache[key] = _site_states(robot, q, dq, pairs.sites)
        pos, vel, A, axis = cache[key]
        ap = _approach(pos, vel, A, axis, z.nearest(pos), pairs.radius)
        vp = _pfl_closing(pairs, ap) if pfl else np.zeros_like(ap["distance"])
        out.append((pairs, ap, vp, _allowed(m, ap["distance"], vp)))
    return out


def certify(robot, trajectory: Trajectory, spec: SafetySpec, zones, separation: SeparationModel | None = None, *,
            pfl: bool = True, samples_per_interval: int = 10, rate: float = 1000.0):
    """Dense check of a timed trajectory against speed and separation monitoring (+ PFL at contact).

    At every sample (:func:`planner.sample_times`), site and zone: closing speed <= v_allow(d) (relative
    tolerance :data:`SPEED_TOLERANCE`), and the contact the braking model predicts
    (:func:`contact_speed`) within the ISO/TS 15066 limits by the exact :func:`vsensor.peak`.

    Returns
    -------
    certificate : SSMCertificate
    violations : ndarray (k, 2)
        Grid intervals with a sample over v_allow and the worst (closing / v_allow) there.
    """
    m = _model(separation)
    zones, names = _zones(zones)
    t = sample_times(trajectory, samples_per_interval, rate)
    s, sd, _ = trajectory.path_state(t)
    q, qd = trajectory.path(s), trajectory.path(s, 1) * sd[:, None]
    s0, s1 = trajectory.gridpoints[0], trajectory.gridpoints[-1]
    gamma = (s - s0) / (s1 - s0)
    check_position_limits(robot, q, gamma)
    interval = np.clip(np.searchsorted(trajectory.gridpoints, s, side="right") - 1, 0, trajectory.times.size - 2)
    worst_interval = np.zeros(trajectory.times.size - 1)
    reports = []
    for z, name, (pairs, ap, vp, va) in zip(zones, names, _evaluate(robot, q, qd, spec, zones, m, pfl)):
        dist, closing = ap["distance"], ap["closing"]
        c = np.maximum(closing, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(c > 0, c / np.where(va > 0, va, 0.0), 0.0)
        # a non-finite state or limit is never taken as safe
        ratio[~np.isfinite(closing) | ~np.isfinite(dist) | np.isnan(va) | np.isnan(ratio)] = np.inf
        over = ratio > 1.0 + SPEED_TOLERANCE
        if over.any():
            np.maximum.at(worst_interval, interval[over.any(axis=1)], np.max(np.where(over, ratio, 0.0), axis=1)[over.any(axis=1)])
        vc = contact_speed(c, dist, m)
        # the same contact seen by the link model: speed along u scales with the closing speed
        with np.errstate(divide="ignore", invalid="ignore"):
            vc_u = np.where((ap["normal"] > 0) & (c > 0), vc * ap["normal"] / np.where(c > 0, c, 1.0), 0.0)
        for j, site in enumerate(pairs.sites):
            i = int(np.argmax(ratio[:, j]))
            f_ratio = p_ratio = 0.0
            if pfl:
                for hz in pairs.hazards[j]:
                    for inv, speed in ((ap["inv_n"], vc), (ap["inv_u"], vc_u)):
                        res = vs.peak(hz.contact, 1.0 / np.maximum(inv[:, j], 1e-300), hz.human_mass, speed[:, j])
                        f_ratio = max(f_ratio, float(np.max(np.asarray(res.force) / hz.force_limit)))
                        p_ratio = max(p_ratio, float(np.max(np.asarray(res.pressure) / hz.pressure_limit)))
            ok = (not over[:, j].any()) and f_ratio <= 1.0 and p_ratio <= 1.0
            reports.append(ZoneReport(site=site, zone=name, speed_ratio=float(ratio[i, j]), worst_time=float(t[i]),
                                      worst_gamma=float(gamma[i]), worst_distance=float(dist[i, j]),
                                      worst_closing_speed=float(c[i, j]), worst_allowed_speed=float(va[i, j]),
                                      worst_pfl_speed=float(vp[i, j]), min_distance=float(np.min(dist[:, j])),
                                      contact_speed=float(np.max(vc[:, j])), force_ratio=f_ratio,
                                      pressure_ratio=p_ratio, passed=bool(ok)))
    settings = {"separation": m.summary(), "pfl": bool(pfl), "speed_tolerance": SPEED_TOLERANCE,
                "samples_per_interval": samples_per_interval, "rate_hz": rate, "contact": spec.contact,
                "limits": spec.limit_set, "robot": robot.name, "energy_margin": MARGIN,
                "armature_kg_m2": np.asarray(robot.model.armature).tolist(), "robot_sources": robot.sources,
                "direction": "site to nearest zone point; inside a zone: whole speed, largest effective mass",
                "solver": "vsensor.peak energy method (exact, undamped)"}
    cert = SSMCertificate(passed=all(r.passed for r in reports), reports=tuple(reports), samples=int(t.size),
                          settings=settings)
    bad = np.nonzero(worst_interval > 0)[0]
    return cert, np.column_stack([bad, worst_interval[bad]])


def retime(robot, waypoints, spec: SafetySpec, zones, *, separation: SeparationModel | None = None, pfl: bool = True,
           times=None, gridpoints: int = 1000, velocity_limit=None, acceleration_limit=None, torque_limit=None,
           samples_per_interval: int = 10, rate: float = 1000.0, max_iterations: int = 20) -> SSMRetimeResult:
    """Fastest motion along the path that keeps every site within v_allow of every human zone.

    At each grid point, per site and zone, ``sdot^2 <= (1 - MARGIN) (v_allow(d) / c)^2`` with ``c`` the
    closing speed per unit ``sdot`` (only where ``c > 0``); TOPP-RA with the joint limits; then the
    dense :func:`certify`. Where a sample exceeds ``v_allow``, the bound is tightened on that grid
    interval and TOPP-RA runs again (as :func:`planner.retime`). Motion away from every zone is not
    limited (no PFL bound without distance credit: use :func:`planner.retime` for PFL alone).

    Parameters
    ----------
    robot : robots.Robot
    waypoints : array_like (M, dof), toppra path, or callable q(s)
    spec : SafetySpec
        Sites, contact and limit set; body regions of zones without their own.
    zones : zone or sequence of PointZone, BoxZone, CapsuleZone
    separation : SeparationModel, optional
        Default :data:`DEFAULT_SEPARATION`.
    pfl : bool
        True (default): combined SSM + PFL. False: SSM only (``v_PFL = 0``, stop before contact).
    times, gridpoints, velocity_limit, acceleration_limit, torque_limit, samples_per_interval, rate, max_iterations
        As in :func:`planner.retime`.

    Returns
    -------
    SSMRetimeResult
    """
    m = _model(separation)
    zones, _ = _zones(zones)
    if not isinstance(spec, SafetySpec):
        raise ValueError(f"spec must be a planner.SafetySpec, got {type(spec).__name__}")
    _check_gridpoints(gridpoints)
    if not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
        raise ValueError(f"max_iterations must be an integer >= 1, got {max_iterations!r}")
    path = as_path(waypoints, robot.nq, times)
    s0, s1 = path.path_interval
    grid = np.linspace(s0, s1, gridpoints)
    check_position_limits(robot, path(grid), (grid - s0) / (s1 - s0))
    kinematic = _kinematic_constraints(robot, velocity_limit, acceleration_limit, torque_limit)
    sd_kin = _solve(kinematic, path, grid)
    if sd_kin is None:
        raise ValueError("the path cannot be timed even with the joint limits alone: toppra found no solution")
    kinematic_trajectory = Trajectory.from_sdot(path, grid, sd_kin)
    q, dq = path(grid), path(grid, 1)
    x_upper = np.full(grid.size, np.inf)
    where = [None] * grid.size
    for z, (pairs, ap, vp, va) in zip(zones, _evaluate(robot, q, dq, spec, zones, m, pfl)):
        dist, closing = ap["distance"], ap["closing"]
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = np.where(closing > 0, (1.0 - MARGIN) * (va / np.where(closing > 0, closing, 1.0)) ** 2, np.inf)
        j = np.argmin(bound, axis=1)
        b = bound[np.arange(grid.size), j]
        tighter = b < x_upper
        for i in np.nonzero(tighter)[0]:
            where[i] = (pairs.sites[j[i]], z.name, float(dist[i, j[i]]))
        x_upper = np.minimum(x_upper, b)
    x_upper = _finite_bound(robot, velocity_limit, dq, x_upper)
    for iteration in range(1, max_iterations + 1):
        sd = _solve(kinematic + [_SafetyBound(x_upper)], path, grid)
        if sd is None:
            i = int(np.argmin(x_upper[1:-1])) + 1
            site, zone, d = where[i] or ("?", "?", float("nan"))
            raise ValueError(
                f"cannot certify: at gamma = {(grid[i] - s0) / (s1 - s0):.3f} site {site!r} is {d:.3f} m from zone "
                f"{zone!r} and may close in at sdot^2 <= {x_upper[i]:.3g} only; no motion along the path meets that "
                f"with the joint limits" + ("" if pfl else " (SSM only: the robot must stop inside the protective "
                                                           "distance)"))
        stuck = (sd[:-1] + sd[1:]) <= 0
        if stuck.any():
            i = int(np.argmax(stuck))
            site, zone, d = where[i] or where[i + 1] or ("?", "?", float("nan"))
            raise ValueError(
                f"cannot certify: the robot must stand still at gamma = {(grid[i] - s0) / (s1 - s0):.3f}, where site "
                f"{site!r} is {d:.3f} m from zone {zone!r} and moving on closes in on it"
                + ("" if pfl else " (SSM only: no approach is allowed inside the protective distance)"))
        trajectory = Trajectory.from_sdot(path, grid, sd)
        cert, violations = certify(robot, trajectory, spec, zones, m, pfl=pfl,
                                   samples_per_interval=samples_per_interval, rate=rate)
        if cert.passed:
            return SSMRetimeResult(trajectory, cert, trajectory.duration, kinematic_trajectory.duration,
                                   kinematic_trajectory, iteration, x_upper, zones, m)
        if violations.size == 0:  # a PFL contact check failed with the speeds in bounds: cannot happen by design
            w = min(cert.reports, key=lambda r: r.passed)
            raise ValueError(f"cannot certify: site {w.site!r} near zone {w.zone!r} would reach the person at "
                             f"{w.contact_speed:.3g} m/s, {max(w.force_ratio, w.pressure_ratio):.4f} x its limit")
        for idx, ratio in violations:
            i = int(idx)
            for k in (i, i + 1):
                x_upper[k] = min(x_upper[k], sd[k] ** 2 / ratio ** 2 * (1.0 - MARGIN))
    w = cert.worst()
    raise ValueError(f"cannot certify after {max_iterations} tightenings: site {w.site!r} still closes in on zone "
                     f"{w.zone!r} at {w.speed_ratio:.6f} x v_allow at gamma = {w.worst_gamma:.3f}")
