"""Power and force limiting: the hazards of a :class:`planner.SafetySpec` as one safety constraint.

For a hazard (site, body region, orientation) the collision at path position ``s`` moving at path speed
``sdot`` transfers the energy ``1/2 mu (u . J q')^2 sdot^2`` (``mu`` the reduced mass of the robot's effective
mass at the site and the body part's, ``u`` the collision direction, :func:`robots.site_energy`). The
undamped collision keeps both ISO/TS 15066 limits exactly when that energy stays below the hazard's energy
budget ``E*`` (:func:`vsensor.energy_budget`), so the limits are an upper bound on ``x = sdot^2``:

    x <= (1 - MARGIN) E* / e(s),   e(s) = 1/2 mu (u . J q')^2 ,        (min over all hazards)

exact, with no surrogate fit: ``E*`` is one number per (impactor, region, orientation, limit set), computed
from the exact contact model once. A cylindrical region (a limb) is two hazards per site, the link across it
and along it (:meth:`vsensor.BodyRegion.contacts`); the lower budget binds. The dense check evaluates every
sample and hazard with the exact model (:func:`vsensor.peak`); a sample over a limit asks ``sdot^2`` to
shrink by ``E / E*`` there.

**Damped tissue.** With Hunt-Crossley damping (``SafetySpec.damping`` or the region tissue's) the peak
depends on ``mu`` and the normal speed ``v`` separately and there is no energy budget. The limits are then the
largest safe speed ``v_max(mu)`` (:func:`vsensor.damped_limit`: exact up to a bracket it never exceeds, and
non-increasing in ``mu``), and the planner's bound is its conservative surrogate fitted with osqp
(:mod:`planner.surrogate`) over the reduced masses along the path:

    x <= (1 - MARGIN) v_sur(mu(s))^2 / n(s)^2 ,      n(s) = u . J q' ,        (min over all hazards)

The dense check evaluates ``v_max(mu)`` of the exact damped model at every sample (vectorised over the
samples: a sorted search in the lower envelope per hazard); a sample with ``v > v_max(mu)`` asks ``sdot^2`` to
shrink by ``(v / v_max)^2``. The reported peak force and pressure are those of the exact damped collision
(:func:`vsensor.peak`, method ``"phase"``) at the samples nearest their speed limit.

The collision direction of ``mode="worst"`` is the one of the largest transferable energy
(:func:`robots.site_energy`). Without damping that is exactly the worst direction; with damping the worst one
maximises ``v_n(u) / v_max(mu(u))`` instead, which differs as far as ``sqrt(mu) v_max(mu)`` is not constant in
``mu`` (it varies by a few per cent over two decades of mass): the sampled ``speed_ratio`` is of the largest-energy
direction, and the bound between the checked instants (below), which covers every direction and both instants of
each interval, is what makes the verdict hold for every direction.

**Between the checked instants** (a timed trajectory with its pieces). Per interval between consecutive checked
instants and per target, :func:`robots.energy_bound` bounds the transferable energy of every point and direction at
every instant (the derivation is :mod:`robots.bounds`'s docstring). An undamped hazard's ratio there is
``bound / E*``. A damped hazard is judged per part of the target with three bounds over the part and the interval,
the energy, the speed of every point (:func:`robots.speed_bound`) and the reduced mass of every direction: the
largest ``v / v_max(mu)`` over every collision within them (:meth:`vsensor.DampedLimit.speed_ratio_bound`, whose
docstring derives it). The bound is looser than the samples where the largest safe energy ``1/2 mu v_max(mu)^2``
varies over the masses of the target's directions (the bound knows the heaviest direction, not which direction
carries the energy). An interval whose bound exceeds the limit while both ends pass is halved by the engine
(:func:`planner.engine.refined_check`) and slowed where that does not prove it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import ClassVar

import numpy as np

import robots
import vsensor as vs

from .constraints import MARGIN, Check, GridBound, Points
from .spec import SafetySpec, resolve
from .surrogate import fit_speed_surrogate

__all__ = ["HazardReport", "PFLConstraint", "check_damped_samples", "check_samples", "damped_limit_of",
           "hazard_energy"]

#: (sample, hazard) pairs evaluated together by :func:`hazard_energy` (bounds its memory at about 100 MB):
#: 50 000 samples of 3 hazards, fewer samples per block for more hazards.
_CHUNK = 150_000

SOLVER = "vsensor.peak energy method (exact, undamped)"
SOLVER_DAMPED = ("vsensor.damped_limit: largest safe speed of the exact Hunt-Crossley model (phase-plane solution), "
                 "never above the exact value (see check_error_bound); peaks by vsensor.peak method 'phase'")

#: Samples per damped hazard whose peak force and pressure a report evaluates: those nearest their speed limit.
PEAK_CANDIDATES = 64

#: The surrogate's mass range is rounded outwards to this fraction of a decade (so that fits are shared).
_RANGE_STEP = 8


@dataclass(frozen=True)
class HazardReport:
    """Certificate entry of one (site, body region, orientation) hazard.

    Attributes
    ----------
    site, body_region : str
        The site and the body region's name.
    human_mass : float
        ``M_h`` [kg] (``inf``: clamped).
    force_limit, pressure_limit : float
        The limits checked against [N], [Pa]: ISO/TS 15066 Table A.2 times ``1 - margin``.
    energy_budget : float
        ``E*`` [J], the largest transferable energy that keeps both limits.
    force_ratio, pressure_ratio : float
        Worst peak force / limit and peak pressure / limit over the dense samples. For a damped hazard, over
        the :data:`PEAK_CANDIDATES` samples nearest their largest safe speed (the verdict, ``speed_ratio``,
        covers every sample and both limits; the ratio of the limit that does not bind may be higher
        elsewhere).
    worst_gamma, worst_time : float
        Normalised path position ``gamma`` in [0, 1] and time [s] of the worst sample.
    worst_speed, worst_effective_mass : float
        Normal speed [m/s] and robot effective mass [kg] there.
    passed : bool
    margin : float
        The safety margin in force (the ratios are to the reduced limits).
    orientation : str or None
        ``"crossed"`` or ``"parallel"`` on a cylindrical region (a limb), None on a region without an axis.
    damping : float
        Hunt-Crossley factor of the tissue [s/m] (0: elastic).
    speed_ratio : float or None
        Damped check: worst normal speed / largest safe speed ``v_max(mu)`` (None for the energy-budget check).
    bound_ratio : float or None
        An upper bound of the peak force / limit and pressure / limit at every instant between the checked ones
        and every point of the site (a whole link segment: every point of it): the peak at the bound of the
        transferable energy (:func:`robots.energy_bound`). For a damped hazard, of its verdict's ratio ``v / v_max(mu)``
        over every direction (module docstring; at most 1 keeps both limits). None where only the checked instants
        are judged.
    gap : float or None
        The largest difference, over the intervals between checked instants, between that bound and the larger
        sampled ratio at the interval's two ends (what the bound adds to the samples; damped: of the speed ratio).
    scope : str
        ``"every instant"`` (the bound holds between the checked instants) or ``"checked instants"``.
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
    margin: float = 0.0
    orientation: str | None = None
    damping: float = 0.0
    speed_ratio: float | None = None
    bound_ratio: float | None = None
    gap: float | None = None
    scope: str = "checked instants"
    kind: ClassVar[str] = "pfl"

    @property
    def label(self) -> str:
        """The body region as reports name it, e.g. ``"forehead"`` or ``"upper_arm (parallel)"``."""
        return vs.regions.region_label(self.body_region, self.orientation)

    @property
    def ratio(self) -> float:
        """The larger of the force and pressure ratios (and of their bound between the checked instants)."""
        r = max(self.force_ratio, self.pressure_ratio)
        return r if self.bound_ratio is None else max(r, self.bound_ratio)

    @property
    def sampled_ratio(self) -> float:
        """The larger of the force and pressure ratios at the checked instants."""
        return max(self.force_ratio, self.pressure_ratio)

    def summary(self) -> str:
        """The worst sample in words."""
        what = "force" if self.force_ratio >= self.pressure_ratio else "pressure"
        verb = "still reaches" if not self.passed else "reaches"
        limit = "its limit" if self.margin == 0 else f"its limit less a {100 * self.margin:g} % margin"
        damped = "" if self.speed_ratio is None else (f", damping {self.damping:g} s/m, {self.speed_ratio:.4f} x "
                                                      f"its largest safe speed")
        of = "" if self.speed_ratio is None else " its largest safe speed"
        between = ("" if self.bound_ratio is None else
                   f"; at most {self.bound_ratio:.4f} x{of} at every instant between the checked ones")
        return (f"site {self.site!r} on {self.label!r} {verb} {self.sampled_ratio:.4f} x {limit} at gamma = "
                f"{self.worst_gamma:.3f} (t = {self.worst_time:.3f} s; {what}, normal speed {self.worst_speed:.3g} "
                f"m/s, effective mass {self.worst_effective_mass:.3g} kg{damped}{between})")


