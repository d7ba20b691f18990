"""Safety-constrained TOPP-RA retiming with an exact re-check (the certificate).

For a hazard (site, body region) the collision at path position ``s`` moving at path speed ``sdot``
transfers the energy ``1/2 mu (u . J q')^2 sdot^2`` (``mu`` the reduced mass of the robot's effective
mass at the site and the body part's, ``u`` the collision direction). The undamped collision keeps
both ISO limits exactly when that energy stays below the hazard's energy budget ``E*``
(:func:`vsensor.energy_budget`), so the limits are an upper bound on ``x = sdot^2``:

    x <= E* / e(s),   e(s) = 1/2 mu (u . J q')^2 ,        (min over all hazards)

exact, with no surrogate fit: ``E*`` is one number per (impactor, region, limit set), computed from
the exact contact model once. The bound enters TOPP-RA as the ``xbound`` of a
``toppra.constraint.LinearConstraint``, next to toppra's joint velocity and acceleration
constraints. It holds at grid points only; the retimed trajectory is then sampled densely (at least
``samples_per_interval`` per grid interval and at the controller rate) and every sample and hazard
is evaluated with the exact model (:func:`vsensor.peak`). Where a sample exceeds a limit the bound is
tightened on that grid interval and TOPP-RA runs again, until the dense check passes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import toppra.algorithm as algo
import toppra.constraint as constraint

import robots
import vsensor as vs

from .spec import Hazard, SafetySpec, resolve
from .trajectory import Trajectory, as_path

#: Energy margin of the grid bound: ``x <= (1 - MARGIN) E*/e``, so table round-off can never tip a
#: sample over the limit.
MARGIN = 1e-4


class _SafetyBound(constraint.LinearConstraint):
    """A toppra constraint that is only an upper bound on ``x = sdot^2`` at each grid point."""

    def __init__(self, x_upper: np.ndarray):
        super().__init__()
        self.x_upper = np.asarray(x_upper, float)
        self.identical = False
        self.nm = 0
        self.discretization_type = constraint.DiscretizationType.Collocation

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        if len(gridpoints) != self.x_upper.size:
            raise ValueError("safety bound and grid sizes differ")
        xbound = np.column_stack([np.zeros_like(self.x_upper), self.x_upper])
        return None, None, None, None, None, None, xbound


@dataclass(frozen=True)
class HazardReport:
    """Certificate entry of one (site, body region) pair.

    Attributes
    ----------
    site, body_region : str
    human_mass : float
        ``M_h`` [kg] (``inf``: clamped).
    force_limit, pressure_limit : float
        ISO/TS 15066 limits [N], [Pa].
    energy_budget : float
        ``E*`` [J], the largest transferable energy that keeps both limits.
    force_ratio, pressure_ratio : float
        Worst peak force / limit and peak pressure / limit over the dense samples.
    worst_gamma, worst_time : float
        Normalised path position ``gamma`` in [0, 1] and time [s] of the worst sample.
    worst_speed, worst_effective_mass : float
        Normal speed [m/s] and robot effective mass [kg] there.
    passed : bool
    """

    site: str
    body_region: str
    human_mass: float
    force_limit: float
    pressure_limit: float
    energy_budget: float
    force_ratio: float
    pressure_ratio: float
    worst_gamma: float
    worst_time: float
    worst_speed: float
    worst_effective_mass: float
    passed: bool


@dataclass(frozen=True)
class Certificate:
    """The exact re-check of a trajectory.

    Attributes
    ----------
    passed : bool
        Every hazard below both limits at every sample.
    hazards : tuple of HazardReport
        One entry per (site, body region).
    samples : int
        Number of time samples checked.
    settings : dict
        Model settings used (direction mode, contact, limit set, solver, sampling).
    """

    passed: bool
    hazards: tuple
    samples: int
    settings: dict = field(default_factory=dict)

    @property
    def sites(self) -> dict:
        """Worst entry per site: ``{site: HazardReport}``."""
        out = {}
        for h in self.hazards:
            cur = out.get(h.site)
            if cur is None or max(h.force_ratio, h.pressure_ratio) > max(cur.force_ratio, cur.pressure_ratio):
                out[h.site] = h
        return out


@dataclass(frozen=True)
class RetimeResult:
    """Output of :func:`retime`.

    Attributes
    ----------
    trajectory : Trajectory
        The certified trajectory (``trajectory(t)``, ``.velocity(t)``, ``.acceleration(t)``, ``.sample(rate)``).
    certificate : Certificate
    duration : float
        Safe duration [s].
    kinematic_duration : float
        Time-optimal duration with the kinematic limits only [s], same path and grid.
    kinematic_trajectory : Trajectory
        That kinematic-only time-optimal trajectory ("before" retiming).
    iterations : int
        TOPP-RA runs with the safety bound (1 + tightenings).
    x_upper : ndarray
        The final safety bound on ``sdot^2`` at the grid points.
    hazards : tuple of Hazard
        The (site, body region) pairs that were checked (contacts, masses, limits, budgets), e.g. to
        :func:`certify` another trajectory against the same requirements.
    """

    trajectory: Trajectory
    certificate: Certificate
    duration: float
    kinematic_duration: float
    kinematic_trajectory: Trajectory
    iterations: int
    x_upper: np.ndarray
    hazards: tuple = ()

    @property
    def cycle_time_loss(self) -> float:
        """``duration / kinematic_duration - 1``."""
        return self.duration / self.kinematic_duration - 1.0


def _kinematic_constraints(robot, velocity_limit, acceleration_limit, torque_limit):
    vel = robot.velocity_limit if velocity_limit is None else np.broadcast_to(velocity_limit, (robot.nq,))
    acc = robot.acceleration_limit if acceleration_limit is None else np.broadcast_to(acceleration_limit, (robot.nq,))
    for name, arr in (("velocity_limit", vel), ("acceleration_limit", acc)):
        if not np.all(np.isfinite(arr) & (np.asarray(arr) > 0)):
            raise ValueError(f"{name} must be positive and finite for every joint, got {np.asarray(arr).tolist()}")
    out = [constraint.JointVelocityConstraint(np.column_stack([-vel, vel])),
           constraint.JointAccelerationConstraint(np.column_stack([-acc, acc]))]
    if torque_limit is not None:
        tau = np.broadcast_to(np.asarray(torque_limit, float), (robot.nq,))
        if not np.all(np.isfinite(tau) & (tau > 0)):
            raise ValueError(f"torque_limit must be positive and finite for every joint, got {tau.tolist()}")
        import pinocchio as pin

        model, data = robot.model, robot.model.createData()

        def inv_dyn(q, qd, qdd):
            return pin.rnea(model, data, q, qd, qdd)

        out.append(constraint.JointTorqueConstraint(inv_dyn, np.column_stack([-tau, tau]), np.zeros(robot.nq)))
    return out


def _solve(constraints, path, gridpoints):
    instance = algo.TOPPRA(constraints, path, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel")
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    return sd


#: Most grid points a TOPP-RA run accepts (time and memory grow linearly: `planner.time_optimal` on the
#: paper path took 43 s and 1.7 GB peak at this size here, 4.7 s at 10^5).
MAX_GRIDPOINTS = 1_000_000

#: Most dense samples a certificate evaluates by default (about 33 min of motion at 1 kHz); more usually
#: means a limit that allows almost no speed.
MAX_SAMPLES = 2_000_000

#: (sample, hazard) pairs evaluated together by :func:`hazard_energy` (bounds its memory at about 100 MB):
#: 50 000 samples of 3 hazards, fewer samples per block for more hazards.
_CHUNK = 150_000


def check_position_limits(robot, q, gamma=None, *, times=None) -> None:
    """Raise ``ValueError`` if a configuration leaves the robot's joint position limits.

    Parameters
    ----------
    robot : robots.Robot
    q : ndarray (n, nq)
        Joint positions [rad, or m for a prismatic joint].
    gamma, times : ndarray (n,), optional
        Normalised path position or time [s] of each row, named in the message (else the row index).
    """
    lim = robot.position_limits
    bad = (q < lim[:, 0] - 1e-9) | (q > lim[:, 1] + 1e-9)
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        where = (f"at gamma = {gamma[i]:.4f}" if gamma is not None else
                 f"at t = {times[i]:.4g} s" if times is not None else f"in sample {i}")
        raise ValueError(f"the path leaves the position limits of joint {robot.joint_names[j]!r}: {q[i, j]:.6g} "
                         f"{where}, limits [{lim[j, 0]:.6g}, {lim[j, 1]:.6g}]")


def _check_gridpoints(gridpoints):
    if not isinstance(gridpoints, (int, np.integer)) or not 3 <= gridpoints <= MAX_GRIDPOINTS:
        # a rest-to-rest motion needs an interior grid point to move at all
        raise ValueError(f"gridpoints must be an integer from 3 to {MAX_GRIDPOINTS}, got {gridpoints!r}")


def _finite_bound(robot, velocity_limit, dq, x_upper):
    """``x_upper`` capped at twice the joint-velocity bound on ``sdot^2`` (never active there, but finite,
    as toppra's LP needs) and at 1e8; ``dq`` the path tangents at the grid (N, dof)."""
    vel = robot.velocity_limit if velocity_limit is None else np.broadcast_to(velocity_limit, (robot.nq,))
    x_vel = np.min(vel[None, :] ** 2 / np.maximum(dq * dq, 1e-300), axis=1)
    return np.minimum(x_upper, np.minimum(2.0 * x_vel, 1e8))


def _transferable_energy(speed, mass, human_mass):
    """``1/2 mu v^2`` [J] with the two-body reduced mass ``mu`` of ``mass`` and ``human_mass`` [kg] (broadcast)."""
    return 0.5 * speed**2 / (1.0 / mass + 1.0 / human_mass)


def time_optimal(robot, waypoints, *, times=None, gridpoints: int = 1000, x_upper=None, velocity_limit=None,
                 acceleration_limit=None, torque_limit=None) -> Trajectory:
    """Time-optimal TOPP-RA trajectory with the joint limits and an optional bound on ``sdot^2``.

    The building block of :func:`retime` and of the baselines (a Cartesian speed cap, the ISO/TS 15066
    Annex A linear model, separation monitoring): any limit that can be written as ``sdot^2 <= x_upper``
    at the grid points. No safety certificate is computed (see :func:`certify`).

    Parameters
    ----------
    robot : robots.Robot
    waypoints : array_like (M, dof), toppra path, or callable q(s)
        The geometric path (see :func:`planner.trajectory.as_path`).
    times : array_like (M,), optional
        Waypoint time stamps [s] (parametrise the spline only).
    gridpoints : int
        Number of TOPP-RA grid points (>= 3), uniform in the path parameter.
    x_upper : array_like (gridpoints,) or callable, optional
        Upper bound on ``sdot^2`` [(unit of s / s)^2] at each grid point (``inf`` allowed), or a callable
        ``x_upper(s, q, dq_ds)`` of the grid (gridpoints,), configurations and tangents (gridpoints, dof)
        returning it.
    velocity_limit, acceleration_limit, torque_limit
        As in :func:`retime`.

    Returns
    -------
    Trajectory
    """
    _check_gridpoints(gridpoints)
    path = as_path(waypoints, robot.nq, times)
    grid = np.linspace(*path.path_interval, gridpoints)
    check_position_limits(robot, path(grid), np.linspace(0.0, 1.0, gridpoints))
    constraints = _kinematic_constraints(robot, velocity_limit, acceleration_limit, torque_limit)
    if x_upper is not None:
        bound = x_upper(grid, path(grid), path(grid, 1)) if callable(x_upper) else x_upper
        bound = np.asarray(bound, dtype=float)
        if bound.shape != grid.shape:
            raise ValueError(f"x_upper must have one value per grid point ({grid.size}), got shape {bound.shape}")
        if np.any(np.isnan(bound)) or np.any(bound < 0):
            i = int(np.argmax(np.isnan(bound) | (bound < 0)))
            raise ValueError(f"x_upper must be >= 0 (inf allowed), got {bound[i]!r} at grid point {i}")
        constraints = constraints + [_SafetyBound(_finite_bound(robot, velocity_limit, path(grid, 1), bound))]
    sd = _solve(constraints, path, grid)
    if sd is None:
        raise ValueError("toppra found no solution: the path cannot be timed within the joint limits"
                         + (" and the given x_upper" if x_upper is not None else ""))
    return Trajectory.from_sdot(path, grid, sd)


def _too_many_samples(n, what, max_samples):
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
        raise _too_many_samples(ticks + t_grid.size, f"{trajectory.duration:.4g} s at {rate:g} Hz", max_samples)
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
        raise _too_many_samples(t.size, f"{trajectory.duration:.4g} s at {rate:g} Hz and {samples_per_interval} "
                                        f"per grid interval", max_samples)
    return t


def hazard_energy(robot, hazards, q, dq, mode, human_position=None):
    """Transferable energy ``1/2 mu (u . v)^2`` [J], shape (len(q), H), with ``v = J dq``.

    ``dq`` is dq/ds (grid: energy per unit ``sdot^2``) or dq/dt (samples: absolute energy). Only motion
    towards the person counts (``u . v > 0``; always so for the ``worst`` and ``velocity`` directions).
    Also returns the normal speeds [m/s or per unit sdot] and effective masses [kg], shape (len(q), H).
    """
    block = max(100, _CHUNK // max(len(hazards), 1))
    if q.shape[0] > block:  # in blocks, so that the per-sample work arrays stay small
        parts = [hazard_energy(robot, hazards, q[i:i + block], dq[i:i + block], mode, human_position)
                 for i in range(0, q.shape[0], block)]
        return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))
    energy = np.empty((q.shape[0], len(hazards)))
    speed, mass = np.empty_like(energy), np.empty_like(energy)
    for m_h in sorted({h.human_mass for h in hazards}):
        cols = [k for k, h in enumerate(hazards) if h.human_mass == m_h]
        sites = list(dict.fromkeys(hazards[k].site for k in cols))
        if mode == "fixed":
            kin = robots.site_kinematics(robot, q, dq, sites=sites, mode=mode, human_mass=m_h,
                                         human_position=human_position)
            normal_speed, effective_mass = kin.normal_speed, kin.effective_mass
        else:  # the same numbers without world placements (robots.site_energy)
            normal_speed, effective_mass = robots.site_energy(robot, q, dq, sites=sites, mode=mode, human_mass=m_h)
        for k in cols:
            j = sites.index(hazards[k].site)
            speed[:, k] = np.maximum(normal_speed[:, j], 0.0)
            mass[:, k] = effective_mass[:, j]
            energy[:, k] = _transferable_energy(speed[:, k], mass[:, k], m_h)
    return energy, speed, mass


