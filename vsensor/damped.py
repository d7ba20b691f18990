"""Hunt-Crossley damped collision, solved exactly in the phase plane: the peak, and the largest safe speed.

The collision model of :mod:`vsensor.collision` with damping ``d`` [s/m] on every line element,

    mu delta'' = -F(delta) (1 + d delta'),      delta(0) = 0,  delta'(0) = v0,

has a first integral (Hunt and Crossley's model; the same step as in Marhefka and Orin, IEEE Trans. SMC-A
29(6), 1999, for the Hunt-Crossley compliant contact). With ``v = delta'`` and ``mu v dv/d delta = -F (1 + d v)``,

    mu [G(v0) - G(v(delta))] = W(delta),     G(v) = int_0^v s / (1 + d s) ds = (d v - ln(1 + d v)) / d^2,

``W`` the stored elastic energy :meth:`vsensor.ContactTable.energy_at` (``G(v) = v^2 / 2`` without damping: the
energy balance of the undamped model). So the penetration peaks where ``W(delta_max) = mu G(v0)``, and the speed
at every penetration of the approach is known, ``v(delta) = G^-1(G(v0) - W(delta) / mu)``, decreasing in
``delta``.

**Peak force and pressure.** The contact force ``F(delta) (1 + d v)`` reaches its largest value while the
penetration grows: on the way back ``v < 0``, so ``F (1 + d v) < F(delta) <= F(delta_max)``. Hence

    F_peak = max over 0 <= delta <= delta_max of F(delta) (1 + d v(delta)),

and the peak pressure the same with ``lambda P(delta / h)``. ``F`` and ``P`` grow with ``delta`` and ``v``
falls, so on every cell ``[delta_k, delta_k+1]`` of a penetration grid the value lies between
``F(delta_k) (1 + d v(delta_k))`` and ``F(delta_k+1) (1 + d v(delta_k))``: the grid brackets the peak, and the
largest grid value is what :func:`damped_peak` returns (attained by the exact solution, so never above the
exact peak, and close to it: the peak is a smooth maximum).

**Monotone in mass and speed.** ``v(delta)`` grows with ``v0`` (``G`` is increasing) and with ``mu`` (the
subtracted ``W / mu`` shrinks), and so does ``delta_max``: the peak force and pressure are non-decreasing in
``mu`` and in ``v0``. (Not in ``d``: more damping dissipates more but adds the ``d v`` term to the force.)

**Largest safe speed.** With ``u(delta) = (min(F_lim / F, P_lim / (lambda P)) - 1) / d`` the largest approach
speed the limits allow at ``delta`` (decreasing; zero at ``delta_lim``, where the force, the pressure or the law's
range binds, as in :func:`vsensor.energy_budget`), the collision keeps both limits exactly when
``v(delta) <= u(delta)`` for all ``delta <= delta_lim``, that is

    G(v0) <= g*(mu) = min over 0 <= delta <= delta_lim of [G(u(delta)) + W(delta) / mu].

On a cell the bracket is ``G(u(delta_k+1)) + W(delta_k) / mu`` from below: ``g*`` is bounded from below by the
lower envelope of straight lines in ``1 / mu``, computed once per contact and limit pair, and evaluated for any
number of masses at the cost of a sorted search (:class:`DampedLimit`). ``v_max(mu) = G^-1(g*)`` is the exact
largest safe speed up to that bracket, which it never exceeds; it is non-increasing in ``mu``. Without damping
``g* = W(delta_lim) / mu = E* / mu`` exactly (:func:`vsensor.max_safe_speed`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from . import _checks
from .contact import Contact
from .tissue import strain_at_pressure

__all__ = ["DampedLimit", "damped_limit", "damped_peak", "dissipation", "speed_at_dissipation"]

#: Cells of the penetration grid of :func:`damped_limit` on ``[0, delta_lim]`` (three quarters uniform, one
#: quarter graded geometrically towards ``delta_lim`` over its last tenth).
LIMIT_CELLS = 40000
#: Nodes of the first grid of :func:`damped_peak` and of each refined cell (each that many uniform in penetration,
#: as many uniform in speed, where the speed falls fastest near the peak, and half as many graded towards the
#: cell's start), and how many cells are refined (those whose upper end is largest).
PEAK_CELLS, PEAK_REFINE, PEAK_REFINED = 64, 256, 3
_BLOCK = 2048  # queries evaluated together by damped_peak (bounds its work arrays at ~20 MB)



def dissipation(speed, damping: float) -> np.ndarray:
    """``G(v) = int_0^v s / (1 + d s) ds = (d v - ln(1 + d v)) / d^2`` [m^2/s^2], ``v^2 / 2`` for ``d = 0``.

    Parameters
    ----------
    speed : array_like
        Speed ``v`` [m/s], >= 0.
    damping : float
        Hunt-Crossley factor ``d`` [s/m], >= 0.

    Returns
    -------
    ndarray
        Same shape as ``speed``. A series is used where ``d v < 0.01`` (no cancellation).
    """
    v = np.asarray(speed, dtype=float)
    d = float(damping)
    if d == 0.0:
        return 0.5 * v * v
    y = d * v
    out = np.empty(y.shape)
    small = y < 1e-2
    # y - ln(1 + y) = y^2 (1/2 - y (1/3 - y (1/4 - ...))): ten terms are exact to 1e-17 relative for y < 0.01
    ys = y[small]
    acc = np.full(ys.shape, 1.0 / 11)
    for k in range(10, 1, -1):
        acc = 1.0 / k - ys * acc
    out[small] = v[small] ** 2 * acc  # = y^2 acc / d^2, without d^2 (it underflows for d below ~1e-154 s/m)
    yl = y[~small]
    out[~small] = (yl - np.log1p(yl)) / (d * d)
    return out


def speed_at_dissipation(g, damping: float) -> np.ndarray:
    """The inverse of :func:`dissipation`: the speed ``v >= 0`` [m/s] with ``G(v) = g`` [m^2/s^2] (array).

    Newton's method from ``sqrt(2 g)`` (a lower bound, since ``G(v) <= v^2 / 2``); ``G`` is increasing and
    convex, so after the first step the iterates fall monotonically to the root, to machine precision.
    """
    g = np.maximum(np.asarray(g, dtype=float), 0.0)
    shape = g.shape
    g = g.ravel()  # flat (a scalar and a 2-d array too): each element converges on its own
    d = float(damping)
    v = np.sqrt(2.0 * g)
    if d == 0.0:
        return v.reshape(shape)
    live = g > 0
    for it in range(100):
        if not live.any():
            break
        vl = v[live]
        step = (dissipation(vl, d) - g[live]) * (1.0 + d * vl) / vl
        new = np.maximum(vl - step, 0.5 * vl)  # the first step may go far beyond; never below half
        if it > 0:  # the iterates now fall to the root: a rise is rounding (a 2-cycle), so stop at the lower one
            new = np.minimum(new, vl)
        done = np.abs(new - vl) <= 4e-16 * new
        v[live] = new
        idx = np.nonzero(live)[0]
        live[idx[done]] = False
    return v.reshape(shape)


def _lower_envelope(a, b):
    """Lower envelope ``min_k (a_k + b_k w)`` of straight lines (the convex-hull trick): the lines that are
    lowest somewhere, ordered by falling slope, and the ``w`` at which each hands over to the next (increasing).
    Lines with an infinite intercept are never lowest and are left out."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a)
    a, b = a[ok], b[ok]
    order = np.lexsort((a, -b))  # slope falling (the lowest line at w -> -inf first), then intercept rising
    ka, kb = [], []
    for k in order:
        ak, bk = float(a[k]), float(b[k])
        if kb and bk == kb[-1]:
            continue  # same slope, higher (or equal) intercept: never lower
        while len(ka) >= 2 and (ak - ka[-2]) * (kb[-2] - kb[-1]) <= (ka[-1] - ka[-2]) * (kb[-2] - bk):
            ka.pop(), kb.pop()  # the new line takes over from ka[-2] before ka[-1] would
        ka.append(ak), kb.append(bk)
    ka, kb = np.array(ka), np.array(kb)
    return ka, kb, (ka[1:] - ka[:-1]) / (kb[:-1] - kb[1:])