def hazard_energy(robot, hazards, q, dq, mode, human_position=None, *, states=None):
    """Transferable energy ``1/2 mu (u . v)^2`` [J], shape (len(q), H), with ``v = J dq``.

    Parameters
    ----------
    robot : robots.Robot
    hazards : sequence of planner.spec.Hazard
    q, dq : ndarray (n, nq)
        Configurations [rad] and dq/ds (grid: energy per unit ``sdot^2``) or dq/dt (samples: absolute
        energy).
    mode, human_position
        Collision direction, as in :class:`planner.SafetySpec`.
    states : robots.JointStates, optional
        The pinocchio pass at ``q`` (:func:`robots.joint_states`), shared with other callers.

    Returns
    -------
    energy, normal_speed, effective_mass : ndarray (n, H)
        [J], [m/s or per unit sdot], [kg]. Only motion towards the person counts (``u . v > 0``; always so
        for the ``worst`` and ``velocity`` directions).
    """
    block = max(100, _CHUNK // max(len(hazards), 1))
    if q.shape[0] > block:  # in blocks, so that the per-sample work arrays stay small
        parts = [hazard_energy(robot, hazards, q[i:i + block], dq[i:i + block], mode, human_position,
                               states=None if states is None else states.take(np.arange(i, min(i + block, len(q)))))
                 for i in range(0, q.shape[0], block)]
        return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))
    energy = np.empty((q.shape[0], len(hazards)))
    speed, mass = np.empty_like(energy), np.empty_like(energy)
    segments = {h.site for h in hazards if robots.target(robot, h.site).length > 0}
    if segments:  # whole link segments: the worst point and direction (robots.worst_energy)
        if states is None:
            states = robots.joint_states(robot, q)
        for m_h in sorted({h.human_mass for h in hazards if h.site in segments}):
            for name in sorted({h.site for h in hazards if h.site in segments and h.human_mass == m_h}):
                ts = robots.target_states(robot, states, robots.target(robot, name))
                e, _, v, m = robots.worst_energy(robot, ts, states.inverse_mass_matrix, dq, m_h)
                for k, h in enumerate(hazards):
                    if h.site == name and h.human_mass == m_h:
                        energy[:, k], speed[:, k], mass[:, k] = e, v, m
    for m_h in sorted({h.human_mass for h in hazards if h.site not in segments}):
        cols = [k for k, h in enumerate(hazards) if h.human_mass == m_h and h.site not in segments]
        sites = list(dict.fromkeys(hazards[k].site for k in cols))
        if mode == "fixed":
            kin = robots.site_kinematics(robot, q, dq, sites=sites, mode=mode, human_mass=m_h,
                                         human_position=human_position, states=states)
            normal_speed, effective_mass = kin.normal_speed, kin.effective_mass
        else:  # the same numbers without world placements (robots.site_energy)
            normal_speed, effective_mass = robots.site_energy(robot, q, dq, sites=sites, mode=mode, human_mass=m_h,
                                                              states=states)
        for k in cols:
            j = sites.index(hazards[k].site)
            speed[:, k] = np.maximum(normal_speed[:, j], 0.0)
            mass[:, k] = effective_mass[:, j]
            energy[:, k] = _energy(speed[:, k], mass[:, k], m_h)
    return energy, speed, mass