def _model_summary(h: Hazard) -> dict:
    c = h.contact
    return {"impactor": repr(c.impactor), "surface": repr(c.surface), "tissue_thickness_m": c.thickness,
            "tissue_law": repr(c.tissue.law), "shape_factor": c.shape_factor, "region_source": h.region.source}


def check_samples(robot, hazards, t, q, qd, gamma, mode: str = "worst", human_position=None):
    """Exact check of timed samples against every hazard (the core of every certificate).

    Parameters
    ----------
    robot : robots.Robot
    hazards : sequence of Hazard
    t : ndarray (n,)
        Sample times [s].
    q, qd : ndarray (n, dof)
        Joint positions [rad] and velocities [rad/s] at ``t``.
    gamma : ndarray (n,)
        Normalised path position (or time fraction) reported for the worst sample.
    mode, human_position
        Collision direction, as in :class:`SafetySpec`.

    Returns
    -------
    reports : tuple of HazardReport
    energy_ratio : ndarray (n,)
        Per sample, the largest ``E / E*`` over the hazards whose limits it exceeds (0 where none).
    """
    energy, speed, mass = hazard_energy(robot, hazards, q, qd, mode, human_position)
    return _check(hazards, t, gamma, energy, speed, mass)


def _check(hazards, t, gamma, energy, speed, mass):
    """:func:`check_samples` from the per-sample energies, normal speeds and effective masses (n, H)."""
    reports, energy_ratio = [], np.zeros(t.size)
    for k, h in enumerate(hazards):
        r = vs.peak(h.contact, mass[:, k], h.human_mass, speed[:, k])
        f_ratio = np.asarray(r.force) / h.force_limit
        p_ratio = np.asarray(r.pressure) / h.pressure_limit
        worst = np.maximum(f_ratio, p_ratio)
        i = int(np.argmax(worst))
        over = worst > 1.0
        energy_ratio[over] = np.maximum(energy_ratio[over], np.maximum(energy[over, k] / h.energy_budget, 1.0 + 1e-6))
        reports.append(HazardReport(
            site=h.site, body_region=h.region.name, human_mass=h.human_mass, force_limit=h.force_limit,
            pressure_limit=h.pressure_limit, energy_budget=h.energy_budget, force_ratio=float(np.max(f_ratio)),
            pressure_ratio=float(np.max(p_ratio)), worst_gamma=float(gamma[i]), worst_time=float(t[i]),
            worst_speed=float(speed[i, k]), worst_effective_mass=float(mass[i, k]), passed=not over.any()))
    return tuple(reports), energy_ratio


