"""Speed and separation monitoring between the checked instants: an upper bound of each site's closing-speed ratio
``c / v_allow`` at every instant of each interval between consecutive checked instants.

For a site, a zone and an interval ``[t_a, t_b]`` of length ``h``, from stated quantities:

* the site's speed and acceleration: ``|v(t)| <= V``, ``|v'(t)| <= A`` (:func:`robots.speed_bound`: the
  trajectory's exact joint velocity, acceleration and jerk bounds over the interval, the chain's link lengths, the
  velocities at both instants); the speed along the link's collision normal is at most ``V``;
* the separation: the distance ``r`` from the site's centre to the zone (a convex set: point, box, capsule) is
  1-Lipschitz in the site's position, which moves at most ``V |t - t_a|``, so ``r(t) >= r_lo = (r_a + r_b - h V) / 2``
  and the separation from its surface ``d(t) >= d_lo = max((d_a + d_b - h V) / 2, 0)``;
* the closing speed ``c = n . v``, ``n = (x - pi(x)) / r`` the unit vector from the zone's nearest point ``pi(x)``
  (inside the zone ``c = |v|``): ``x - pi(x)`` is 1-Lipschitz in ``x`` (``pi`` is the projection on a convex set) and
  the normalisation of vectors of length at least ``r_lo`` is ``2 / r_lo``-Lipschitz, so ``|n'| <= 2 V / r_lo`` and
  ``|c'| <= 2 V^2 / r_lo + A``: ``c(t) <= C = min(V, (c_a + c_b + h |c'|) / 2)`` (``V`` where ``r_lo`` is not
  positive);
* the link's collision normal ``u = w / |w|``, ``w = n - (n . a) a`` the part of ``n`` across the link's axis ``a``
  (which turns at ``|a'| <= Omega``, the sum of the chain's joint speed bounds): ``|w'| <= |n'| + 2 Omega``, so
  ``|w| >= s_lo = (s_a + s_b - h (|n'| + 2 Omega)) / 2`` and, where ``s_lo > 0``, ``|u'| <= 2 (|n'| + 2 Omega) /
  s_lo``; the speed along it ``u . v <= N = min(V, (N_a + N_b + h (|u'| V + A)) / 2)`` (``V`` where ``s_lo`` is not
  positive);
* the PFL-safe speed (combined SSM and PFL): the point model's ``v_PFL,n = min_r sqrt(2 E_r (n^T A n + 1/M_h,r))``
  (``A = J M^-1 J^T`` of the site) is at least ``vn = min_r sqrt(2 E_r i_r)``, ``i_r`` a lower bound of the inverse
  reduced mass along ``n(t)`` over the interval (:func:`inverse_mass_floor`: its value along ``n_a`` at the start less
  what turning by ``|n'| h`` can take, over the growth of the reduced mass in every direction,
  :func:`robots.bounds.mass_growth`; ``lambda_min(A) + 1/M_h`` where the direction is unknown, e.g. inside the zone);
  the link model's ``v_PFL,u`` at least ``vu``, the same along ``u`` with ``|u'|`` (where ``s_lo > 0``; else
  ``min_r sqrt(2 E_r / M_h,r)``: along the axis its robot mass is infinite), and as a closing speed ``v_PFL,u c /
  (u . v) >= vu c / N``; so ``v_PFL >= min(vn, k c)``, ``k = vu / N``;
* ``v_allow(d, v_PFL)`` is non-decreasing in both (:func:`planner.ssm.separation.allowed_speed`; with measured
  stopping data too: the tables are inverted exactly, and a larger ``v_PFL`` or gap never closes more).

Hence at every instant ``c / v_allow(d, v_PFL) <= sup over 0 <= c <= C of c / v_allow(d_lo, min(vn, k c))``, bounded
on :data:`CELLS` cells ``[c_i, c_i+1]`` of ``[0, C]`` by ``c_i+1 / v_allow(d_lo, min(vn, k c_i))`` and, since
``v_allow >= v_PFL``, by ``max(c_i+1 / vn, 1 / k)``; a site
without an axis (a sphere) has ``u = n`` and the bound ``C / v_allow(d_lo, vn)``; without PFL (stop before contact)
``v_PFL = 0``. The peak force and pressure at contact are judged at the checked instants; between them a closing speed within
``v_allow`` keeps the contact speed within ``v_PFL`` by the construction of ``v_allow``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import robots

from .separation import SeparationModel, allowed_speed_of

__all__ = ["CELLS", "closing_bound", "closing_ratio_bound", "inverse_mass_floor", "normal_bound", "site_mass_growth"]

#: Cells of the closing speed ``[0, C]`` on which the link model's bound is taken (module docstring): this many equal
#: ones, the last of them again in as many (where the ratio is largest as a rule).
CELLS = 32
_NODES = np.unique(np.r_[np.linspace(0.0, 1.0, CELLS + 1), np.linspace(1.0 - 1.0 / CELLS, 1.0, CELLS + 1)])


def site_mass_growth(robot, states, Minv, M, dq, wa, wb, motion, h, shared, sites, human_masses):
    """Per site and body part mass, ``g`` (m,): the reduced mass in every direction at every instant of each of m
    intervals is at most ``g`` times its value in that direction at the interval's start
    (:func:`robots.bounds.mass_growth` on the site's point with every world direction admissible; ``inf`` where the
    stated quantities give none): {(site, M_h): (m,)}.

    The configuration's work is the caller's, done once for every site: ``states`` (:class:`robots.JointStates`),
    ``Minv``, ``M`` (k, nv, nv) and ``dq`` (k, nv) at k samples; ``wa``, ``wb`` (m,) the intervals' ends among them;
    ``motion``, ``h`` and ``shared`` (:func:`robots.bounds.shared_terms`) of the m intervals."""
    out = {}
    for site in sites:
        sphere = replace(robots.target(robot, site), basis=np.eye(3), world=True)
        ts = robots.target_states(robot, states, sphere)
        a = robots.TargetStates(sphere, ts.G0[wa], ts.G1[wa], ts.J0[wa], ts.J1[wa], ts.rotation[wa])
        b = robots.TargetStates(sphere, ts.G0[wb], ts.G1[wb], ts.J0[wb], ts.J1[wb], ts.rotation[wb])
        for m_h in human_masses:
            out[(site, m_h)] = robots.bounds.mass_growth(robot, a, b, Minv[wa], Minv[wb], M[wb], dq[wa], dq[wb],
                                                         motion, h, m_h, shared=shared)
    return out


def inverse_mass_floor(inv_a, lam_max, lam_min, c, turn, h, growth):
    """A lower bound [1/kg] (m,) of the inverse reduced mass ``1/m + c`` along a unit direction that starts an interval
    at ``e_a`` (``inv_a = e_a^T A e_a``, ``A = J M^-1 J^T`` of the site there, ``lam_max``, ``lam_min`` its extreme
    eigenvalues) and turns at most ``turn`` [rad/s] (``inf``: any direction) over the interval's length ``h`` [s]:
    ``|e^T (A + c I) e - e_a^T (A + c I) e_a| <= 2 (lam_max + c) |e - e_a|`` at the start, and the growth ``g`` of the
    reduced mass along every direction (:func:`site_mass_growth`) over the interval; ``c = 1 / M_h`` (the floor at
    an infinite robot mass)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        start = np.where(np.isfinite(turn), np.maximum(inv_a + c - 2.0 * (lam_max + c) * turn * h, lam_min + c),
                         lam_min + c)
        return np.maximum(np.where(np.isfinite(growth) & (growth > 0), start / growth, c), c)