#: Intervals between checked instants bounded together first (:meth:`PFLConstraint._between`): a run of up to this many
#: consecutive ones within one piece of smooth acceleration.
COARSE = 10


def _runs(rows, t, breaks, size):
    """Runs of consecutive interval indices ``rows`` (increasing) of the samples ``t``, each of at most ``size``
    intervals and none across a sample at one of the times ``breaks`` (where the acceleration may step): the first
    and the last interval of each run, (r,) each."""
    if rows.size == 0:
        return rows, rows
    at_break = np.zeros(t.size, dtype=bool)
    if breaks.size:
        tol = 1e-12 * max(float(abs(t[-1])), 1.0)
        k = np.clip(np.searchsorted(breaks, t), 1, breaks.size) - 1
        near = np.minimum(np.abs(t - breaks[k]), np.abs(t - breaks[np.minimum(k + 1, breaks.size - 1)]))
        at_break = near <= tol
    start = np.r_[True, (np.diff(rows) != 1) | at_break[rows[1:]]]
    first, last = [], []
    for s0, s1 in zip(np.nonzero(start)[0], np.r_[np.nonzero(start)[0][1:], rows.size]):
        for c in range(s0, s1, size):
            first.append(rows[c])
            last.append(rows[min(c + size, s1) - 1])
    return np.array(first, dtype=np.intp), np.array(last, dtype=np.intp)


def _peak_ratio(hazard, energy):
    """The larger of peak force / limit and peak pressure / limit of an undamped collision transferring ``energy``
    [J] (array or float): the peak depends on the energy only (``1/2 mu v^2 = W(delta_max)``); inf beyond the
    model's range."""
    e = np.maximum(np.asarray(energy, float), 0.0)
    finite = np.isfinite(e)
    out = np.full(e.shape, np.inf)
    if finite.any():
        r = vs.peak(hazard.contact, 1.0, math.inf, np.sqrt(2.0 * e[finite]))
        out[finite] = np.maximum(np.asarray(r.force) / hazard.force_limit, np.asarray(r.pressure) / hazard.pressure_limit)
    return out if out.ndim else float(out)