def certificate_settings(hazards, mode, **extra) -> dict:
    """The model settings a certificate records (direction mode, solver, each hazard's contact model)."""
    return {**extra, "mode": mode, "solver": "vsensor.peak energy method (exact, undamped)",
            "models": {f"{h.site}/{h.region.name}": _model_summary(h) for h in hazards}}


def certify(robot, trajectory: Trajectory, hazards, mode: str = "worst", *, samples_per_interval: int = 10,
            rate: float = 1000.0, settings: dict | None = None, human_position=None, grid_kinematics=None,
            max_samples: int = MAX_SAMPLES):
    """Exact dense check of a TOPP-RA timed trajectory against every hazard.

    Samples: :func:`sample_times` (every ``1/rate`` s and at least ``samples_per_interval`` per grid
    interval; more than ``max_samples`` raises ``ValueError``).

    Returns
    -------
    certificate : Certificate
    violations : ndarray (k, 2)
        Grid intervals containing a sample over a limit, with the factor by which that interval's
        energy must shrink: rows of (interval index, worst E/E*).

    Other parameters
    ----------------
    grid_kinematics : tuple of two ndarray (N, H), optional
        Normal speed per unit ``sdot`` and effective mass [kg] of every hazard at the trajectory's N grid
        points (:func:`hazard_energy` with ``dq/ds``), when the caller has them: the grid samples then
        reuse them instead of evaluating the robot model again.
    """
    t_grid = trajectory.times
    t = sample_times(trajectory, samples_per_interval, rate, max_samples=max_samples)
    s, sd, _ = trajectory.path_state(t)
    s0, s1 = trajectory.gridpoints[0], trajectory.gridpoints[-1]
    gamma = (s - s0) / (s1 - s0)
    if grid_kinematics is None:
        q, qd = trajectory.path(s), trajectory.path(s, 1) * sd[:, None]
        check_position_limits(robot, q, gamma)
        reports, energy_ratio = check_samples(robot, hazards, t, q, qd, gamma, mode, human_position)
    else:
        unit_speed, grid_mass = grid_kinematics
        at_grid = np.searchsorted(t, t_grid)  # sample_times holds every grid time exactly
        rest = np.ones(t.size, dtype=bool)
        rest[at_grid] = False
        speed, mass = np.empty((t.size, len(hazards))), np.empty((t.size, len(hazards)))
        speed[at_grid], mass[at_grid] = unit_speed * trajectory.sdot[:, None], grid_mass
        q, qd = trajectory.path(s[rest]), trajectory.path(s[rest], 1) * sd[rest, None]
        check_position_limits(robot, q, gamma[rest])
        _, speed[rest], mass[rest] = hazard_energy(robot, hazards, q, qd, mode, human_position)
        energy = _transferable_energy(speed, mass, np.array([h.human_mass for h in hazards]))
        reports, energy_ratio = _check(hazards, t, gamma, energy, speed, mass)
    interval = np.clip(np.searchsorted(trajectory.gridpoints, s, side="right") - 1, 0, t_grid.size - 2)
    worst_energy_ratio = np.zeros(t_grid.size - 1)
    np.maximum.at(worst_energy_ratio, interval, energy_ratio)
    settings = certificate_settings(hazards, mode, **(settings or {}), samples_per_interval=samples_per_interval,
                                    rate_hz=rate, armature_kg_m2=np.asarray(robot.model.armature).tolist(),
                                    robot_sources=robot.sources)
    cert = Certificate(passed=all(r.passed for r in reports), hazards=reports, samples=int(t.size),
                       settings=settings)
    bad = np.nonzero(worst_energy_ratio > 0)[0]
    return cert, np.column_stack([bad, worst_energy_ratio[bad]])


