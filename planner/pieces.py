"""Timed trajectories as polynomial pieces, and the exact extremes of their joint quantities over every instant.

Every trajectory the package times, writes or checks is polynomial on pieces, or within a stated bound of a
polynomial:

* **The geometric path** ``q(s)`` (:func:`path_pieces`). A cubic spline (toppra's ``SplineInterpolator``: scipy's
  ``CubicSpline``; ``UnivariateSplineInterpolator``; ``PolynomialPath``) is a polynomial on each knot interval. The
  path of :mod:`planner.blend` is straight lines (degree 1) and circular arcs; an arc is split into pieces of at most
  :data:`ARC_SPAN` of its angle, and on each its ``cos`` and ``sin`` are replaced by their Taylor polynomials of
  degree :data:`ARC_DEGREE` about the piece's start. Taylor's theorem bounds what that leaves out: on a piece of
  angle ``Phi``, ``|cos - T_n cos| <= Phi^(n+1) / (n+1)!`` and likewise for ``sin`` and every derivative (the
  derivative of a Taylor polynomial is the Taylor polynomial of the derivative, one degree lower), so for
  ``q = O + r (cos(theta) X + sin(theta) Y)``, ``theta = theta_a + sigma / r``, joint ``j`` is within
  ``sqrt(2) (|X_j| + |Y_j|) r^(1-k) Phi^(n+1-k) / (n+1-k)!`` of the polynomial's ``k``-th derivative (``k`` = 0,
  1, 2; the ``sqrt(2)`` from ``|cos theta_a| + |sin theta_a|``). At the defaults (degree 12, ``Phi <= pi/16``)
  that is ``4e-16`` of ``|q''|``, and it is added to every bound below, not neglected.
* **TOPP-RA's timing** (:func:`trajectory_pieces`). On grid interval ``i`` the timing has constant ``sddot = u_i``
  and ``xi(s) = sdot^2 = x_i + 2 u_i (s - s_i)``, linear in ``s``. On each piece (a path piece cut at the grid
  points), in the local path position ``sigma = s - a``,

      qdot = q'(sigma) sqrt(xi(sigma)),      qddot = q''(sigma) xi(sigma) + q'(sigma) u_i,

  so ``qddot`` and ``qdot^2 = q'^2 xi`` are polynomials in ``sigma``. ``s(t)`` is monotone on the piece, so the
  extremes over its time interval are the extremes over ``sigma`` in ``[0, h]``. A piece is closed: at a junction
  (a grid point, where ``sddot`` steps; a blend's end, where ``q''`` steps) both sides are bounded, each with its
  own polynomial.
* **Sampled output** as a controller interpolates it (:func:`spline_pieces`): scipy's ``BPoly.from_derivatives``
  (quintic Hermite), ``CubicHermiteSpline``, ``CubicSpline`` are polynomials in ``t`` on each stamp interval. The
  stamps' positions are floats, so the interpolant's derivatives are known only to the rounding of the positions
  over ``h^k``; that allowance is added (see :func:`spline_pieces`).

The extremes of a polynomial over an interval (:func:`poly_max`) come from its Bernstein coefficients: on
``[0, 1]``, ``p(tau) = sum_i b_i B_i(tau)`` with ``B_i >= 0`` and ``sum_i B_i = 1``, so ``min b <= p <= max b`` and
``b_0 = p(0)``, ``b_d = p(1)`` (the convex-hull property). Halving the interval (de Casteljau) gives the coefficients
of each half, whose hull converges to the range quadratically. Branch and bound: a half whose largest coefficient is
at most the best value found (at an end point or a midpoint) plus the tolerance, or at most a threshold the caller
has proven enough, is done; the rest are halved again. The result is a rigorous upper bound of the maximum (plus a
stated floating-point allowance), within the tolerance (relative :data:`REL_TOL`) of a value the polynomial takes,
with that value's location.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["ARC_DEGREE", "ARC_SPAN", "REL_TOL", "PathPieces", "TimedPieces", "abs_max", "arc_pieces", "path_pieces",
           "poly_add", "poly_bernstein", "poly_compose", "poly_der", "poly_eval", "poly_max", "poly_mul", "poly_pad",
           "poly_shift",
           "position_range", "refine_grid", "spline_pieces", "trajectory_pieces"]

#: Degree of the Taylor polynomials standing for ``cos`` and ``sin`` on an arc piece of a blended path.
ARC_DEGREE = 12
#: Largest angle [rad] of an arc piece (an arc is split into pieces of at most this turn).
ARC_SPAN = math.pi / 16
#: Relative tolerance of :func:`poly_max`: the bound is within this share of the polynomial's scale of a value it
#: takes.
REL_TOL = 1e-12
_MAX_DEPTH = 60
_EPS = np.finfo(float).eps


# ------------------------------------------------------------------------------------------------ polynomials
# Coefficients are ascending powers of a local coordinate along the last axis: p(x) = sum_k c[..., k] x^k.

def _pad(c, n):
    """``c`` with zero coefficients appended up to ``n`` along the last axis."""
    return c if c.shape[-1] >= n else np.concatenate([c, np.zeros(c.shape[:-1] + (n - c.shape[-1],))], axis=-1)


def _add(a, b):
    n = max(a.shape[-1], b.shape[-1])
    return _pad(a, n) + _pad(b, n)


def _mul(a, b):
    """Product of polynomials (broadcast over the leading axes)."""
    shape = np.broadcast_shapes(a.shape[:-1], b.shape[:-1])
    out = np.zeros(shape + (a.shape[-1] + b.shape[-1] - 1,))
    for k in range(a.shape[-1]):
        out[..., k:k + b.shape[-1]] += a[..., k:k + 1] * b
    return out


def _der(c):
    """Derivative (at least one coefficient kept)."""
    if c.shape[-1] == 1:
        return np.zeros_like(c)
    return c[..., 1:] * np.arange(1, c.shape[-1])


def _eval(c, x):
    """Horner evaluation of ``c`` (..., d+1) at ``x`` broadcast against the leading axes."""
    out = np.zeros(np.broadcast_shapes(c.shape[:-1], np.shape(x)))
    for k in range(c.shape[-1] - 1, -1, -1):
        out = out * x + c[..., k]
    return out


def _shift(c, delta):
    """Coefficients of ``p(x + delta)``: ``c`` (n, ..., d+1), ``delta`` (n,)."""
    d = c.shape[-1] - 1
    delta = np.asarray(delta, float).reshape((-1,) + (1,) * (c.ndim - 1))
    out = np.zeros_like(c)
    # Horner in delta: p(x + delta) = (...((c_d)(x + delta) + c_{d-1})(x + delta) + ...)
    for k in range(d, -1, -1):
        shifted = np.zeros_like(out)
        shifted[..., 1:] = out[..., :-1]          # x * out
        out = shifted + delta * out
        out[..., 0] += c[..., k]
    return out


def _compose(c, p):
    """``c(p(t))``: ``c`` (..., D+1) ascending in its coordinate, ``p`` (..., k+1) ascending in t (broadcast)."""
    out = c[..., -1:].copy()
    for k in range(c.shape[-1] - 2, -1, -1):
        out = _mul(out, p)
        out[..., 0] += c[..., k]
    return out


#: The polynomial helpers under public names, for the modules that build pieces of their own (:mod:`planner.jerk`,
#: :mod:`planner.blend`): coefficients in ascending powers along the last axis.
poly_pad, poly_add, poly_mul, poly_der, poly_eval, poly_shift, poly_compose = _pad, _add, _mul, _der, _eval, _shift, _compose

_BERNSTEIN = {}


def _to_bernstein(c):
    """Bernstein coefficients (n, d+1) on [0, 1] of polynomials ``c`` (n, d+1) in ascending powers of tau."""
    d = c.shape[-1] - 1
    m = _BERNSTEIN.get(d)
    if m is None:
        m = np.zeros((d + 1, d + 1))
        for i in range(d + 1):
            for k in range(i + 1):
                m[i, k] = math.comb(i, k) / math.comb(d, k)
        _BERNSTEIN[d] = m
    return c @ m.T



def poly_bernstein(c):
    """Bernstein coefficients (n, d+1) on ``[0, 1]`` of polynomials ``c`` (n, d+1) in ascending powers: by the
    convex-hull property the polynomial lies within their range on the interval."""
    return _to_bernstein(c)


def _halves(b):
    """de Casteljau at 1/2: the Bernstein coefficients of both halves."""
    m = b.shape[1]
    left, right = np.empty_like(b), np.empty_like(b)
    cur = b
    left[:, 0], right[:, -1] = cur[:, 0], cur[:, -1]
    for j in range(1, m):
        cur = 0.5 * (cur[:, :-1] + cur[:, 1:])
        left[:, j], right[:, m - 1 - j] = cur[:, 0], cur[:, -1]
    return left, right


def poly_max(c, h, threshold=None):
    """Largest value of polynomials over intervals, by Bernstein branch and bound (module docstring).

    Parameters
    ----------
    c : ndarray (n, d+1)
        Coefficients in ascending powers of the local coordinate ``x``, each polynomial on ``[0, h]``.
    h : ndarray (n,)
        Interval lengths, >= 0.
    threshold : ndarray (n,) or float, optional
        A part of an interval whose bound is at most its polynomial's threshold is not refined further: the bound
        returned is then only known to be at most the threshold (enough to show a limit holds), not tight.

    Returns
    -------
    upper : ndarray (n,)
        Upper bound of ``max p`` on ``[0, h]``: rigorous (a floating-point allowance of ``8 (d + 1) eps`` times the
        sum of the scaled coefficients' magnitudes included), and, where above ``threshold``, within
        :data:`REL_TOL` of the scale of ``value``.
    value : ndarray (n,)
        The largest value found, ``p(at)``.
    at : ndarray (n,)
        Where [unit of x], in ``[0, h]``.
    """
    c = np.atleast_2d(np.asarray(c, float))
    n, m = c.shape
    h = np.broadcast_to(np.asarray(h, float), (n,))
    while m > 1 and not np.any(c[:, m - 1]):  # trailing zero coefficients: a lower degree
        m -= 1
    c = c[:, :m]
    scaled = c * h[:, None] ** np.arange(m)
    scale = np.abs(scaled).sum(axis=1)
    if m <= 4:
        return _closed_form_max(scaled, h, scale)
    tol = REL_TOL * scale + 1e-300
    slack = 8.0 * m * _EPS * scale
    thr = np.full(n, -np.inf) if threshold is None else np.broadcast_to(np.asarray(threshold, float), (n,)).copy()
    coef = _to_bernstein(scaled)
    value = np.maximum(coef[:, 0], coef[:, -1])
    at = np.where(coef[:, 0] >= coef[:, -1], 0.0, 1.0)
    dropped = np.full(n, -np.inf)
    owner, lo, width = np.arange(n), np.zeros(n), np.ones(n)
    for _ in range(_MAX_DEPTH):
        top = coef.max(axis=1)
        done = (top <= value[owner] + tol[owner]) | (top <= thr[owner])
        if done.any():
            np.maximum.at(dropped, owner[done], top[done])
            keep = ~done
            owner, lo, width, coef = owner[keep], lo[keep], width[keep], coef[keep]
        if owner.size == 0:
            break
        left, right = _halves(coef)
        mid, mid_at = left[:, -1], lo + 0.5 * width
        better = mid > value[owner]
        if better.any():
            o, v, x = owner[better], mid[better], mid_at[better]
            np.maximum.at(value, o, v)
            won = v >= value[o]
            at[o[won]] = x[won]
        owner = np.r_[owner, owner]
        lo = np.r_[lo, mid_at]
        width = np.r_[0.5 * width, 0.5 * width]
        coef = np.vstack([left, right])
    else:
        np.maximum.at(dropped, owner, coef.max(axis=1))
    return np.maximum(value, dropped) + slack, value, at * h


def _closed_form_max(c, h, scale):
    """:func:`poly_max` for degree <= 3 on [0, 1] (``c`` scaled to it): the ends and the real roots of the derivative
    (a quadratic at most, solved without cancellation). The derivative vanishes at the maximum, so the error of a
    root's place changes the value only to second order; the floating-point allowance covers both."""
    n, m = c.shape
    cand = [np.zeros(n), np.ones(n)]
    if m >= 3:
        a = 3.0 * c[:, 3] if m == 4 else np.zeros(n)
        b, cc = 2.0 * c[:, 2], c[:, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            disc = b * b - 4.0 * a * cc
            sq = np.sqrt(np.maximum(disc, 0.0))
            qq = -0.5 * (b + np.where(b >= 0, sq, -sq))
            r1 = np.where(a != 0, qq / a, -cc / b)
            r2 = np.where(a != 0, cc / qq, np.nan)
        for r in (r1, r2):
            ok = np.isfinite(r) & (r > 0) & (r < 1) & (disc >= 0)
            cand.append(np.where(ok, r, 0.0))
    x = np.stack(cand, axis=1)  # (n, k) on [0, 1]
    v = _eval(c[:, None, :], x)
    k = np.argmax(v, axis=1)
    rows = np.arange(n)
    value = v[rows, k]
    return value + 8.0 * m * _EPS * scale, value, x[rows, k] * h


def abs_max(c, h, threshold=None):
    """:func:`poly_max` of ``|p|``: ``(upper, value, at)`` with ``value = |p(at)|``."""
    c = np.atleast_2d(np.asarray(c, float))
    n = c.shape[0]
    thr = None if threshold is None else np.broadcast_to(np.asarray(threshold, float), (n,))
    up, val, at = poly_max(np.vstack([c, -c]), np.r_[h, h], None if thr is None else np.r_[thr, thr])
    neg = val[n:] > val[:n]
    return np.maximum(up[:n], up[n:]), np.where(neg, val[n:], val[:n]), np.where(neg, at[n:], at[:n])


# ------------------------------------------------------------------------------------------------ the path

@dataclass(frozen=True, eq=False)
class PathPieces:
    """A geometric path ``q(s)`` as polynomial pieces.

    Attributes
    ----------
    breaks : ndarray (K + 1,)
        Path positions of the piece boundaries, increasing.
    coeffs : ndarray (K, dof, D + 1)
        ``q`` on piece ``k`` in ascending powers of ``sigma = s - breaks[k]``.
    error : ndarray (K, dof, 4)
        Bounds of ``|q - p|``, ``|q' - p'|``, ``|q'' - p''|``, ``|q''' - p'''|`` on each piece (0 where the polynomial is
        exact).
    labels : callable
        ``labels(k) -> str``: where piece ``k`` is in the user's terms (e.g. ``"between waypoints 3 and 4"``).
    """

    breaks: np.ndarray
    coeffs: np.ndarray
    error: np.ndarray
    labels: Callable[[int], str]

    def piece_of(self, s) -> np.ndarray:
        """Index of the piece holding each path position ``s`` (the right one at a boundary)."""
        return np.clip(np.searchsorted(self.breaks, s, side="right") - 1, 0, self.breaks.size - 2)

    def describe(self, s) -> str:
        """Where path position ``s`` is, in the user's terms."""
        return self.labels(int(self.piece_of(np.atleast_1d(s))[0]))


def _waypoint_labels(n_pieces):
    def label(k):
        return f"between waypoints {k} and {k + 1}" if n_pieces > 1 else "between the two waypoints"
    return label


def _from_ppoly(x, c, labels):
    """PathPieces of a scipy-style piecewise polynomial: ``x`` (K+1,), ``c`` (D+1, K, dof) descending."""
    coeffs = np.moveaxis(np.asarray(c, float)[::-1], 0, -1)  # (K, dof, D+1) ascending
    if coeffs.ndim == 2:
        coeffs = coeffs[:, None, :]
    return PathPieces(np.asarray(x, float), coeffs, np.zeros(coeffs.shape[:2] + (4,)), labels)


def path_pieces(path) -> PathPieces:
    """The polynomial pieces of a geometric path.

    Parameters
    ----------
    path : toppra geometric path
        ``toppra.SplineInterpolator`` (what :func:`planner.as_path` builds from waypoints or a callable),
        :class:`planner.blend.BlendedPath`, ``toppra.PolynomialPath`` or ``toppra.UnivariateSplineInterpolator``;
        or any object with a ``polynomial_pieces()`` method returning a :class:`PathPieces`.

    Raises
    ------
    ValueError
        For a path of another type: without its pieces nothing can be said of the motion between samples.
    """
    if hasattr(path, "polynomial_pieces"):
        return path.polynomial_pieces()
    from scipy.interpolate import PPoly

    cspl = getattr(path, "cspl", None)
    if isinstance(cspl, PPoly):
        return _from_ppoly(cspl.x, cspl.c, _waypoint_labels(cspl.x.size - 1))
    uspl = getattr(path, "uspl", None)
    if uspl is not None:
        parts = [PPoly.from_spline(spl._eval_args) for spl in uspl]
        x = np.unique(np.concatenate([p.x for p in parts]))
        lo, hi = path.path_interval
        x = x[(x >= lo) & (x <= hi)]
        x = np.unique(np.r_[lo, x, hi])
        mid = 0.5 * (x[:-1] + x[1:])
        cols = []
        for p in parts:
            k = np.clip(np.searchsorted(p.x, mid, side="right") - 1, 0, p.x.size - 2)
            cols.append(_shift(np.moveaxis(p.c[::-1, k], 0, -1)[:, None, :], x[:-1] - p.x[k])[:, 0, :])
        coeffs = np.stack(cols, axis=1)
        return PathPieces(x, coeffs, np.zeros(coeffs.shape[:2] + (4,)), lambda k: f"in spline piece {k}")
    coeff = getattr(path, "coeff", None)
    if coeff is not None and hasattr(path, "s_start"):
        c = np.asarray(coeff, float).reshape(path.dof, -1)
        s0, s1 = float(path.s_start), float(path.s_end)
        coeffs = _shift(c[None], np.array([s0]))
        return PathPieces(np.array([s0, s1]), coeffs, np.zeros((1, path.dof, 4)), lambda k: "on the polynomial path")
    raise ValueError(f"a path of type {type(path).__name__} has no known piecewise-polynomial form, so its joint "
                     f"limits cannot be bounded between samples: pass waypoints (a cubic spline or, with "
                     f"path_tolerance, lines and blends), a toppra SplineInterpolator, or a path with a "
                     f"polynomial_pieces() method")


def arc_pieces(theta0, span, origin, x, y, radius, degree=ARC_DEGREE):
    """Polynomial pieces of circular arcs ``q = O + r (cos(theta) X + sin(theta) Y)``, ``theta = theta0 + sigma / r``
    (module docstring: Taylor polynomials about each piece's start and their remainder bounds).

    Parameters
    ----------
    theta0, span, radius : ndarray (n,)
        Start angle [rad], angle turned [rad] (at most :data:`ARC_SPAN` for the stated bound to be small) and
        radius [rad] of each piece.
    origin, x, y : ndarray (n, dof)
        Centre, and the unit vectors at angle 0 and pi/2.

    Returns
    -------
    coeffs : ndarray (n, dof, degree + 1)
        In ascending powers of the arc length ``sigma`` from the piece's start.
    error : ndarray (n, dof, 4)
        Bounds for q, q', q'', q'''.
    """
    theta0, span, r = (np.asarray(v, float) for v in (theta0, span, radius))
    k = np.arange(degree + 1)
    fact = np.array([math.factorial(int(i)) for i in k], float)
    # Taylor coefficients of cos(phi), sin(phi) in phi = sigma / r, then in sigma
    cos_t = np.where(k % 2 == 0, (-1.0) ** (k // 2), 0.0) / fact
    sin_t = np.where(k % 2 == 1, (-1.0) ** (k // 2), 0.0) / fact
    per = r[:, None] ** (-k[None, :].astype(float))
    ca, sa = np.cos(theta0)[:, None], np.sin(theta0)[:, None]
    cos_s = (ca * cos_t - sa * sin_t) * per   # cos(theta0 + phi)
    sin_s = (sa * cos_t + ca * sin_t) * per   # sin(theta0 + phi)
    coeffs = r[:, None, None] * (cos_s[:, None, :] * x[:, :, None] + sin_s[:, None, :] * y[:, :, None])
    coeffs[:, :, 0] += origin
    amp = math.sqrt(2.0) * (np.abs(x) + np.abs(y))
    err = np.stack([amp * (r * span ** (degree + 1) / math.factorial(degree + 1))[:, None],
                    amp * (span ** degree / math.factorial(degree))[:, None],
                    amp * (span ** (degree - 1) / math.factorial(degree - 1) / r)[:, None],
                    amp * (span ** (degree - 2) / math.factorial(degree - 2) / r ** 2)[:, None]], axis=-1)
    return coeffs, err


def position_range(pieces: PathPieces, lower, upper):
    """The first place where a path leaves ``[lower, upper]`` (per joint), over every point of every piece.

    Returns
    -------
    None, or (k, j, value, s)
        Piece, joint, the extreme value and its path position.
    """
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    K, dof, m = pieces.coeffs.shape
    h = np.repeat(np.diff(pieces.breaks), dof)
    c = pieces.coeffs.reshape(K * dof, m)
    e = pieces.error[:, :, 0].reshape(-1)
    for sign, lim in ((1.0, np.tile(hi, K)), (-1.0, -np.tile(lo, K))):
        finite = np.isfinite(lim)
        if not finite.any():
            continue
        up, val, at = poly_max(sign * c, h, threshold=np.where(finite, lim + 1e-9 - e, np.inf))
        bad = finite & (up + e > lim + 1e-9)
        if bad.any():
            i = int(np.argmax(bad))
            return i // dof, i % dof, float(sign * val[i]), float(pieces.breaks[i // dof] + at[i])
    return None


# ------------------------------------------------------------------------------------------------ timed pieces

@dataclass(frozen=True, eq=False)
class TimedPieces:
    """A timed trajectory as pieces on which its joint positions, squared velocities and accelerations are
    polynomials in a local coordinate (module docstring).

    Attributes
    ----------
    h : ndarray (P,)
        Length of each piece in its local coordinate: path length (TOPP-RA timing) or duration [s] (samples).
    interval : ndarray (P,) of int
        The grid interval (TOPP-RA timing) or the stamp interval (samples) of each piece.
    position, velocity2, acceleration : ndarray (P, nq, d + 1)
        ``q``, ``qdot^2``, ``qddot`` in ascending powers of the local coordinate.
    error : ndarray (P, nq, 4)
        Bounds of what the polynomials leave out: of ``|q|``, ``|qdot|``, ``|qddot|``, ``|qdddot|``.
    time : callable
        ``time(p, x) -> t`` [s] of local coordinate ``x`` on pieces ``p``.
    gamma : callable
        ``gamma(p, x)``: normalised path position (TOPP-RA) or fraction of the duration (samples).
    path : PathPieces or None
        The path pieces (TOPP-RA timing), with ``path_piece`` (P,) the path piece of each piece and ``s0`` (P,) the
        piece's start on the path; None for samples.
    u : ndarray (P,) or None
        TOPP-RA's ``sddot`` on each piece.
    velocity : ndarray (P, nq, d) or None
        ``qdot`` itself where it is a polynomial (samples), which bounds faster than its square.
    jerk2 : ndarray (P, nq, e) or None
        ``qdddot^2`` as a polynomial in the local coordinate, where the acceleration is continuous and the jerk
        bounded (a jerk-limited timing, :mod:`planner.jerk`; samples interpolated as a quintic or a cubic spline);
        None where it is not (TOPP-RA's ``sddot`` steps: the jerk is unbounded).
    jerk_error : ndarray (P, nq) or None
        Bound of what ``jerk2`` leaves out, of ``|qdddot|`` (rounding of the samples); zero when None.
    xi0 : ndarray (P,) or None
        TOPP-RA's ``sdot^2`` at each piece's start.
    """

    h: np.ndarray
    interval: np.ndarray
    position: np.ndarray
    velocity2: np.ndarray
    acceleration: np.ndarray
    error: np.ndarray
    time: Callable
    gamma: Callable
    path: PathPieces | None = None
    path_piece: np.ndarray | None = None
    s0: np.ndarray | None = None
    u: np.ndarray | None = None
    velocity: np.ndarray | None = None
    jerk2: np.ndarray | None = None
    jerk_error: np.ndarray | None = None
    xi0: np.ndarray | None = None

    @property
    def size(self) -> int:
        return int(self.h.size)

    def derivatives_at(self, p, x):
        """``q'``, ``q''`` (n, nq) of the path at local positions ``x`` on pieces ``p`` (TOPP-RA timing), each from
        its own piece (the left one at a junction where ``x`` is the piece's end)."""
        c = self.position[p]
        d1 = _der(c)
        return _eval(d1, np.asarray(x)[:, None]), _eval(_der(d1), np.asarray(x)[:, None])

    def motion_bounds(self):
        """Per piece and joint, upper bounds of ``|qdot|``, ``|qddot|`` and ``|qdddot|`` over the piece: (P, nq) each.

        The jerk is :attr:`jerk2`'s square root where the pieces carry it (a jerk-limited timing, C^2 samples); else
        the local derivative of the acceleration polynomial: times ``sdot = sqrt(xi)`` for TOPP-RA's timing
        (``qdddot = sdot d(qddot)/ds``: its square ``xi (d qddot / ds)^2`` is a polynomial), itself for samples in
        time (within each piece: where the acceleration steps at a stamp the jerk there is not bounded)."""
        P, nq = self.size, self.position.shape[1]
        h = np.repeat(self.h, nq)
        out = []
        for poly, col, square in ((self.velocity if self.velocity is not None else self.velocity2, 1,
                                   self.velocity is None), (self.acceleration, 2, False)):
            c = poly.reshape(P * nq, -1)
            if square:
                up = np.sqrt(np.maximum(poly_max(c, h)[0], 0.0))
            else:
                up = abs_max(c, h)[0]
            out.append(up.reshape(P, nq) + self.error[:, :, col])
        djerk = _der(self.acceleration)
        if self.jerk2 is not None:  # the square of the jerk itself (a jerk-limited timing, C^2 samples)
            jerk = np.sqrt(np.maximum(poly_max(self.jerk2.reshape(P * nq, -1), h)[0], 0.0)).reshape(P, nq)
            jerk_err = 0.0 if self.jerk_error is None else self.jerk_error
        elif self.path is not None:  # TOPP-RA: jerk^2 = xi (d qddot/ds)^2, xi = xi0 + 2 u sigma
            xi = np.stack([self.xi0, 2.0 * self.u], axis=-1)[:, None, :]
            j2 = _mul(_mul(djerk, djerk), xi).reshape(P * nq, -1)
            jerk = np.sqrt(np.maximum(poly_max(j2, h)[0], 0.0)).reshape(P, nq)
            jerk_err = self.error[:, :, 3]
        else:  # samples in time: the derivative of each piece's acceleration
            jerk = abs_max(djerk.reshape(P * nq, -1), h)[0].reshape(P, nq)
            jerk_err = self.error[:, :, 3] if self.error.shape[2] > 3 else 0.0
        out.append(jerk + jerk_err)
        return tuple(out)

    def acceleration_breaks(self) -> np.ndarray:
        """Times [s] (increasing) where the acceleration may step: none where the pieces carry the jerk (a
        jerk-limited timing, C^2 samples); else where one grid or stamp interval (:attr:`interval`) ends and the next
        begins (TOPP-RA's ``sddot`` steps at the grid points; a cubic Hermite's acceleration at the stamps)."""
        if self.jerk2 is not None or self.size < 2:
            return np.zeros(0)
        p = np.nonzero(np.diff(self.interval) != 0)[0] + 1
        return np.asarray(self.time(p, np.zeros(p.size)), float)

    def interval_motion(self, start, end=None):
        """Bounds of ``|qdot|``, ``|qddot|``, ``|qdddot|`` over each interval ``[start_k, end_k]`` (or, with ``start``
        alone, between consecutive increasing times): the largest of :meth:`motion_bounds` over the pieces the
        interval overlaps, (n, nq) each."""
        start = np.asarray(start, float)
        if end is None:
            start, end = start[:-1], start[1:]
        end = np.asarray(end, float)
        p = np.arange(self.size)
        p_start, p_end = self.time(p, np.zeros(self.size)), self.time(p, self.h)
        tiny = 1e-12 * max(float(p_end[-1]), 1.0)  # a stamp on a piece's end (rounding): both pieces count
        first = np.clip(np.searchsorted(p_end, start - tiny, side="right"), 0, self.size - 1)
        last = np.clip(np.searchsorted(p_start, end + tiny, side="left") - 1, 0, self.size - 1)
        last = np.maximum(last, first)
        bounds = self.__dict__.get("_motion_bounds")
        if bounds is None:  # per piece, once per set of pieces
            bounds = self.__dict__["_motion_bounds"] = self.motion_bounds()
        out = []
        width = last - first + 1
        for b in bounds:
            if width.size and int(width.max()) > 8:  # some long intervals: each its own maximum
                out.append(np.stack([b[f:l + 1].max(axis=0) for f, l in zip(first, last)]))
                continue
            acc = b[first]
            for off in range(1, int(width.max()) if width.size else 1):
                acc = np.maximum(acc, b[np.minimum(first + off, last)])
            out.append(acc)
        return tuple(out)

    def limit_ratios(self, limits: dict, threshold: float) -> dict:
        """Bounds of ``max |qdot_j| / v_j``, ``max |qddot_j| / a_j`` (and ``max |qdddot_j| / j_j``) on every piece.

        Parameters
        ----------
        limits : dict
            ``{"velocity": (nq,), "acceleration": (nq,), "jerk": (nq,)}`` [rad/s], [rad/s^2], [rad/s^3] (any may be
            missing; ``"jerk"`` needs :attr:`jerk2`).
        threshold : float
            Ratio at or below which a piece need not be bounded tightly (``1 + tolerance``): every piece above it,
            and the largest of all, are bounded to within :data:`REL_TOL` of a value the trajectory takes.

        Returns
        -------
        dict
            Per limit name ``(ratio, value, at)``: the upper bound (P, nq) of the ratio on each piece, the ratio
            the trajectory attains at local coordinate ``at`` (P, nq).
        """
        out = {}
        P = self.size
        direct = self.velocity is not None
        jerk_err = np.zeros(self.error.shape[:2]) if self.jerk_error is None else self.jerk_error
        for name, poly, err_abs, square in (
                ("velocity", self.velocity if direct else self.velocity2, self.error[:, :, 1], not direct),
                ("acceleration", self.acceleration, self.error[:, :, 2], False),
                ("jerk", self.jerk2, jerk_err, True)):
            lim = limits.get(name)
            if lim is None:
                continue
            if poly is None:
                raise ValueError(f"these pieces have no {name} polynomial")
            nq = poly.shape[1]
            lim = np.asarray(lim, float)
            scale = (lim * lim) if square else lim
            c = (poly / scale[None, :, None]).reshape(P * nq, -1)
            err = (err_abs / lim[None, :]).reshape(-1)
            h = np.repeat(self.h, nq)

            def bound(rows, thr, c=c, h=h, square=square):
                if square:
                    thr = np.where(thr > 0, thr * thr, -np.inf)
                    up, val, at = poly_max(c[rows], h[rows], thr)
                    return np.sqrt(np.maximum(up, 0.0)), np.sqrt(np.maximum(val, 0.0)), at
                return abs_max(c[rows], h[rows], thr)

            every = np.arange(P * nq)
            up, val, at = bound(every, np.full(every.size, float(threshold)) - err)
            up = up + err
            best = float(np.max(val)) if val.size else 0.0
            # the largest of all, tightly: refine wherever the bound may exceed the best value found
            redo = np.nonzero(up > best * (1.0 + REL_TOL) + err + 1e-300)[0]
            if redo.size:
                u2, v2, a2 = bound(redo, best - err[redo])
                up[redo], at[redo] = u2 + err[redo], np.where(v2 > val[redo], a2, at[redo])
                val[redo] = np.maximum(v2, val[redo])
            out[name] = (up.reshape(P, nq), val.reshape(P, nq), at.reshape(P, nq))
        return out


def _cut(pp: PathPieces, grid):
    """The path pieces cut at the grid points: start ``a``, length ``h``, grid interval ``i``, path piece ``k`` and
    the coefficients ``Q`` (P, dof, D+1) in ascending powers of ``s - a``."""
    inner = pp.breaks[(pp.breaks > grid[0]) & (pp.breaks < grid[-1])]
    b = np.union1d(grid, inner)
    a, h = b[:-1], np.diff(b)
    mid = a + 0.5 * h
    i = np.clip(np.searchsorted(grid, mid, side="right") - 1, 0, grid.size - 2)
    k = pp.piece_of(mid)
    return a, h, i, k, _shift(pp.coeffs[k], a - pp.breaks[k])


def refine_grid(pp: PathPieces, grid, velocity_limit, acceleration_limit, max_new: int):
    """TOPP-RA grid points added where the path's curvature spikes inside a grid interval.

    TOPP-RA sees the path at its grid points only. Where ``|q''_j|`` inside a grid interval is more than twice its
    value at both of the interval's ends (a corner rounded within it), the place of the largest value
    (:func:`abs_max` of ``q''_j`` on each piece) becomes a grid point, and the new intervals are looked at again,
    until none is left or ``max_new`` points were added. A spike too small to matter is left alone: one whose
    acceleration ``|q''_j| sdot^2`` stays below half the limit ``a_j`` at the largest ``sdot^2`` the velocity limits
    allow in the interval (``max_j v_j^2 / min ||q'||_inf^2``, from the pieces' ends). The certificate's exact bound
    is what guarantees the limits either way; this lets TOPP-RA time the spike itself instead of the tightening
    slowing the whole interval.

    Parameters
    ----------
    pp : PathPieces
    grid : ndarray (N + 1,)
    velocity_limit, acceleration_limit : ndarray (dof,)
    max_new : int

    Returns
    -------
    ndarray
        The grid, with the added points.
    """
    grid = np.asarray(grid, float)
    vmax = float(np.max(velocity_limit))
    acc = np.asarray(acceleration_limit, float)
    added = 0
    while added < max_new:
        a, h, i, k, Q = _cut(pp, grid)
        Q1 = _der(Q)
        Q2 = _der(Q1)
        P, dof, m = Q2.shape
        err = pp.error[k, :, 2]
        top = np.abs(_to_bernstein(Q2.reshape(P * dof, m) * h.repeat(dof)[:, None] ** np.arange(m))).max(axis=1)
        top = top.reshape(P, dof) + err
        start = np.abs(Q2[:, :, 0])
        end = np.abs(_eval(Q2, h[:, None]))
        n_int = grid.size - 1
        first = np.r_[True, i[1:] != i[:-1]]
        last = np.r_[i[1:] != i[:-1], True]
        kin = np.zeros((n_int, dof))
        np.maximum.at(kin, i, top)
        kend = np.zeros((n_int, dof))
        np.maximum.at(kend, i[first], start[first])
        np.maximum.at(kend, i[last], end[last])
        tang = np.minimum(np.max(np.abs(Q1[:, :, 0]), axis=1), np.max(np.abs(_eval(Q1, h[:, None])), axis=1))
        tmin = np.full(n_int, np.inf)
        np.minimum.at(tmin, i, tang)
        x_cap = vmax * vmax / np.maximum(tmin, 1e-300) ** 2
        spike = (kin > 2.0 * kend) & (kin * x_cap[:, None] > 0.5 * acc[None, :])
        rows = np.nonzero(spike.any(axis=1))[0][: max_new - added]
        if rows.size == 0:
            break
        # per spiking interval, the piece and joint of the largest curvature relative to the limit, and where
        score = np.where(spike[i], top / acc[None, :], -np.inf)
        flat = score.max(axis=1)
        order = np.lexsort((flat, i))  # by interval, then score: the last of each interval is its best piece
        tail = order[np.r_[i[order][1:] != i[order][:-1], True]]
        best_p = np.full(n_int, -1)
        best_p[i[tail]] = tail
        new = []
        for r in rows:
            p = best_p[r]
            j = int(np.argmax(score[p]))
            _, _, x = abs_max(Q2[p, j][None, :], h[p:p + 1])
            s_new = float(a[p] + x[0])
            if not (grid[r] < s_new < grid[r + 1]):  # the largest value at an end of its piece: take the piece's end
                s_new = float(a[p] + (h[p] if x[0] > 0.5 * h[p] else 0.0))
            if grid[r] < s_new < grid[r + 1]:
                new.append(s_new)
        if not new:
            break
        grid = np.union1d(grid, new)
        added += len(new)
    return grid


def trajectory_pieces(trajectory) -> TimedPieces:
    """The pieces of a TOPP-RA timed trajectory (:class:`planner.Trajectory`): its path's pieces cut at the grid
    points, with ``qdot^2`` and ``qddot`` as polynomials in the local path position (module docstring)."""
    pp = path_pieces(trajectory.path)
    grid = np.asarray(trajectory.gridpoints, float)
    v = np.asarray(trajectory.sdot, float)
    x = v * v
    u_grid = np.diff(x) / (2.0 * np.diff(grid))
    a, h, i, k, Q = _cut(pp, grid)
    Q1 = _der(Q)
    Q2 = _der(Q1)
    u = u_grid[i]
    xi0 = np.maximum(x[i] + 2.0 * u * (a - grid[i]), 0.0)
    xi = np.stack([xi0, 2.0 * u], axis=-1)[:, None, :]  # (P, 1, 2)
    acc = _add(_mul(Q2, xi), Q1 * u[:, None, None])
    vel2 = _mul(_mul(Q1, Q1), xi)
    e = pp.error[k]
    xi_max = np.maximum(xi0, xi0 + 2.0 * u * h)[:, None]
    # |qdot| <= |p'| sqrt(xi) + e1 sqrt(xi); |qddot| <= |p'' xi + p' u| + e2 xi + e1 |u|
    # qdddot = sdot (q''' xi + 3 u q''): d/ds of qddot, times sdot
    err = np.stack([e[:, :, 0], e[:, :, 1] * np.sqrt(np.maximum(xi_max, 0.0)),
                    e[:, :, 2] * xi_max + e[:, :, 1] * np.abs(u)[:, None],
                    np.sqrt(np.maximum(xi_max, 0.0)) * (e[:, :, 3] * xi_max + 3.0 * np.abs(u)[:, None] * e[:, :, 2])],
                   axis=-1)
    s_first, s_last = grid[0], grid[-1]
    times = np.asarray(trajectory.times, float)

    def time(p, xloc):
        s = a[p] + xloc
        ii = i[p]
        ds = np.maximum(s - grid[ii], 0.0)
        vi = v[ii]
        root = np.sqrt(np.maximum(vi * vi + 2.0 * u[p] * ds, 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            dt = np.where(vi + root > 0, 2.0 * ds / (vi + root), 0.0)
        return times[ii] + dt

    def gamma(p, xloc):
        return (a[p] + xloc - s_first) / (s_last - s_first)

    return TimedPieces(h, i, Q, vel2, acc, err, time, gamma, pp, k, a, u, xi0=xi0)


def spline_pieces(spline, t0: float, t1: float, continuous_acceleration: bool = False) -> TimedPieces:
    """The pieces of samples interpolated in time: a scipy ``PPoly`` (``CubicSpline``, ``CubicHermiteSpline``) or
    ``BPoly`` (``BPoly.from_derivatives``) ``q(t)``, one piece per stamp interval, on ``[t0, t1]``.

    With ``continuous_acceleration`` (the interpolation is C^2 by construction: a quintic Hermite through given
    accelerations, a cubic spline) the pieces also carry the jerk (:attr:`TimedPieces.jerk2`), the third derivative
    of each piece; a cubic Hermite's acceleration steps at the stamps, and its jerk is unbounded."""
    from scipy.interpolate import BPoly, PPoly

    pp = PPoly.from_bernstein_basis(spline) if isinstance(spline, BPoly) else spline
    if not isinstance(pp, PPoly):
        raise ValueError(f"expected a scipy PPoly or BPoly, got {type(spline).__name__}")
    c = np.asarray(pp.c, float)
    coeffs = np.moveaxis(c[::-1], 0, -1)  # (P, nq, d+1)
    if coeffs.ndim == 2:
        coeffs = coeffs[:, None, :]
    x = np.asarray(pp.x, float)
    h = np.diff(x)
    vel = _der(coeffs)
    duration = t1 - t0
    # Rounding. The stamps' positions are floats: q is known to eps |q|, and an interpolant's k-th derivative
    # weighs that by about its basis functions' k-th derivative over h^k (the quintic Hermite's position basis has
    # |H''| <= 5.8, |H'| <= 1.9); the coefficients in powers of (t - t_i) add rounding of the same order. An
    # allowance of 100 eps (|q| + |qdot| h + |qddot| h^2) / h^k covers both (1e-8 of the acceleration at 1 kHz).
    mag = (np.abs(coeffs[:, :, 0]) + np.abs(coeffs[:, :, 1]) * h[:, None] + np.abs(coeffs[:, :, 2]) * h[:, None] ** 2
           + np.abs(_eval(coeffs, h[:, None])))
    err = 100.0 * _EPS * mag[:, :, None] / h[:, None, None] ** np.arange(4)
    jerk2 = jerk_error = None
    if continuous_acceleration:
        jerk = _der(_der(vel))
        jerk2, jerk_error = _mul(jerk, jerk), err[:, :, 3]
    return TimedPieces(h, np.arange(h.size), coeffs, _mul(vel, vel), _der(vel), err,
                       lambda p, xloc: x[p] + xloc, lambda p, xloc: (x[p] + xloc - t0) / duration, velocity=vel,
                       jerk2=jerk2, jerk_error=jerk_error)