def _energy(speed, mass, human_mass):
    """``1/2 mu v^2`` [J]; a blocked direction (infinite robot mass, :func:`robots.effective_mass`) has
    ``mu = M_h`` and no speed along it."""
    mu = _reduced(mass, human_mass)
    return np.where(speed > 0, 0.5 * mu * speed * speed, 0.0)


def check_samples(hazards, t, gamma, energy, speed, mass):
    """Exact check of timed samples against every hazard (the core of every PFL certificate).

    Parameters
    ----------
    hazards : sequence of planner.spec.Hazard
    t, gamma : ndarray (n,)
        Sample times [s] and normalised path position (or time fraction) reported for the worst sample.
    energy, speed, mass : ndarray (n, H)
        Transferable energy [J], normal speed [m/s] and effective mass [kg] (:func:`hazard_energy`).

    Returns
    -------
    reports : tuple of HazardReport
    factor : ndarray (n,)
        Per sample, the largest ``E / E*`` (> 1) over the hazards whose limits it exceeds (0 where none).
    """
    reports, factor = [], np.zeros(t.size)
    for k, h in enumerate(hazards):
        # a still point or a blocked direction (infinite robot mass) with no speed transfers nothing; with speed,
        # an unbounded energy (never taken as within the limits)
        blocked = ~np.isfinite(mass[:, k])
        r = vs.peak(h.contact, np.where(blocked, 1.0, mass[:, k]), h.human_mass,
                    np.where(blocked, 0.0, speed[:, k]))
        unbounded = blocked & (speed[:, k] > 0)
        f_ratio = np.where(unbounded, np.inf, np.asarray(r.force) / h.force_limit)
        p_ratio = np.where(unbounded, np.inf, np.asarray(r.pressure) / h.pressure_limit)
        worst = np.maximum(f_ratio, p_ratio)
        i = int(np.argmax(worst))
        over = worst > 1.0
        factor[over] = np.maximum(factor[over], np.maximum(energy[over, k] / h.energy_budget, 1.0 + 1e-6))
        reports.append(HazardReport(
            site=h.site, body_region=h.region.name, human_mass=h.human_mass, force_limit=h.force_limit,
            pressure_limit=h.pressure_limit, energy_budget=h.energy_budget, force_ratio=float(np.max(f_ratio)),
            pressure_ratio=float(np.max(p_ratio)), worst_gamma=float(gamma[i]), worst_time=float(t[i]),
            worst_speed=float(speed[i, k]), worst_effective_mass=float(mass[i, k]), passed=not over.any(),
            margin=h.margin, orientation=h.orientation))
    return tuple(reports), factor


@lru_cache(maxsize=256)
def damped_limit_of(contact: vs.Contact, force_limit: float, pressure_limit: float) -> vs.DampedLimit:
    """:func:`vsensor.damped_limit` of a hazard's contact and limits (its tissue's damping), computed once."""
    return vs.damped_limit(contact, force_limit, pressure_limit)


@lru_cache(maxsize=256)
def _surrogate(limit: vs.DampedLimit, lo_step: int, hi_step: int):
    return fit_speed_surrogate(limit.max_speed, (10.0 ** (lo_step / _RANGE_STEP), 10.0 ** (hi_step / _RANGE_STEP)))


def surrogate_of(limit: vs.DampedLimit, reduced_mass):
    """The surrogate of ``limit.max_speed`` (:func:`planner.surrogate.fit_speed_surrogate`) over a mass range
    covering ``reduced_mass`` [kg] (finite values; rounded outwards to an eighth of a decade, and fitted once
    per range)."""
    mu = np.asarray(reduced_mass, float)
    mu = mu[np.isfinite(mu) & (mu > 0)]
    if mu.size == 0:
        mu = np.array([1.0])
    lo = math.floor(_RANGE_STEP * math.log10(float(np.min(mu)) / 1.01))
    hi = max(math.ceil(_RANGE_STEP * math.log10(float(np.max(mu)) * 1.01)), lo + _RANGE_STEP)
    return _surrogate(limit, lo, hi)


def _reduced(mass, human_mass):
    """Reduced mass [kg] (n,) of the robot's effective mass and ``M_h``; infinite only where both are."""
    mu = np.full(mass.shape, float(human_mass))
    finite = np.isfinite(mass)
    if finite.any():
        mu[finite] = vs.reduced_mass(mass[finite], human_mass)
    return mu