def normal_bound(speed, accel, omega, n_a, n_b, s_a, s_b, c_a, c_b, r_a, r_b, h):
    """``N``, ``s_lo`` and ``|u'|`` of the module docstring (m,) each: the bound of the speed along the link's collision
    normal over each interval, of ``|w|`` and of the normal's turning rate [rad/s] (``inf`` where ``s_lo`` is not
    positive), from the site's speed and acceleration bounds, the link's turning rate bound
    ``omega`` [rad/s], the normal speeds ``n_a``, ``n_b``, the parts ``s_a``, ``s_b`` of ``n`` across the axis, the
    closing speeds and the centre's distances at the two instants, and the lengths ``h`` [s]."""
    r_lo = 0.5 * (r_a + r_b - h * speed)
    with np.errstate(divide="ignore", invalid="ignore"):
        dn = np.where(r_lo > 0, 2.0 * speed / np.where(r_lo > 0, r_lo, 1.0), np.inf)
        s_lo = 0.5 * (s_a + s_b - h * (dn + 2.0 * omega))
        du = np.where(s_lo > 0, 2.0 * (dn + 2.0 * omega) / np.where(s_lo > 0, s_lo, 1.0), np.inf)
        lip = 0.5 * (n_a + n_b + h * (du * speed + accel))
    bound = np.minimum(speed, np.where(np.isfinite(lip), lip, np.inf))
    return np.maximum(bound, 0.0), np.where(np.isfinite(s_lo), s_lo, -np.inf), du


