"""Site kinematics towards a person: per-configuration site points, velocities, ``J M^-1 J^T`` and link axes
(one pinocchio pass each), the separation and closing speed along the line of approach, and the PFL-safe
speed of the point and link contact models as a closing speed (see :mod:`planner.ssm`)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

import robots

from ..constraints import MARGIN
from ..spec import SafetySpec, resolve
from ._validate import finite_array
from .separation import SeparationModel, allowed_speed_of, separation_model

__all__ = ["SitePairs", "approach_state", "closing_state", "pfl_closing_speed", "pfl_speed_of", "refuse_damped_pfl",
           "site_pairs", "site_states"]

_TINY = 1e-9  # [m] below this a site is taken as inside the zone (no direction)


@dataclass(frozen=True)
class SitePairs:
    """Per site the body-region hazards of one exposure: budgets and masses, padded to R columns."""

    sites: tuple
    hazards: tuple          # (S, R) nested tuples of Hazard (None where padded)
    energy: np.ndarray      # (S, R) (1 - MARGIN) E* [J], +inf where padded
    inv_human_mass: np.ndarray  # (S, R) 1/M_h [1/kg]
    radius: np.ndarray      # (S,) impactor radius [m]


def refuse_damped_pfl(pairs: SitePairs) -> None:
    """Raise ``ValueError`` when a hazard of ``pairs`` has a damped tissue: the PFL term of speed and separation
    monitoring is built on the undamped energy budget ``E*``, which is not a conservative stand-in for a damped
    tissue (:mod:`vsensor.damped`)."""
    damped = [h for row in pairs.hazards for h in row if h is not None and h.damping > 0]
    if damped:
        h = damped[0]
        raise ValueError(f"site {h.site!r} on {h.label!r} has a damped tissue ({h.damping:g} s/m): speed and "
                         f"separation monitoring with power and force limiting uses the undamped energy budget, "
                         f"which does not bound a damped contact; use pfl=False (no contact with the person), or "
                         f"plan the contact with planner.retime and a damped SafetySpec")


def site_pairs(robot, spec: SafetySpec, body_region=None) -> SitePairs:
    """The hazards of ``spec`` per site, with ``body_region`` (a zone's) in place of the spec's if given."""
    if not isinstance(spec, SafetySpec):
        raise ValueError(f"spec must be a planner.SafetySpec, got {type(spec).__name__}")
    sp = spec if body_region is None else replace(spec, body_region=body_region)
    if sp.sites is None:  # separation is monitored at the robot's contact sites (points), not along link segments
        sp = replace(sp, sites=tuple(robot.sites))
    for name in sp.sites:
        if name in robots.segment_names(robot) and name not in robot.sites:
            raise ValueError(f"{name!r} is a link segment: speed and separation monitoring covers contact sites "
                             f"(points of the robot, {', '.join(map(repr, robot.sites)) or 'none'}); name those")
    hazards = resolve(sp, robot)
    sites = tuple(dict.fromkeys(h.site for h in hazards))
    per = [[h for h in hazards if h.site == s] for s in sites]
    R = max(len(p) for p in per)
    E = np.full((len(sites), R), np.inf)
    inv_mh = np.zeros((len(sites), R))
    for i, p in enumerate(per):
        for r, h in enumerate(p):
            E[i, r] = (1.0 - MARGIN) * h.energy_budget
            inv_mh[i, r] = 1.0 / h.human_mass
    radius = np.array([float(getattr(robot.site(s).impactor, "radius", 0.0)) for s in sites])
    return SitePairs(sites, tuple(tuple(p) for p in per), E, inv_mh, radius)


def pfl_speed_of(pairs: SitePairs, inv_mass):
    """v_PFL [m/s] from the robot's inverse effective mass ``inv_mass`` (..., S): min over regions."""
    # 2 E*/mu = 2 E* (1/m + 1/M_h), smallest over the regions a site may hit
    val = 2.0 * pairs.energy * (inv_mass[..., None] + pairs.inv_human_mass)
    return np.sqrt(np.min(np.where(np.isfinite(pairs.energy), val, np.inf), axis=-1))


def site_states(robot, q, dq, sites, states=None):
    """Positions (N,S,3), velocities J dq (N,S,3), J M^-1 J^T (N,S,3,3) and world link axes (N,S,3) of
    sites at configurations q (:func:`robots.site_jacobians`: one pinocchio pass per configuration)."""
    x, world_axis, J, Minv = robots.site_jacobians(robot, q, sites, states=states)
    vel = (J @ dq[:, None, :, None])[..., 0]
    A = (J @ Minv[:, None]) @ np.swapaxes(J, -1, -2)
    return x, vel, 0.5 * (A + np.swapaxes(A, -1, -2)), world_axis


def approach_state(pos, vel, A, axis, nearest, radius):
    """Separation and the two contact models' quantities for each site and the person's nearest point.

    ``nearest`` (..., 3) is the person's nearest point to each site ``pos`` (..., 3); ``axis`` (..., 3) the
    unit link axis (zeros for a sphere site). Returns, with ``n`` the unit vector from the site to the
    person:

    ``distance``
        ``|nearest - pos|`` minus the impactor ``radius``, >= 0 [m];
    ``centre``
        ``|nearest - pos|`` [m] (from the site's centre);
    ``across``
        ``|n - (n . a) a|``, the part of ``n`` across the link axis ``a`` (0 for a sphere site and inside);
    ``A``
        the given ``A`` itself;
    ``closing``
        ``n . v``, the rate at which the separation shrinks;
    ``inv_n``
        ``n^T A n``, the inverse effective mass along ``n`` [1/kg] (point model);
    ``normal``, ``inv_u``
        the speed ``u . v`` and inverse mass ``u^T A u`` along the planner's collision normal for a link,
        ``u`` = ``n`` projected across the link axis (as ``mode="fixed"``; ``u = n`` for a sphere site).
        Along the axis (no projection) the radial speed ``|P v|`` and an infinite mass (``inv_u = 0``).

    Inside a zone (``|nearest - pos| < _TINY``): closing speed ``|v|`` and the smallest inverse mass over
    all directions (``lambda_min(A)``), which bound both models (``normal`` is then -1: not used)."""
    diff = nearest - pos
    dist = np.sqrt(np.sum(diff * diff, axis=-1))
    inside = dist < _TINY
    n = diff / np.where(inside, 1.0, dist)[..., None]
    closing = np.sum(n * vel, axis=-1)
    An = (A @ n[..., None])[..., 0]
    inv_n = np.sum(n * An, axis=-1)
    na, av = np.sum(n * axis, axis=-1), np.sum(axis * vel, axis=-1)
    aAn, aAa = np.sum(axis * An, axis=-1), np.sum(axis * (A @ axis[..., None])[..., 0], axis=-1)
    has_axis = np.sum(axis * axis, axis=-1) > 0.5
    s2 = 1.0 - na * na
    ok = has_axis & (s2 > 1e-12) & ~inside
    along = has_axis & ~ok & ~inside
    safe = np.where(ok, s2, 1.0)
    radial = np.sqrt(np.maximum(np.sum(vel * vel, axis=-1) - av * av, 0.0))
    normal = np.where(ok, (closing - na * av) / np.sqrt(safe), np.where(along, radial, closing))
    inv_u = np.where(ok, (inv_n - 2.0 * na * aAn + na * na * aAa) / safe, np.where(along, 0.0, inv_n))
    if inside.any():
        closing = np.where(inside, np.linalg.norm(vel, axis=-1), closing)
        inv_n = inv_n.copy()
        inv_n[inside] = np.linalg.eigvalsh(A[inside])[..., 0]
        normal = np.where(inside, -1.0, normal)
    return {"distance": np.maximum(dist - radius, 0.0), "centre": dist, "closing": closing,
            "inv_n": np.maximum(inv_n, 0.0), "inv_u": np.maximum(inv_u, 0.0), "normal": normal,
            "across": np.where(has_axis & ~inside, np.sqrt(np.maximum(s2, 0.0)), 0.0), "A": A}


def pfl_closing_speed(pairs: SitePairs, ap: dict):
    """The PFL-safe speed as a closing speed (..., S): the smaller of the point model (``n . v`` at most
    v_PFL(m along n)) and the link model (``u . v`` at most v_PFL(m along u), i.e. ``n . v`` at most
    v_PFL(u) (n . v)/(u . v)). Pairs that do not close in keep the point model's value."""
    vp_n = pfl_speed_of(pairs, ap["inv_n"])
    vp_u = pfl_speed_of(pairs, ap["inv_u"])
    normal, closing = ap["normal"], ap["closing"]
    valid = (normal > 0) & (closing > 0)
    c_u = np.where(valid, vp_u * closing / np.where(valid, normal, 1.0), np.inf)
    return np.minimum(vp_n, c_u)


def closing_state(robot, q, dq, zone, spec: SafetySpec, separation: SeparationModel | None = None):
    """Per configuration and site: separation, closing speed, v_PFL and v_allow for one zone.

    Parameters
    ----------
    robot : robots.Robot
    q : array_like (N, dof)
        Configurations [rad].
    dq : array_like (N, dof)
        Joint velocities [rad/s] (or path tangents dq/ds: closing speed then per unit sdot).
    zone : PointZone, BoxZone or CapsuleZone
    spec : SafetySpec
        Sites, contact, limit set; body regions from the zone (or the spec when the zone has none).
    separation : SeparationModel, optional

    Returns
    -------
    dict of ndarray (N, S)
        ``distance`` [m], ``closing_speed`` [m/s or per unit sdot], ``pfl_speed`` (the PFL-safe contact
        speed as a closing speed) [m/s], ``allowed_speed`` [m/s], ``inverse_mass`` along the approach
        [1/kg], ``normal_speed`` and ``inverse_mass_normal`` along the link collision normal, and
        ``sites`` (tuple).
    """
    m = separation_model(separation)
    q = finite_array("q", q, (None, robot.nq))
    dq = finite_array("dq", dq, (None, robot.nq))
    pairs = site_pairs(robot, spec, zone.body_region)
    refuse_damped_pfl(pairs)
    pos, vel, A, axis = site_states(robot, q, dq, pairs.sites)
    ap = approach_state(pos, vel, A, axis, zone.nearest(pos), pairs.radius)
    vp = pfl_closing_speed(pairs, ap)
    return {"sites": pairs.sites, "distance": ap["distance"], "closing_speed": ap["closing"], "pfl_speed": vp,
            "allowed_speed": allowed_speed_of(m, ap["distance"], vp), "inverse_mass": ap["inv_n"],
            "normal_speed": ap["normal"], "inverse_mass_normal": ap["inv_u"]}