def _envelope_at(envelope, w):
    ka, kb, breaks = envelope
    j = np.searchsorted(breaks, w, side="right")
    return ka[j] + kb[j] * w


@dataclass(frozen=True, eq=False)
class DampedLimit:
    """The largest safe normal speed of a damped contact under a force and a pressure limit, for any mass.

    Built by :func:`damped_limit`. See the module docstring for the bound it evaluates.

    Attributes
    ----------
    contact : Contact
    force_limit, pressure_limit : float
        [N], [Pa].
    damping : float
        Hunt-Crossley factor ``d`` [s/m].
    limit_penetration : float
        ``delta_lim`` [m]: where the force, the pressure or the tissue law's range binds at rest.
    binding : str
        ``"force"``, ``"pressure"`` or ``"range"`` (as :func:`vsensor.energy_budget`).
    cells : int
        Cells of the penetration grid on ``[0, delta_lim]``.
    """

    contact: Contact
    force_limit: float
    pressure_limit: float
    damping: float
    limit_penetration: float
    binding: str
    cells: int
    _lower: tuple
    _upper: tuple

    def dissipation_budget(self, reduced_mass):
        """``g*(mu)`` [m^2/s^2] from below (conservative), array over ``reduced_mass`` [kg] (> 0, inf allowed)."""
        mu = _checks.positive("reduced_mass", reduced_mass, allow_inf=True)
        return _envelope_at(self._lower, 1.0 / mu)

    def max_speed(self, reduced_mass):
        """Largest normal speed [m/s] whose damped collision keeps both limits: never above the exact value
        (the lower end of the grid's bracket). Array over ``reduced_mass`` [kg]; 0 for an infinite mass."""
        return speed_at_dissipation(self.dissipation_budget(reduced_mass), self.damping)

    def max_speed_bracket(self, reduced_mass):
        """``(lower, upper)`` [m/s] around the exact largest safe speed: :meth:`max_speed` and the grid nodes'
        value, between which the exact value lies."""
        mu = _checks.positive("reduced_mass", reduced_mass, allow_inf=True)
        w = 1.0 / mu
        return (speed_at_dissipation(_envelope_at(self._lower, w), self.damping),
                speed_at_dissipation(_envelope_at(self._upper, w), self.damping))

    def speed_ratio_bound(self, energy, speed, max_reduced_mass=math.inf):
        """Upper bound of ``v / v_max(mu)`` over every collision whose transferable energy ``1/2 mu v^2`` is at most
        ``energy``, whose normal speed ``v`` is at most ``speed`` and whose reduced mass is at most
        ``max_reduced_mass``.

        For a family of collisions known by bounds only (e.g. every point and direction of a link between two
        instants): the damped verdict ``v <= v_max(mu)`` then holds for all of them where the result is at most 1.

        **Derivation.** ``v <= min(V, sqrt(2 E / mu))``, ``mu <= mu_hi`` and ``v_max`` is non-increasing in ``mu``
        (module docstring). On nodes ``mu_0 < ... < mu_m`` (:data:`RATIO_NODES_PER_DECADE` per decade over
        :data:`RATIO_MASS_RANGE`), with ``mu_c = 2 E / V^2`` and ``mu_J`` the first node above ``min(mu_c, mu_hi)`` (or
        the last): for ``mu <= min(mu_c, mu_hi)`` (and below ``mu_0``) the ratio is at most ``V / v_max(mu_J)``; on a
        cell ``[mu_j, mu_j+1]`` above ``mu_c`` that reaches below ``mu_hi``, at most ``sqrt(2 E / mu_j) / v_max(mu_j+1)``;
        beyond the last node (where ``mu_hi`` is) ``v^2 / v_max^2 <= 2 E / (mu v_max^2) <= E / (mu G(v_max)) =
        E / (mu g*(mu)) <= E / (mu_m g*(mu_m))``, since ``G(v) <= v^2 / 2`` and ``mu g*(mu)``, the lower envelope of the
        lines ``mu G(u_k) + W_k`` with ``G(u_k) >= 0``, is non-decreasing. So

            ratio <= max(V / v_max(mu_J), sqrt(2 E) max over those cells of c_j),   c_j = 1 / (sqrt(mu_j) v_max(mu_j+1)),

        with ``c = 1 / sqrt(2 mu_m g*(mu_m))`` for the tail; the cells' maxima come from a sparse table built once per
        limit. A cell loses at most a factor ``sqrt(mu_j+1 / mu_j) v_max(mu_j) / v_max(mu_j+1)`` (about 1e-3).

        Parameters
        ----------
        energy, speed : array_like
            ``E`` [J] and ``V`` [m/s], >= 0 (``inf`` allowed: then the result is ``inf``).
        max_reduced_mass : array_like
            ``mu_hi`` [kg], > 0: e.g. ``M_h`` for a free body part (the reduced mass is below it), ``inf`` for a clamped
            one, or a bound of the robot's effective mass. Broadcast with ``energy`` and ``speed``.

        Returns
        -------
        ndarray
            The bound (0 where ``E`` or ``V`` is 0).
        """
        e, v, cap = np.broadcast_arrays(np.asarray(energy, float), np.asarray(speed, float),
                                        np.asarray(max_reduced_mass, float))
        if np.any(np.isnan(e) | (e < 0)) or np.any(np.isnan(v) | (v < 0)):
            raise ValueError("energy and speed must be numbers >= 0 (inf allowed)")
        if np.any(~(cap > 0)):
            raise ValueError(f"max_reduced_mass must be > 0 [kg], got {np.min(cap)!r}")
        mu, v_max, levels, tail = _ratio_table(self)
        out = np.zeros(e.shape)
        live = (e > 0) & (v > 0)
        if not live.any():
            return out
        el, vl, hi = e[live], v[live], cap[live]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            mu_c = np.where(np.isfinite(vl), 2.0 * el / (vl * vl), 0.0)
            j = np.clip(np.searchsorted(mu, np.minimum(mu_c, hi), side="right"), 0, mu.size - 1)
            first = np.where(v_max[j] > 0, vl / v_max[j], np.inf)
            # the cells j .. top that start below mu_hi (cell k: [mu_k, mu_k+1]), and the tail where mu_hi is beyond
            top = np.minimum(np.searchsorted(mu, hi, side="left") - 1, mu.size - 2)
            cells = _range_max(levels, j, top)
            cells = np.where(hi > mu[-1], np.maximum(cells, tail), cells)
            r = np.maximum(first, np.sqrt(2.0 * el) * cells)
        out[live] = np.where(np.isnan(r), np.inf, r)
        return out

    @cached_property
    def error_bound(self) -> float:
        """Largest relative width ``1 - lower / upper`` of :meth:`max_speed_bracket` over reduced masses from
        1 g to 1000 t (the bracket narrows as the grid refines): how far below the exact value
        :meth:`max_speed` can be."""
        mu = np.geomspace(1e-3, 1e6, 4001)
        lo, hi = self.max_speed_bracket(mu)
        return float(np.max(1.0 - lo / hi))