def retime(robot, waypoints, spec: SafetySpec, *, times=None, gridpoints: int = 1000, velocity_limit=None,
           acceleration_limit=None, torque_limit=None, samples_per_interval: int = 10, rate: float = 1000.0,
           max_iterations: int = 20, max_samples: int = MAX_SAMPLES) -> RetimeResult:
    """The fastest trajectory along the path whose every hypothetical collision respects ISO/TS 15066.

    Parameters
    ----------
    robot : robots.Robot
    waypoints : array_like (M, dof), toppra path, or callable q(s)
        The geometric path (see :func:`planner.trajectory.as_path`).
    spec : SafetySpec
    times : array_like (M,), optional
        Waypoint time stamps [s] (parametrise the spline only; the timing is recomputed).
    gridpoints : int
        Number of TOPP-RA grid points (>= 3).
    velocity_limit, acceleration_limit : float or array_like (dof,), optional
        Joint limits [rad/s], [rad/s^2]; default the robot's own.
    torque_limit : float or array_like (dof,), optional
        Joint torque limits [N m] (pinocchio inverse dynamics); default none.
    samples_per_interval, rate : int, float
        Dense re-check: at least this many samples per grid interval, and at ``rate`` [Hz].
    max_iterations : int
        TOPP-RA runs with the safety bound before giving up (>= 1).
    max_samples : int
        Most dense samples the certificate may evaluate (:data:`MAX_SAMPLES`); beyond it a clear
        ``ValueError`` instead of an hour-long check or an exhausted memory.

    Returns
    -------
    RetimeResult
    """
    if not isinstance(spec, SafetySpec):
        raise ValueError(f"spec must be a planner.SafetySpec, got {type(spec).__name__}")
    _check_gridpoints(gridpoints)
    if not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
        raise ValueError(f"max_iterations must be an integer >= 1, got {max_iterations!r}")
    if not (isinstance(samples_per_interval, (int, np.integer)) and samples_per_interval >= 1):
        raise ValueError(f"samples_per_interval must be an integer >= 1, got {samples_per_interval!r}")
    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rate must be a positive number of Hz, got {rate!r}")
    if (gridpoints - 1) * samples_per_interval + 1 > max_samples:
        raise _too_many_samples((gridpoints - 1) * samples_per_interval + 1,
                                f"{gridpoints - 1} grid intervals x {samples_per_interval}", max_samples)
    path = as_path(waypoints, robot.nq, times)
    hazards = resolve(spec, robot)
    s0, s1 = path.path_interval
    grid = np.linspace(s0, s1, gridpoints)
    check_position_limits(robot, path(grid), (grid - s0) / (s1 - s0))
    kinematic = _kinematic_constraints(robot, velocity_limit, acceleration_limit, torque_limit)
    sd_kin = _solve(kinematic, path, grid)
    if sd_kin is None:
        raise ValueError("the path cannot be timed even with the joint limits alone (velocity, acceleration"
                         + (", torque" if torque_limit is not None else "") + "): toppra found no solution")
    kinematic_trajectory = Trajectory.from_sdot(path, grid, sd_kin)

    q, dq = path(grid), path(grid, 1)
    energy, unit_speed, grid_mass = hazard_energy(robot, hazards, q, dq, spec.mode, spec.human_position)
    budget = np.array([h.energy_budget for h in hazards])
    with np.errstate(divide="ignore"):
        per_hazard = (1.0 - MARGIN) * budget[None, :] / energy
    x_upper = np.min(per_hazard, axis=1)
    binding = np.argmin(per_hazard, axis=1)
    x_upper = _finite_bound(robot, velocity_limit, dq, x_upper)  # infinite where no site moves across its axis
    for iteration in range(1, max_iterations + 1):
        sd = _solve(kinematic + [_SafetyBound(x_upper)], path, grid)
        if sd is None:
            i = int(np.argmin(x_upper[1:-1])) + 1 if x_upper.size > 2 else 0
            h = hazards[binding[i]]
            raise ValueError(
                f"cannot certify: at gamma = {(grid[i] - s0) / (s1 - s0):.3f} site {h.site!r} on "
                f"{h.region.name!r} allows sdot^2 <= {x_upper[i]:.3g}, and no motion along the path meets "
                f"that together with the joint limits (energy budget {h.energy_budget:.3g} J)")
        trajectory = Trajectory.from_sdot(path, grid, sd)
        cert, violations = certify(robot, trajectory, hazards, spec.mode,
                                   samples_per_interval=samples_per_interval, rate=rate,
                                   human_position=spec.human_position, grid_kinematics=(unit_speed, grid_mass),
                                   max_samples=max_samples,
                                   settings={"contact": spec.contact, "limits": spec.limit_set, "robot": robot.name,
                                             "human_position_m": spec.human_position})
        if cert.passed:
            return RetimeResult(trajectory, cert, trajectory.duration, kinematic_trajectory.duration,
                                kinematic_trajectory, iteration, x_upper, hazards)
        for idx, ratio in violations:
            i = int(idx)
            for j in (i, i + 1):
                x_upper[j] = min(x_upper[j], sd[j] ** 2 / ratio * (1.0 - MARGIN))
    worst = max(cert.hazards, key=lambda r: max(r.force_ratio, r.pressure_ratio))
    raise ValueError(
        f"cannot certify after {max_iterations} tightenings: site {worst.site!r} on {worst.body_region!r} "
        f"still reaches {max(worst.force_ratio, worst.pressure_ratio):.4f} x its limit at gamma = "
        f"{worst.worst_gamma:.3f}")
