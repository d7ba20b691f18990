"""Offline speed and separation monitoring: the human zones of a cell as one safety constraint of the retime
engine, and the SSM retime and certificate (thin calls of :func:`planner.retime` and :func:`planner.certify`).

At each grid point, per site and zone, ``sdot^2 <= (1 - PLAN_MARGIN) (v_allow(d) / c)^2`` with ``c`` the closing
speed per unit ``sdot`` (only where ``c > 0``). The dense check: closing speed <= v_allow(d) (relative
tolerance :data:`SPEED_TOLERANCE`) and, for the contact the braking model predicts (:func:`contact_speed`),
the exact :func:`vsensor.peak` force and pressure within the ISO/TS 15066 limits. A sample closing in too
fast asks ``sdot^2`` to shrink by ``(c / v_allow)^2``. Between the checked instants an upper bound of the speed
ratio holds (:mod:`planner.ssm.between`); an interval whose bound exceeds 1 while both ends pass is halved by the
engine and slowed where that does not prove it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

import robots
import vsensor as vs

from ..constraints import Check, GridBound, Points
from ..engine import certify as _certify_any
from ..engine import retime as _retime_any
from ..spec import SafetySpec
from .approach import approach_state, pfl_closing_speed, refuse_damped_pfl, site_pairs, site_states
from .between import closing_bound, closing_ratio_bound, inverse_mass_floor, normal_bound, site_mass_growth
from .separation import SeparationModel, allowed_speed_of, contact_speed, separation_model
from .zones import as_zones

__all__ = ["PLAN_MARGIN", "SPEED_TOLERANCE", "ZoneConstraint", "ZoneReport", "certify", "retime"]

#: Relative tolerance of the dense speed check (round-off of the closed form).
SPEED_TOLERANCE = 1e-9

#: Relative margin of the grid bound on ``sdot^2`` (instead of :data:`planner.MARGIN`): the bound between the checked
#: instants (:mod:`planner.ssm.between`) exceeds the samples by a first-order term in their spacing, so a trajectory
#: planned at 1e-4 below the limit is proven only after many halvings (the paper line 0.3 m from an operator: 54 s
#: instead of 0.03 s); 5e-3 in ``sdot^2`` (0.25 % of the speed) lets a few prove it (1.3 s, 0.23 % longer), measured.
PLAN_MARGIN = 5e-3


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
    scope : str
        What the speed check covers: ``"every instant"`` (an upper bound of the speed ratio holds between the checked
        instants, :mod:`planner.ssm.between`) or ``"checked instants"`` (no bound is derived: a joint the bounds are
        not derived for, or a trajectory checked without its pieces). Always at the robot's contact sites.
    bound_ratio : float or None
        That upper bound of closing speed / v_allow over every instant between the checked ones; None where only the
        checked instants are judged.
    gap : float or None
        The largest difference over the intervals between checked instants between the bound and the larger sampled
        speed ratio at the interval's two ends.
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
    scope: str = "checked instants"
    bound_ratio: float | None = None
    gap: float | None = None
    kind: ClassVar[str] = "ssm"

    @property
    def ratio(self) -> float:
        """The largest of the speed, force and pressure ratios (and of the speed ratio's bound between the checked
        instants)."""
        r = max(self.speed_ratio, self.force_ratio, self.pressure_ratio)
        return r if self.bound_ratio is None else max(r, self.bound_ratio)

    def summary(self) -> str:
        """The worst sample in words."""
        if self.speed_ratio >= max(self.force_ratio, self.pressure_ratio):
            between = ("" if self.bound_ratio is None else
                       f"; at most {self.bound_ratio:.6f} x at every instant between the checked ones")
            return (f"site {self.site!r} {'still ' if not self.passed else ''}closes in on zone {self.zone!r} at "
                    f"{self.speed_ratio:.6f} x v_allow at gamma = {self.worst_gamma:.3f} (t = {self.worst_time:.3f} s, "
                    f"{self.worst_distance:.3f} m away, v_allow {self.worst_allowed_speed:.3g} m/s{between})")
        return (f"site {self.site!r} near zone {self.zone!r} would reach the person at {self.contact_speed:.3g} m/s, "
                f"{max(self.force_ratio, self.pressure_ratio):.4f} x its limit")


def _evaluate(robot, points: Points, pairs_of_zones, zones, m, pfl):
    """Per zone: (pairs, approach quantities (:func:`approach_state`), v_PFL as a closing speed, v_allow), (N, S)."""
    out = []
    cache = {}
    for z, pairs in zip(zones, pairs_of_zones):
        key = pairs.sites
        if key not in cache:
            cache[key] = site_states(robot, points.q, points.dq, pairs.sites, states=points.states)
        pos, vel, A, axis = cache[key]
        ap = approach_state(pos, vel, A, axis, z.nearest(pos), pairs.radius)
        vp = pfl_closing_speed(pairs, ap) if pfl else np.zeros_like(ap["distance"])
        out.append((pairs, ap, vp, allowed_speed_of(m, ap["distance"], vp)))
    return out


class ZoneConstraint:
    """Speed and separation monitoring (ISO/TS 15066 clause 5.5.4) of every site against human zones, combined
    with power and force limiting at contact (module docstring; :mod:`planner.ssm`).

    Parameters
    ----------
    robot : robots.Robot
    spec : SafetySpec
        Sites, contact and limit set; the body regions of zones without their own.
    zones : zone or sequence of PointZone, BoxZone, CapsuleZone
    separation : SeparationModel, optional
        Default :data:`DEFAULT_SEPARATION`.
    pfl : bool
        True (default): a site may reach the person at its PFL-safe speed. False: SSM only (``v_PFL = 0``,
        stop before contact).
    """

    kind = "ssm"

    def __init__(self, robot, spec: SafetySpec, zones, separation: SeparationModel | None = None, *,
                 pfl: bool = True):
        if not isinstance(spec, SafetySpec):
            raise ValueError(f"spec must be a planner.SafetySpec, got {type(spec).__name__}")
        self.robot, self.spec, self.pfl = robot, spec, bool(pfl)
        self.separation = separation_model(separation)
        self.zones, self.names = as_zones(zones)
        self._pairs = tuple(site_pairs(robot, spec, z.body_region) for z in self.zones)
        if self.pfl:
            for pairs in self._pairs:
                refuse_damped_pfl(pairs)
        self.joints = robots.site_joints(robot, tuple(dict.fromkeys(s for p in self._pairs for s in p.sites)))
        self._memo = {}  # the bounds between samples of the last trajectory checked (_between)

    def __getstate__(self):  # the bounds kept for the last trajectory checked are not part of the constraint
        state = dict(self.__dict__)
        state["_memo"] = {}
        return state

    def grid_bound(self, points: Points) -> GridBound:
        n = points.q.shape[0]
        x_upper = np.full(n, np.inf)
        where = [None] * n
        for name, (pairs, ap, vp, va) in zip(self.names, _evaluate(self.robot, points, self._pairs, self.zones, self.separation,
                                                                   self.pfl)):
            closing = ap["closing"]
            with np.errstate(divide="ignore", invalid="ignore"):
                bound = np.where(closing > 0, (1.0 - PLAN_MARGIN) * (va / np.where(closing > 0, closing, 1.0)) ** 2,
                                 np.inf)
            j = np.argmin(bound, axis=1)
            b = bound[np.arange(n), j]
            for i in np.nonzero(b < x_upper)[0]:
                where[i] = (pairs.sites[j[i]], name, float(ap["distance"][i, j[i]]))
            x_upper = np.minimum(x_upper, b)
        only = "" if self.pfl else " (SSM only: the robot must stop inside the protective distance)"

        def describe(i):
            if where[i] is None:
                return "no zone limits the motion there"
            site, zone, d = where[i]
            return f"site {site!r} is {d:.3f} m from zone {zone!r}{only}"

        return GridBound(x_upper, describe)

    def check(self, points: Points) -> Check:
        m, pfl, t, gamma = self.separation, self.pfl, points.time, points.gamma
        reports, factor, sampled = [], np.zeros(t.size), []
        for name, (pairs, ap, vp, va) in zip(self.names, _evaluate(self.robot, points, self._pairs, self.zones, m, pfl)):
            dist, closing = ap["distance"], ap["closing"]
            c = np.maximum(closing, 0.0)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(c > 0, c / np.where(va > 0, va, 0.0), 0.0)
            # a non-finite state or limit is never taken as safe
            ratio[~np.isfinite(closing) | ~np.isfinite(dist) | np.isnan(va) | np.isnan(ratio)] = np.inf
            over = ratio > 1.0 + SPEED_TOLERANCE
            factor = np.maximum(factor, np.max(np.where(over, ratio * ratio, 0.0), axis=1))  # speed ~ sdot
            sampled.append((pairs, ap, ratio))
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
        between = None
        if getattr(points, "pieces", None) is not None and t.size >= 2:
            between, reports = self._between(points, sampled, reports)
        return Check(tuple(reports), factor, between)

    def _between(self, points: Points, sampled, reports):
        """The bound of :mod:`planner.ssm.between` on every interval between consecutive (time-ordered) samples: per
        interval the largest ``(bound / (1 + SPEED_TOLERANCE))^2`` (sdot^2 terms) over the pairs whose two ends pass,
        and the reports with their bound, gap and scope.

        The bound of an interval depends only on the trajectory (its pieces) and its two instants: it is kept for the
        same pieces, so that checking a sample set again after adding instants (the engine's halving) bounds only the
        intervals that are new."""
        robot, t = self.robot, points.time
        if np.any(np.diff(t) <= 0):
            raise ValueError("the samples must be in increasing time order for the bound between them")
        n = t.size - 1
        reports = list(reports)
        try:
            robots.bounds.chain_constants(robot)
        except ValueError as exc:
            return np.zeros(n), tuple(replace(r, scope=f"checked instants ({exc})") for r in reports)
        memo = self._memo
        if memo.get("pieces") is not points.pieces:
            memo.clear()
            memo["pieces"] = points.pieces
        known = memo.setdefault("spans", {})
        spans = list(zip(t[:-1].tolist(), t[1:].tolist()))
        real = np.ones(n, dtype=bool) if points.intervals is None else np.asarray(points.intervals, bool)
        todo = np.array([i for i, sp in enumerate(spans) if real[i] and sp not in known], dtype=np.intp)
        if todo.size:
            for i, row in zip(todo.tolist(), self._bound_rows(points, sampled, todo)):
                known[spans[i]] = row
        zero = np.zeros(len(reports))  # a step between runs of intervals: not bounded, not judged
        bound = np.array([known[sp] if real[i] else zero for i, sp in enumerate(spans)]).reshape(n, len(reports))
        out = np.zeros(n)
        k = 0
        for pairs, ap, ratio in sampled:
            for j in range(len(pairs.sites)):
                r, e0 = bound[:, k], reports[k]
                inside = ratio[:, j] <= 1.0 + SPEED_TOLERANCE
                judged = inside[:-1] & inside[1:] & np.isfinite(r)
                out = np.maximum(out, np.where(judged, (r / (1.0 + SPEED_TOLERANCE)) ** 2, 0.0))
                if not np.isfinite(r).all():
                    reports[k] = replace(e0, scope="checked instants")
                else:
                    ends = np.maximum(ratio[:-1, j], ratio[1:, j])
                    reports[k] = replace(e0, bound_ratio=float(np.max(r)) if n else e0.speed_ratio,
                                         gap=float(np.max(r - ends)) if n else 0.0, scope="every instant",
                                         passed=bool(e0.passed and np.all(r[judged] <= 1.0 + SPEED_TOLERANCE)))
                k += 1
        return out, tuple(reports)

    def _bound_rows(self, points: Points, sampled, rows):
        """The bound (len(rows), pairs) on the intervals ``rows`` (from sample ``i`` to ``i + 1``), per (zone, site) pair
        in the order of the reports: first with the body part's mass for the robot's (cheap, and enough where the
        site is far from the limit), then, where that exceeds 1, with the bounds of the robot's reduced mass."""
        robot, t = self.robot, points.time
        ia, ib = rows, rows + 1
        h = t[ib] - t[ia]
        motion = points.pieces.interval_motion(t[ia], t[ib])
        sites = tuple(dict.fromkeys(s for pairs, _, _ in sampled for s in pairs.sites))
        speed = {}
        used, where = np.unique(np.r_[ia, ib], return_inverse=True)  # each sample once
        wa, wb = where[:ia.size], where[ia.size:]
        sub = points.states.take(used)
        for site in sites:
            tgt = robots.target(robot, site)
            ts = robots.target_states(robot, sub, tgt)
            a = robots.TargetStates(tgt, ts.G0[wa], ts.G1[wa], ts.J0[wa], ts.J1[wa], ts.rotation[wa])
            b = robots.TargetStates(tgt, ts.G0[wb], ts.G1[wb], ts.J0[wb], ts.J1[wb], ts.rotation[wb])
            speed[site] = robots.speed_bound(robot, a, b, points.dq[ia], points.dq[ib], motion, h, acceleration=True)
        mass_terms = {}

        def masses_of():  # M and what the mass bounds share, once per set of intervals, for every site
            if not mass_terms:
                Minv = sub.inverse_mass_matrix
                M = np.linalg.inv(Minv)
                mass_terms.update(Minv=Minv, M=M, dq=points.dq[used],
                                  shared=robots.bounds.shared_terms(robot, Minv[wa], M[wa], M[wb], motion, h))
            return mass_terms

        out = np.zeros((rows.size, sum(len(p.sites) for p, _, _ in sampled)))
        k = 0
        for pairs, ap, _ in sampled:
            dist, centre, closing = ap["distance"], ap["centre"], ap["closing"]
            for j, site in enumerate(pairs.sites):
                V, A = speed[site]
                C, turn_n = closing_bound(V, A, closing[ia, j], closing[ib, j], centre[ia, j], centre[ib, j], h)
                has_axis = robot.site(site).axis is not None
                N, s_lo, turn_u = np.zeros(rows.size), np.full(rows.size, -np.inf), np.full(rows.size, np.inf)
                if has_axis:
                    omega = np.sum(motion[0][:, list(robots.target(robot, site).chain)], axis=1)
                    nrm = np.maximum(ap["normal"][:, j], 0.0)
                    N, s_lo, turn_u = normal_bound(V, A, omega, nrm[ia], nrm[ib], ap["across"][ia, j],
                                                   ap["across"][ib, j], closing[ia, j], closing[ib, j],
                                                   centre[ia, j], centre[ib, j], h)
                regions = [(e_r, float(1.0 / inv) if inv > 0 else np.inf)
                           for e_r, inv in zip(pairs.energy[j], pairs.inv_human_mass[j]) if np.isfinite(e_r)]

                def judge(sel, growth=None):
                    vn = vu = np.zeros(sel.size)
                    if self.pfl:
                        vn = vu = np.full(sel.size, np.inf)
                        for e_r, m_h in regions:
                            c = 0.0 if np.isinf(m_h) else 1.0 / m_h
                            if growth is None:  # the robot's mass infinite: 1/M_h
                                i_n = i_u = np.full(sel.size, c)
                            else:
                                g = growth[(site, m_h)]
                                lam_min, lam_max = lam[:, 0], lam[:, 1]
                                i_n = inverse_mass_floor(ap["inv_n"][ia[sel], j], lam_max, lam_min, c, turn_n[sel],
                                                         h[sel], g)
                                # along the link's axis (s_lo <= 0) the link model's robot mass is infinite
                                i_u = np.where(s_lo[sel] > 0, inverse_mass_floor(
                                    ap["inv_u"][ia[sel], j], lam_max, lam_min, c, turn_u[sel], h[sel], g), c)
                            vn = np.minimum(vn, np.sqrt(2.0 * e_r * i_n))
                            vu = np.minimum(vu, np.sqrt(2.0 * e_r * i_u))
                    return closing_ratio_bound(self.separation, V[sel], C[sel], N[sel], dist[ia[sel], j],
                                               dist[ib[sel], j], h[sel], vn, vu, has_axis)

                r = judge(np.arange(rows.size))
                again = np.nonzero(~(r <= 1.0))[0]
                if self.pfl and again.size:
                    human = sorted({m for _, m in regions})
                    mt = masses_of()
                    growth = site_mass_growth(robot, sub, mt["Minv"], mt["M"], mt["dq"], wa[again], wb[again],
                                              tuple(x[again] for x in motion), h[again],
                                              {k: v[again] for k, v in mt["shared"].items()}, (site,), human)
                    lam = np.linalg.eigvalsh(ap["A"][ia[again], j])[:, [0, -1]]  # A's extremes at the starts
                    r[again] = np.minimum(r[again], judge(again, growth))
                out[:, k] = r
                k += 1
        return out
    def settings(self) -> dict:
        s = self.spec
        return {"separation": self.separation.summary(), "pfl": self.pfl, "speed_tolerance": SPEED_TOLERANCE,
                "contact": s.contact, "limits": s.limit_set, "margin": s.margin, "zones": list(self.names),
                "direction": "site to nearest zone point; inside a zone: whole speed, largest effective mass",
                "solver": "vsensor.peak energy method (exact, undamped)"}


def certify(robot, trajectory, spec: SafetySpec, zones, separation: SeparationModel | None = None, *,
            pfl: bool = True, samples_per_interval: int = 10, rate: float = 1000.0):
    """Dense check of a timed trajectory against speed and separation monitoring (+ PFL at contact).

    :func:`planner.certify` with a :class:`ZoneConstraint` (parameters as there).

    Returns
    -------
    planner.Certificate
        Its ``zones`` entries are :class:`ZoneReport`.
    """
    return _certify_any(robot, trajectory, ZoneConstraint(robot, spec, zones, separation, pfl=pfl),
                        samples_per_interval=samples_per_interval, rate=rate)


def retime(robot, waypoints, spec: SafetySpec, zones, *, separation: SeparationModel | None = None, pfl: bool = True,
           **retime_kwargs):
    """Fastest motion along the path that keeps every site within v_allow of every human zone.

    :func:`planner.retime` with a :class:`ZoneConstraint`. Motion away from every zone is not limited (no PFL
    bound without distance credit): to add power and force limiting everywhere, retime with both,
    ``planner.retime(robot, waypoints, [spec, ZoneConstraint(robot, spec, zones)])``.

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
    **retime_kwargs
        ``times``, ``path_tolerance`` (keep within it of the waypoints' polyline, checked at every sample),
        ``gridpoints``, joint limits, sampling, ``max_iterations``, as in :func:`planner.retime`.

    Returns
    -------
    planner.RetimeResult
    """
    return _retime_any(robot, waypoints, ZoneConstraint(robot, spec, zones, separation, pfl=pfl), **retime_kwargs)