#: Nodes per decade of reduced mass of :meth:`DampedLimit.speed_ratio_bound`'s table, and the masses [kg] it spans
#: (beyond the upper end a closed-form tail; below the lower end the largest safe speed there).
RATIO_NODES_PER_DECADE = 2000
RATIO_MASS_RANGE = (1e-6, 1e8)


@lru_cache(maxsize=256)
def _ratio_table(limit: DampedLimit):
    """Nodes ``mu_j`` [kg] over :data:`RATIO_MASS_RANGE`, ``v_max(mu_j)`` [m/s], the sparse table of the cells' ``c_j``
    (level ``k``: the maxima over ``2^k`` consecutive cells) and the tail's ``c`` of :meth:`DampedLimit.speed_ratio_bound`."""
    lo, hi = RATIO_MASS_RANGE
    mu = np.geomspace(lo, hi, int(round(math.log10(hi / lo) * RATIO_NODES_PER_DECADE)) + 1)
    v_max = limit.max_speed(mu)
    with np.errstate(divide="ignore"):
        cell = 1.0 / (np.sqrt(mu[:-1]) * v_max[1:])
        tail = float(1.0 / np.sqrt(2.0 * mu[-1] * limit.dissipation_budget(mu[-1])))
    levels = [cell]
    while 2 ** len(levels) <= cell.size:
        prev, w = levels[-1], 2 ** (len(levels) - 1)
        levels.append(np.maximum(prev[:-w], prev[w:]))
    return mu, v_max, tuple(levels), tail