def _damped_ratio(limit: vs.DampedLimit, speed, mass, human_mass):
    """``v / v_max(mu)`` (n,) at samples of normal speed ``speed`` [m/s] and effective mass ``mass`` [kg] (0 where not
    moving towards the person, inf where ``v_max`` is 0)."""
    mu = _reduced(mass, human_mass)
    ratio = np.zeros(speed.size)
    moving = speed > 0
    if moving.any():
        v_max = limit.max_speed(mu[moving])
        with np.errstate(divide="ignore"):
            ratio[moving] = np.where(v_max > 0, speed[moving] / v_max, np.inf)
    return ratio


def check_damped_samples(hazards, limits, t, gamma, speed, mass):
    """Exact damped check of timed samples (module docstring): :func:`check_samples` for damped hazards.

    Parameters
    ----------
    hazards : sequence of planner.spec.Hazard
    limits : sequence of vsensor.DampedLimit
        One per hazard (:func:`damped_limit_of`).
    t, gamma : ndarray (n,)
        Sample times [s] and normalised path position.
    speed, mass : ndarray (n, H)
        Normal speed [m/s] and effective mass [kg] (:func:`hazard_energy`).

    Returns
    -------
    reports : tuple of HazardReport
    factor : ndarray (n,)
        Per sample, the largest ``(v / v_max)^2`` (> 1) over the hazards whose limits it exceeds (0 where none).
    """
    reports, factor = [], np.zeros(t.size)
    for k, (h, limit) in enumerate(zip(hazards, limits)):
        v = speed[:, k]
        mu = _reduced(mass[:, k], h.human_mass)
        moving = v > 0
        ratio = _damped_ratio(limit, v, mass[:, k], h.human_mass)
        over = ratio > 1.0
        factor[over] = np.maximum(factor[over], np.maximum(ratio[over] ** 2, 1.0 + 1e-6))
        i = int(np.argmax(ratio))
        pick = np.argsort(-ratio)[:PEAK_CANDIDATES]
        pick = pick[moving[pick] & np.isfinite(mu[pick])]
        f_ratio = p_ratio = 0.0
        if pick.size:
            r = vs.peak(h.contact, mu[pick], math.inf, v[pick], method="phase")
            f_ratio = float(np.max(np.asarray(r.force) / h.force_limit))
            p_ratio = float(np.max(np.asarray(r.pressure) / h.pressure_limit))
        reports.append(HazardReport(
            site=h.site, body_region=h.region.name, human_mass=h.human_mass, force_limit=h.force_limit,
            pressure_limit=h.pressure_limit, energy_budget=h.energy_budget, force_ratio=f_ratio,
            pressure_ratio=p_ratio, worst_gamma=float(gamma[i]), worst_time=float(t[i]), worst_speed=float(v[i]),
            worst_effective_mass=float(mass[i, k]), passed=not over.any(), margin=h.margin,
            orientation=h.orientation, damping=h.damping, speed_ratio=float(ratio[i])))
    return tuple(reports), factor


def _model_summary(h) -> dict:
    c = h.contact
    return {"impactor": repr(c.impactor), "surface": repr(c.surface), "orientation": h.orientation,
            "tissue_thickness_m": c.thickness, "tissue_law": repr(c.tissue.law), "tissue_damping_s_per_m": c.tissue.damping,
            "shape_factor": c.shape_factor, "region_source": h.region.source}