def closing_bound(speed, accel, c_a, c_b, r_a, r_b, h):
    """``C`` and ``|n'|`` of the module docstring (m,) each: the closing speed's bound [m/s] over each interval and the
    bound of the turning rate [rad/s] of the direction to the zone (``inf`` where ``r_lo`` is not positive), from the
    site's speed and acceleration bounds ``speed``, ``accel``, the closing speeds ``c_a``, ``c_b`` and the distances
    ``r_a``, ``r_b`` [m] of its centre from the zone at the two instants, and the lengths ``h`` [s]."""
    r_lo = 0.5 * (r_a + r_b - h * speed)
    with np.errstate(divide="ignore", invalid="ignore"):
        turn = np.where(r_lo > 0, 2.0 * speed / np.where(r_lo > 0, r_lo, 1.0), np.inf)
        lip = 0.5 * (c_a + c_b + h * (turn * speed + accel))
    return np.maximum(np.minimum(speed, np.where(np.isfinite(lip), lip, np.inf)), 0.0), turn


def closing_ratio_bound(model: SeparationModel, speed, closing, normal, d_a, d_b, h, vn, vu, has_axis):
    """The bound of the module docstring: ``sup c / v_allow`` over each interval (m,).

    Parameters
    ----------
    model : SeparationModel
    speed : ndarray (m,)
        ``V`` [m/s], the site's speed bound over each interval.
    closing : ndarray (m,)
        ``C`` [m/s], the closing speed's (:func:`closing_bound`).
    normal : ndarray (m,)
        ``N`` [m/s], the speed's along the link's collision normal (:func:`normal_bound`; unused without an axis).
    d_a, d_b : ndarray (m,)
        Separation [m] of the site's surface at its two instants.
    h : ndarray (m,)
        Interval lengths [s].
    vn, vu : ndarray (m,)
        Lower bounds [m/s] of the point and the link model's PFL-safe speed (0 without PFL).
    has_axis : bool
        The site has a link axis (the link model applies).

    Returns
    -------
    ndarray (m,)
        The bound (0 where the site does not move; ``inf`` where ``v_allow`` may be 0 while it moves).
    """
    d_lo = np.maximum(0.5 * (d_a + d_b - h * speed), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        if not has_axis:
            va = allowed_speed_of(model, d_lo, vn)
            r = np.where(closing > 0, closing / va, 0.0)
        else:
            c = closing[:, None] * _NODES[None, :]
            k = np.where(normal > 0, vu / np.where(normal > 0, normal, 1.0), np.inf)
            vp = np.minimum(vn[:, None], k[:, None] * c[:, :-1])
            va = allowed_speed_of(model, d_lo[:, None], vp)
            # and v_allow >= v_PFL >= min(vn, k c): on the cell c / v_allow <= max(c_i+1 / vn, 1 / k)
            floor = np.maximum(c[:, 1:] / vn[:, None], (normal / vu)[:, None])
            r = np.max(np.where(c[:, 1:] > 0, np.minimum(c[:, 1:] / va, floor), 0.0), axis=1)
    return np.where(np.isnan(r), np.inf, r)