def _range_max(levels, first, last):
    """Per element the largest cell value from index ``first`` to ``last`` (inclusive; 0 where ``last < first``), from
    a sparse table ``levels``."""
    first, last = np.asarray(first), np.asarray(last)
    empty = last < first
    f = np.where(empty, 0, first)
    n = np.where(empty, 1, last - first + 1)
    k = np.floor(np.log2(n)).astype(int)
    out = np.zeros(f.shape)
    for lev in np.unique(k):
        sel = k == lev
        tab = levels[lev]
        out[sel] = np.maximum(tab[f[sel]], tab[(f + n - 2 ** lev)[sel]])
    return np.where(empty, 0.0, out)


def _limit_speed(contact, delta, force_limit, pressure_limit, damping):
    """``u(delta)`` [m/s] (array): the largest approach speed at ``delta`` keeping both limits; inf at 0."""
    tab = contact.table
    force = tab.force_at(delta)
    pressure = contact.shape_factor * contact.tissue.law.pressure(delta / contact.thickness)
    with np.errstate(divide="ignore"):
        ratio = np.minimum(force_limit / force, pressure_limit / pressure)
    return np.maximum(ratio - 1.0, 0.0) / damping


def damped_limit(contact: Contact, force_limit: float, pressure_limit: float, damping: float | None = None, *,
                 cells: int = LIMIT_CELLS) -> DampedLimit:
    """The largest safe speed of ``contact`` as a function of the reduced mass (:class:`DampedLimit`).

    Parameters
    ----------
    contact : Contact
    force_limit, pressure_limit : float
        Permissible peak force [N] and pressure [Pa], > 0.
    damping : float, optional
        Hunt-Crossley factor ``d`` [s/m], >= 0; default the contact tissue's ``damping``.
    cells : int
        Cells of the penetration grid (the bracket's width falls as ``1 / cells``).

    Returns
    -------
    DampedLimit
    """
    f_lim = _checks.positive_scalar("force_limit", force_limit)
    p_lim = _checks.positive_scalar("pressure_limit", pressure_limit)
    d = _checks.nonnegative_scalar("damping", contact.tissue.damping if damping is None else damping, "s/m")
    if not isinstance(cells, (int, np.integer)) or cells < 2:
        raise ValueError(f"cells must be an integer >= 2, got {cells!r}")
    tab = contact.table
    d_f = float(tab.penetration_at_force(f_lim))
    d_p = contact.thickness * float(strain_at_pressure(contact.tissue.law, p_lim / contact.shape_factor))
    top = tab.max_penetration
    d_lim = min(d_f, d_p, top)
    binding = "force" if d_f <= min(d_p, top) else ("pressure" if d_p <= top else "range")
    w_lim = float(tab.energy_at(d_lim))
    if d == 0.0:  # g* = E* / mu exactly
        line = (np.array([0.0]), np.array([w_lim]), np.array([]))
        return DampedLimit(contact, f_lim, p_lim, d, d_lim, binding, int(cells), line, line)
    # uniform, and as many again graded towards delta_lim, where the minimum lies for heavy collisions
    n_uniform = int(cells) - int(cells) // 4
    delta = np.unique(np.r_[np.linspace(0.0, d_lim, n_uniform + 1),
                            d_lim * (1.0 - np.geomspace(0.1, 1e-9, int(cells) // 4 + 1))])
    delta[-1] = d_lim
    u = _limit_speed(contact, delta, f_lim, p_lim, d)
    u[-1] = 0.0  # delta_lim: the binding limit is reached at rest
    with np.errstate(invalid="ignore", over="ignore"):
        g_u = np.where(np.isfinite(u), dissipation(np.where(np.isfinite(u), u, 0.0), d), np.inf)
    w = tab.energy_at(delta)
    w[-1] = w_lim
    lower = _lower_envelope(g_u[1:], w[:-1])  # cell k: G(u(delta_k+1)) + W(delta_k) / mu
    upper = _lower_envelope(g_u[1:], w[1:])  # node k+1: its own value
    return DampedLimit(contact, f_lim, p_lim, d, d_lim, binding, int(cells), lower, upper)


def _nodes(contact, mu, g0, d, delta_lo, delta_hi, v_lo, v_hi, count):
    """Grid nodes of the approach on ``[delta_lo, delta_hi]`` (rows (n, 1)): ``count`` uniform in penetration,
    ``count`` uniform in speed (``v_hi`` at ``delta_lo`` down to ``v_lo`` at ``delta_hi``), and ``count // 2``
    geometric towards ``delta_lo``; sorted by penetration. Returns ``delta``, ``v`` (n, m)."""
    tab = contact.table
    t = np.linspace(0.0, 1.0, count + 1)[None, :]
    geo = np.geomspace(1e-6, 1.0, count // 2 + 1)[None, :]
    dd = np.concatenate([delta_lo + (delta_hi - delta_lo) * t, delta_lo + (delta_hi - delta_lo) * geo], axis=1)
    vd = speed_at_dissipation(g0 - tab.energy_at(dd) / mu, d)
    vv = v_hi + (v_lo - v_hi) * t
    dv = np.clip(tab.penetration_at(mu * np.maximum(g0 - dissipation(vv, d), 0.0)), delta_lo, delta_hi)
    delta, v = np.concatenate([dd, dv], axis=1), np.concatenate([vd, vv], axis=1)
    order = np.argsort(delta, axis=1, kind="stable")
    delta, v = np.take_along_axis(delta, order, 1), np.take_along_axis(v, order, 1)
    v = np.minimum.accumulate(np.clip(v, v_lo, v_hi), axis=1)  # non-increasing along the approach, as exact
    return delta, v


def _bracket(contact, delta, v, d):
    """Largest node values of force and pressure, each cell's upper end, and the nodes with the largest values,
    on sorted nodes (n, m)."""
    force = contact.table.force_at(delta)
    pressure = contact.shape_factor * contact.tissue.law.pressure(delta / contact.thickness)
    scale = 1.0 + d * v
    f_nodes, p_nodes = force * scale, pressure * scale
    return (np.max(f_nodes, axis=1), np.max(p_nodes, axis=1),
            force[:, 1:] * scale[:, :-1], pressure[:, 1:] * scale[:, :-1],
            np.argmax(f_nodes, axis=1), np.argmax(p_nodes, axis=1))


def damped_peak(contact: Contact, reduced_mass, speed, damping: float | None = None):
    """Peak force and pressure of damped collisions, from the phase-plane solution (module docstring).

    The peak is the largest value on a grid of the approach (uniform in penetration and in speed), refined in
    the cells where it may lie (the two around the largest node, and those whose upper end,
    ``F(delta_k+1) (1 + d v(delta_k))``, is largest). A grid
    value is attained by the exact solution, so the result is never above the exact peak; its distance below
    it falls with the square of the cell size (the peak is a smooth maximum). For a pass/fail verdict with a
    bound that is never above the exact one, use :func:`damped_limit`.

    Parameters
    ----------
    contact : Contact
    reduced_mass : array_like
        ``mu`` [kg], > 0 (finite).
    speed : array_like
        Normal speed at first contact ``v0`` [m/s], >= 0; broadcast with ``reduced_mass``.
    damping : float, optional
        Hunt-Crossley factor ``d`` [s/m]; default the contact tissue's.

    Returns
    -------
    force, pressure : ndarray
        Peak force [N] and pressure [Pa]; ``inf`` out of the law's range.
    penetration : ndarray
        ``delta_max`` [m]; ``inf`` out of range.
    out_of_range : ndarray of bool
        The collision would strain the tissue beyond the law's ``max_strain``.
    """
    d = _checks.nonnegative_scalar("damping", contact.tissue.damping if damping is None else damping, "s/m")
    mu = _checks.positive("reduced_mass", reduced_mass)
    v0 = _checks.nonnegative("speed", speed)
    mu, v0 = np.broadcast_arrays(mu, v0)
    shape = mu.shape
    mu, v0 = mu.ravel().astype(float), v0.ravel().astype(float)
    tab = contact.table
    g0 = dissipation(v0, d)
    delta_max = tab.penetration_at(mu * g0)
    out = ~np.isfinite(delta_max)
    force, pressure = np.zeros(mu.size), np.zeros(mu.size)
    live = np.nonzero(~out & (v0 > 0))[0]
    for start in range(0, live.size, _BLOCK):
        idx = live[start:start + _BLOCK]
        m, g, top, v_top = mu[idx, None], g0[idx, None], delta_max[idx, None], v0[idx, None]
        delta, v = _nodes(contact, m, g, d, 0.0 * top, top, 0.0 * top, v_top, PEAK_CELLS)
        f_max, p_max, cell_f, cell_p, best_f, best_p = _bracket(contact, delta, v, d)
        rows = np.arange(idx.size)
        last = delta.shape[1] - 1
        spans = []
        for cell, best in ((cell_f, best_f), (cell_p, best_p)):
            # the two cells around the largest node (where a smooth maximum lies: many cells' upper ends may be
            # above it, so the largest upper ends alone can miss it), and the cells with the largest upper ends
            spans.append((np.maximum(best - 1, 0), np.minimum(best + 1, last)))
            spans.extend((k, k + 1) for k in np.argsort(-cell, axis=1)[:, :PEAK_REFINED].T)
        for k, k1 in spans:
            a, b = delta[rows, k][:, None], delta[rows, k1][:, None]
            va, vb = v[rows, k][:, None], v[rows, k1][:, None]
            f_sub, p_sub = _bracket(contact, *_nodes(contact, m, g, d, a, b, vb, va, PEAK_REFINE), d)[:2]
            f_max, p_max = np.maximum(f_max, f_sub), np.maximum(p_max, p_sub)
        force[idx], pressure[idx] = f_max, p_max
    force[out], pressure[out] = np.inf, np.inf
    pen = np.where(out, np.inf, np.where(v0 > 0, delta_max, 0.0))
    return force.reshape(shape), pressure.reshape(shape), pen.reshape(shape), out.reshape(shape)