class PFLConstraint:
    """Power and force limiting of every (site, body region, orientation) hazard of a spec (module docstring).

    Parameters
    ----------
    robot : robots.Robot
    spec : SafetySpec
        Sites, body regions, contact, limit set, damping and collision direction.
    surrogate : bool, optional
        Plan with the surrogate of the largest safe speed and check with the damped model's ``v_max(mu)``:
        default (None) for the damped hazards only, the undamped ones with their exact energy budget. True: every
        hazard, undamped ones too (the two routes then agree; a damped hazard has no energy budget, so False is
        refused for one).
    """

    kind = "pfl"

    def __init__(self, robot, spec: SafetySpec, *, surrogate: bool | None = None):
        if not isinstance(spec, SafetySpec):
            raise ValueError(f"spec must be a planner.SafetySpec, got {type(spec).__name__}")
        if surrogate not in (None, True, False):
            raise ValueError(f"surrogate must be None, True or False, got {surrogate!r}")
        self.robot, self.spec = robot, spec
        self.hazards = resolve(spec, robot)
        damped = [h for h in self.hazards if h.damping > 0]
        if surrogate is False and damped:
            raise ValueError(f"site {damped[0].site!r} on {damped[0].label!r} has a damped tissue "
                             f"({damped[0].damping:g} s/m), which has no energy budget: it needs the surrogate route")
        self._route = np.array([bool(surrogate) or h.damping > 0 for h in self.hazards])
        self._limits = {k: damped_limit_of(h.contact, h.force_limit, h.pressure_limit)
                        for k, h in enumerate(self.hazards) if self._route[k]}
        self._surrogates = {}
        self.sites = tuple(dict.fromkeys(h.site for h in self.hazards))
        self.targets = robots.targets_of(robot, self.sites)
        self.joints = tuple(sorted({t.joint for t in self.targets}))
        self._budget = np.array([h.energy_budget for h in self.hazards])
        self._memo = {}  # the bounds between samples of the last trajectory checked (_between)

    def __getstate__(self):  # the bounds kept for the last trajectory checked are not part of the constraint
        state = dict(self.__dict__)
        state["_memo"] = {}
        return state

    def _energy(self, points: Points):
        """:func:`hazard_energy` at the points; at timed samples of the same trajectory (pieces) as the last check, the
        instants checked before are looked up, not evaluated again (the engine's halving checks them again)."""
        pieces, t = getattr(points, "pieces", None), points.time
        if pieces is None or t is None:
            return hazard_energy(self.robot, self.hazards, points.q, points.dq, self.spec.mode,
                                 self.spec.human_position, states=points.states)
        memo = self._memo
        if memo.get("pieces") is not pieces:
            memo.clear()
            memo["pieces"] = pieces
        known = memo.setdefault("energy", {})
        keys = t.tolist()
        todo = np.array([i for i, k in enumerate(keys) if k not in known], dtype=np.intp)
        if todo.size:
            e, v, m = hazard_energy(self.robot, self.hazards, points.q[todo], points.dq[todo], self.spec.mode,
                                    self.spec.human_position, states=points.states.take(todo))
            for j, i in enumerate(todo.tolist()):
                known[keys[i]] = (e[j], v[j], m[j])
        rows = [known[k] for k in keys]
        return tuple(np.array([r[c] for r in rows]).reshape(len(keys), len(self.hazards)) for c in range(3))

    def grid_bound(self, points: Points) -> GridBound:
        energy, speed, mass = self._energy(points)
        with np.errstate(divide="ignore"):
            per_hazard = (1.0 - MARGIN) * self._budget[None, :] / energy
        speeds = {}
        for k, limit in self._limits.items():
            h = self.hazards[k]
            mu = _reduced(mass[:, k], h.human_mass)
            moving = (speed[:, k] > 0) & np.isfinite(mu)
            sur = surrogate_of(limit, mu[moving])
            self._surrogates[k] = sur
            v_sur = np.full(mu.shape, np.inf)
            v_sur[moving] = sur(mu[moving])
            speeds[k] = v_sur
            with np.errstate(divide="ignore"):
                per_hazard[:, k] = np.where(moving, (1.0 - MARGIN) * (v_sur / np.where(moving, speed[:, k], 1.0)) ** 2,
                                            np.inf)
        binding = np.argmin(per_hazard, axis=1)
        hazards = self.hazards

        def describe(i):
            k = binding[i]
            h = hazards[k]
            if k in speeds:
                return (f"site {h.site!r} on {h.label!r} (PFL, damping {h.damping:g} s/m, largest safe speed "
                        f"{speeds[k][i]:.3g} m/s)")
            return f"site {h.site!r} on {h.label!r} (PFL, energy budget {h.energy_budget:.3g} J)"

        return GridBound(np.min(per_hazard, axis=1), describe)

    def check(self, points: Points) -> Check:
        energy, speed, mass = self._energy(points)
        budget = np.nonzero(~self._route)[0]
        damped = np.nonzero(self._route)[0]
        entries = [None] * len(self.hazards)
        factor = np.zeros(points.gamma.size)
        if budget.size:
            rep, f = check_samples([self.hazards[k] for k in budget], points.time, points.gamma, energy[:, budget],
                                   speed[:, budget], mass[:, budget])
            for k, r in zip(budget, rep):
                entries[k] = r
            factor = np.maximum(factor, f)
        if damped.size:
            rep, f = check_damped_samples([self.hazards[k] for k in damped], [self._limits[k] for k in damped],
                                          points.time, points.gamma, speed[:, damped], mass[:, damped])
            for k, r in zip(damped, rep):
                entries[k] = r
            factor = np.maximum(factor, f)
        between = None
        if getattr(points, "pieces", None) is not None and points.q.shape[0] >= 2:
            between, entries = self._between(points, energy, speed, mass, entries)
        return Check(tuple(entries), factor, between)

    def _between(self, points: Points, energy, speed, mass, entries):
        """The bound between consecutive (time-ordered) samples of every hazard: per interval the largest ratio over the
        limit in ``sdot^2`` terms (``bound / E*`` undamped, the squared speed-ratio bound damped), and the entries with
        their bound, gap and scope.

        Per (site, M_h) the bounds of the transferable energy (:func:`robots.energy_bound`) and, where a damped hazard
        needs it, of the speed of every point (:func:`robots.speed_bound`) over each interval; a damped hazard's bound
        is then :meth:`vsensor.DampedLimit.speed_ratio_bound` of the two. The bounds of an interval depend only on the
        trajectory (its pieces) and the interval's two instants: they are kept for the same pieces, so that checking a
        sample set again after adding instants (the engine's halving of open intervals) bounds only the intervals that
        are new."""
        robot, t = self.robot, points.time
        if np.any(np.diff(t) <= 0):
            raise ValueError("the samples must be in increasing time order for the bound between them")
        entries = list(entries)
        n = t.size - 1
        try:
            robots.bounds.chain_constants(robot)
        except ValueError as exc:  # a joint the bounds are not derived for: the checked instants only, saying why
            for k in range(len(self.hazards)):
                entries[k] = replace(entries[k], scope=f"checked instants ({exc})")
            return np.zeros(n), tuple(entries)
        memo = self._memo
        if memo.get("pieces") is not points.pieces:
            memo.clear()
            memo["pieces"] = points.pieces
        keys = {}
        for k, hz in enumerate(self.hazards):
            keys.setdefault((hz.site, hz.human_mass), []).append(k)
        spans = list(zip(t[:-1].tolist(), t[1:].tolist()))
        known = {key: memo.setdefault(key, {}) for key in keys}
        real = np.ones(n, dtype=bool) if points.intervals is None else np.asarray(points.intervals, bool)
        for i in np.nonzero(~real)[0]:  # not an interval of the trajectory (a step between runs): nothing to bound
            for key in keys:
                known[key].setdefault(spans[i], (0.0,) + (0.0,) * len(keys[key]))
        need = {key: np.array([sp not in known[key] for sp in spans], dtype=bool) for key in keys}
        todo = np.nonzero(np.logical_or.reduce(list(need.values())))[0] if keys else np.zeros(0, dtype=np.intp)
        if todo.size:
            # first over longer spans (runs of up to COARSE intervals within one piece of smooth acceleration): where
            # that bound is within every hazard's limit it holds for each interval in the run, which then needs no
            # bound of its own
            first, last = _runs(todo, t, points.pieces.acceleration_breaks(), COARSE)
            long_ = last > first
            if long_.any():
                ca, cb = first[long_], last[long_] + 1
                coarse = self._bound_spans(points, energy, keys, ca, cb, {key: np.ones(ca.size, bool) for key in keys})
                for key, got in coarse.items():
                    ok = np.max(got[:, 1:], axis=1) <= 1.0
                    for f, l_, row, good in zip(first[long_].tolist(), last[long_].tolist(), got, ok.tolist()):
                        if good:
                            for i in range(f, l_ + 1):
                                known[key][spans[i]] = tuple(row.tolist())
                            need[key][f:l_ + 1] = False
            todo = np.nonzero(np.logical_or.reduce(list(need.values())))[0]
            if todo.size:
                fine = self._bound_spans(points, energy, keys, todo, todo + 1, {key: need[key][todo] for key in keys})
                for key, got in fine.items():
                    rows = todo[need[key][todo]]
                    for i, row in zip(rows.tolist(), got):
                        known[key][spans[i]] = tuple(row.tolist())
        ratio = np.zeros(n)
        for key, ks in keys.items():
            got = np.array([known[key][sp] for sp in spans]).reshape(n, 1 + len(ks))
            bound_e = got[:, 0]
            for col, k in enumerate(ks, start=1):
                hz = self.hazards[k]
                r = got[:, col]
                if self._route[k]:  # damped: the speed ratio v / v_max(mu), in sdot^2 terms its square
                    limit = self._limits[k]
                    r_speed = np.sqrt(r)
                    at = _damped_ratio(limit, speed[:, k], mass[:, k], hz.human_mass)
                    inside = at <= 1.0
                    bound_of, ends = r_speed, np.maximum(at[:-1], at[1:])
                else:
                    inside = energy[:, k] <= hz.energy_budget
                    bound_of = _peak_ratio(hz, bound_e)
                    ends = _peak_ratio(hz, np.maximum(energy[:-1, k], energy[1:, k]))
                # where the hazard fails at a checked instant its entry fails already (and the interval is slowed
                # for it); a hazard without a bound on some interval is judged at its checked instants (below):
                # neither hides the other hazards' bounds there
                judged = inside[:-1] & inside[1:] & np.isfinite(r)
                ratio = np.maximum(ratio, np.where(judged, r, 0.0))
                e0 = entries[k]
                if not np.isfinite(r).all():
                    # no bound from the stated quantities on some interval (a clamped contact in a direction the robot
                    # can hardly move in, its effective mass unbounded): judged at the checked instants only
                    entries[k] = replace(e0, scope="checked instants")
                    continue
                worst = int(np.argmax(r)) if n else 0
                bound_ratio = float(np.atleast_1d(bound_of)[worst]) if n else e0.sampled_ratio
                gaps = np.atleast_1d(bound_of) - ends
                entries[k] = replace(e0, bound_ratio=bound_ratio, gap=float(np.max(gaps)) if gaps.size else 0.0,
                                     scope="every instant", passed=bool(e0.passed and np.all(r[judged] <= 1.0)))
        return ratio, tuple(entries)

    def _judge(self, ks):
        """For :func:`robots.energy_bound`: the ratios (m, len(ks)) in ``sdot^2`` terms of the hazards ``ks`` of one
        (site, M_h) at bounds of the energy [J], the speed [m/s] and the reduced mass [kg] (m,): ``E / E*``
        undamped, the square of :meth:`vsensor.DampedLimit.speed_ratio_bound` damped."""
        hazards = [(self.hazards[k], self._limits.get(k)) for k in ks]

        def judge(e, v, mu):
            out = np.empty((e.size, len(hazards)))
            for j, (hz, limit) in enumerate(hazards):
                if limit is None:
                    out[:, j] = e / hz.energy_budget
                else:
                    out[:, j] = limit.speed_ratio_bound(e, v, np.minimum(mu, hz.human_mass)) ** 2
            return np.where(np.isnan(out), np.inf, out)

        return judge

    def _bound_spans(self, points: Points, energy, keys, ia, ib, rows):
        """Per (site, M_h) key, :func:`robots.energy_bound` [J] and its judged ratios (:meth:`_judge`) over the spans
        from sample ``ia`` to sample ``ib`` (m,) where ``rows[key]`` (m,) is set: {key: array (rows, 1 + hazards) of
        the energy bound and each hazard's ratio}. What the targets share is computed once."""
        robot, states, t = self.robot, points.states, points.time
        Minv = states.inverse_mass_matrix
        used, where = np.unique(np.r_[ia, ib], return_inverse=True)  # each sample once
        wa, wb = where[:ia.size], where[ia.size:]
        M = np.linalg.inv(Minv[used])
        Ma, Mb = M[wa], M[wb]
        motion = points.pieces.interval_motion(t[ia], t[ib])  # |qdot|, |qddot|, |qdddot| over each span
        h = t[ib] - t[ia]
        shared = robots.bounds.shared_terms(robot, Minv[ia], Ma, Mb, motion, h)
        sub = states.take(used)
        out = {}
        for key, ks in keys.items():
            sel = np.nonzero(rows[key])[0]
            if sel.size == 0:
                out[key] = np.zeros((0, 1 + len(ks)))
                continue
            site, human_mass = key
            tgt = robots.target(robot, site)
            ts = robots.target_states(robot, sub, tgt)
            ra, rb = wa[sel], wb[sel]
            a = robots.TargetStates(tgt, ts.G0[ra], ts.G1[ra], ts.J0[ra], ts.J1[ra], ts.rotation[ra])
            b = robots.TargetStates(tgt, ts.G0[rb], ts.G1[rb], ts.J0[rb], ts.J1[rb], ts.rotation[rb])
            e = energy[:, ks[0]]
            bound_e, ratios = robots.energy_bound(
                robot, a, b, Minv[ia[sel]], Minv[ib[sel]], Ma[sel], Mb[sel], points.dq[ia[sel]], points.dq[ib[sel]],
                e[ia[sel]], e[ib[sel]], tuple(x[sel] for x in motion), h[sel], human_mass,
                shared={k: v[sel] for k, v in shared.items()}, judge=self._judge(ks))
            out[key] = np.column_stack([bound_e, ratios])
        return out

    def settings(self) -> dict:
        s = self.spec
        models = {}
        for k, h in enumerate(self.hazards):
            m = _model_summary(h)
            if self._route[k]:
                m["check"] = "damped: v <= v_max(mu) of the exact Hunt-Crossley model"
                m["check_error_bound"] = self._limits[k].error_bound
                sur = self._surrogates.get(k)
                m["surrogate"] = sur.summary() if sur is not None else None
            else:
                m["check"] = "energy budget E* of the undamped model"
            models[f"{h.site}/{h.label}"] = m
        solvers = ([SOLVER] if not self._route.all() else []) + ([SOLVER_DAMPED] if self._route.any() else [])
        return {"contact": s.contact, "limits": s.limit_set, "margin": s.margin, "mode": s.mode,
                "human_position_m": s.human_position, "damping_s_per_m": s.damping,
                "solver": "; ".join(solvers), "models": models}
