"""The worst collision energy over a target between two checked instants: an upper bound from stated quantities.

At the instants ``t_a < t_b`` the exact worst energy over the target is known (:func:`robots.targets.worst_energy`:
``E_a``, ``E_b``). Between them the robot keeps moving; this module bounds ``sup over t in [t_a, t_b]`` of it, from

* the joint motion over the interval: ``|qdot_i| <= v_i``, ``|qddot_i| <= a_i``, ``|qdddot_i| <= j_i`` (exact bounds of
  the trajectory's pieces, :meth:`planner.pieces.TimedPieces.motion_bounds`);
* the robot's constant geometry and inertia (:func:`chain_constants`): the distances between consecutive joint origins
  ``d_k`` (the norm of each joint placement's translation), each body's mass ``m_b``, the distance of its centre of mass
  from its joint ``|c_b|`` and the largest principal moment ``iota_b`` of its rotational inertia, the motor armature;
* exact quantities at the two instants (the pinocchio pass there: ``M``, ``M^-1``, Jacobians, joint velocities).

**Why a bound is possible.** Fix a unit direction ``theta`` of the admissible directions (the target's basis ``P``,
fixed in its link's frame: the collision direction ``u(t) = P(t) theta`` turns with the link) and a joint-space vector
``y = Y_a theta``, ``Y_a = M_a^-1 G_a^T`` (the response of the arm to a unit force along ``u`` at ``t_a``). By
Cauchy-Schwarz in the ``M`` metric, for every ``t`` the inverse effective mass satisfies
``u^T J M^-1 J^T u >= (u^T J y)^2 / (y^T M y)``, with equality at ``t_a``. So, with ``c = 1 / M_h``,

    E(u, t) = 1/2 n^2 / (u^T J M^-1 J^T u + c)  <=  phi(theta, t) = 1/2 n^2 / (w^2 / K + c),
    n = u . J qdot (the normal speed),  w = u . J y,  K = y^T M y (twice the kinetic energy of the motion y),

and ``phi`` involves ``M`` itself, not its inverse, so its time derivatives are bounded by kinematics: ``n``, ``w`` are
velocities of the target's point under the joint rates ``qdot(t)`` and the fixed ``y``, and ``K`` a kinetic energy of
the fixed ``y`` as the configuration moves. ``phi(., t)`` is C2 on the interval (the joint accelerations are
continuous between checked instants: every grid point and stamp is one), so the chord bound holds for every theta:
``phi(theta, t) <= max(phi(theta, t_a), phi(theta, t_b)) + (t_b - t_a)^2 / 8 sup |d2 phi / dt2|``. The first term is
at most ``max(E_a, E_b / (1 - rho))``: ``phi(theta, t_a) <= E_a``, and at ``t_b`` the Cauchy-Schwarz defect is at most
``|M_b^(1/2) (y - Y_b u_b)|^2 <= rho D_b`` (the distance of ``M_b^(-1/2) J_b^T u`` from the line of ``M_b^(1/2) y``),
``rho`` the largest generalised eigenvalue of that quadratic form against ``W_b + c I``, of second order in the motion.

**The bounds on the derivatives** (for a point whose distance from the origin of joint ``c_k`` of its chain is at most
``R_k = sum_{b > k} d_b + |p_l|``). A vector fixed in the frame of chain joint ``c_k`` turns at
``|omega_k| <= Omega_k = sum_{d <= k} v_{c_d}``, with ``|omega_k'| <= Psi_k = sum_{d <= k} (a_{c_d} + v_{c_d} Omega_{d-1})``,
so its first and second derivatives are at most ``Omega_k`` and ``Psi_k + Omega_k^2`` times its length. The axis of
joint ``c_k`` is fixed in the frame of ``c_{k-1}``; ``p - o_{c_k}`` is a sum of the placements' translations, each fixed
in its parent's frame, and the point's offset, fixed in the link's frame. Hence the Jacobian column
``kappa_k = z_{c_k} x (p - o_{c_k})`` has ``|kappa_k| <= R_k``,
``|kappa_k'| <= C1_k = Omega_{k-1} R_k + R1_k`` and ``|kappa_k''| <= C2_k = (Psi_{k-1} + Omega_{k-1}^2) R_k + 2 Omega_{k-1} R1_k
+ R2_k`` with ``R1_k = sum_{b > k} Omega_{b-1} d_b + Omega_m |p_l|`` and ``R2_k`` the same with ``Psi + Omega^2``. The point's
velocity ``v = sum qdot_k kappa_k`` then has ``|v'| <= nu1 = sum a_k R_k + sum v_k C1_k`` and
``|v''| <= nu2 = sum j_k R_k + 2 sum a_k C1_k + sum v_k C2_k``; with ``u`` turning with the link (``|u'| <= Omega_m``,
``|u''| <= Psi_m + Omega_m^2``; a sphere's directions are the world's: 0), ``|n| <= sup|v_perp|``,
``|n'| <= Omega_m sup|v| + nu1``, ``|n''| <= (Psi_m + Omega_m^2) sup|v| + 2 Omega_m nu1 + nu2``. ``J y`` likewise, with the
fixed ``|y_k|`` (the row norms of ``Y_a``) in place of the rates. The kinetic energy ``K = sum_b (m_b |V_b|^2 +
Omega_b^T I_b Omega_b) + sum armature_k y_k^2`` (``V_b``, ``Omega_b`` the velocity of body ``b``'s centre of mass and its
angular velocity under ``y``; the world inertia ``I_b`` turns with the body: ``|I_b'| <= 2 Omega iota_b``,
``|I_b''| <= (2 Psi + 4 Omega^2) iota_b``) has ``|K''| <= sum_b [2 m_b (P1^2 + P0 P2) + 2 iota_b (Z1^2 + Z0 Z2) +
8 Omega iota_b Z0 Z1 + (2 Psi + 4 Omega^2) iota_b Z0^2]`` with ``P0, P1, P2`` the bounds of ``|V_b|`` and its derivatives
(the columns' bounds for the centre of mass) and ``Z0 = sum |y_k|``, ``Z1 = sum |y_k| Omega_{k-1}``,
``Z2 = sum |y_k| (Psi_{k-1} + Omega_{k-1}^2)``. Values over the interval are bounded by the exact values at both
instants and a Lipschitz step (``sup |f| <= (|f_a| + |f_b| + h sup |f'|) / 2``) or a chord
(``f >= min(f_a, f_b) - h^2/8 sup|f''|``); the quotient rule then bounds ``phi''``:

    D = w^2/K + c >= D_lo,  |D'| <= 2|w||w'|/K_lo + w^2|K'|/K_lo^2,
    |D''| <= 2(w'^2 + |w||w''|)/K_lo + 4|w||w'||K'|/K_lo^2 + w^2|K''|/K_lo^2 + 2 w^2 K'^2/K_lo^3,
    |phi''| <= (n'^2 + |n||n''|)/D_lo + 2|n||n'||D'|/D_lo^2 + 1/2 n^2 |D''|/D_lo^2 + n^2 D'^2/D_lo^3.

The lower bound of ``D`` is the larger of ``c |theta|^2 + w_lo^2 / K_hi`` and ``1 - dw - h sup|D'|``: at ``t_a``,
``D(theta, t_a) = theta^T (W_a(xi) + c I) theta`` is 1 at the part's middle (the whitening) and within ``dw`` of it over
the part (Weyl), and ``D`` moves by at most ``h sup|D'|`` over the interval.

Over a segment (``xi`` in ``[0, L]``) every bound is taken over its points: lengths at both ends (convex), the
quadratic forms' eigenvalues at the middle of the part widened by their change over it (Weyl: the linear and quadratic
coefficients in ``xi - mid``), the Cauchy-Schwarz defect ``rho`` per part. A segment is bounded whole, then, where that
is above the limit, in 8 equal parts (the largest of theirs).

**Where the whitening fails.** Near a point of a segment on a joint's axis (or in a direction the robot can hardly
move the point in, clamped) ``W`` is nearly singular, ``|theta|`` unbounded, and the bound above infinite or loose. There
(where it is not below the limit) the energy of every collision of a point moved by the chain's joints ``C`` is bounded
by their kinetic energy ``T_C = 1/2 qdot_C^T M_CC qdot_C`` (:func:`chain_kinetic_bound`: Cauchy-Schwarz in the metric
of the Schur complement, which is at most ``M_CC``), itself bounded over the interval by a chord with the same
kinematic rates; the smaller of the two bounds is kept.

**The reduced mass** along a unit direction ``u = theta / |theta|`` is ``|theta|^2 / (u^T (W + c I) u |theta|^2)``
with ``theta^T (W + c I) theta >= D(theta, t) >= D_lo`` (Cauchy-Schwarz, above) and ``|theta| <= snorm``: at most
``snorm^2 / D_lo`` over the part and the interval (its ``judge``); and along a given direction at most ``1 / D_lo`` times
its value at ``t_a`` (:func:`mass_growth`: ``u^T (W + c I) u >= D_lo u^T C_a u``).

**The speed of every point** (:func:`speed_bound`, for the damped tissue's verdict ``v <= v_max(mu)``, which needs the
speed besides the energy: :meth:`vsensor.DampedLimit.speed_ratio_bound`): ``|v(t)| <= (|v_a| + |v_b| + h nu1) / 2``
with ``nu1`` as above, ``|v|`` at an instant largest at one end of a segment (``v`` is affine along it).

Speed and separation monitoring's bound between the checked instants (:mod:`planner.ssm.between`) takes the speed and
acceleration bounds and the mass growth from here. What it does not cover: prismatic joints (refused: the planner then
judges the checked instants only, and says so). Validated in
``tests/test_every_point.py`` against dense evaluation (25 instants inside each interval of 50-150 ms, every point every
1 mm, the UR5, Panda and iiwa 14, free and clamped): never below it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .model import Robot
from .targets import Target, TargetStates, worst_energy

__all__ = ["ChainConstants", "chain_constants", "chain_kinetic_bound", "energy_bound", "mass_growth", "shared_terms",
           "speed_bound"]

_XI_POINTS = 8


@dataclass(frozen=True, eq=False)
class ChainConstants:
    """The configuration-independent numbers of a serial robot the bounds use (module docstring).

    Attributes
    ----------
    offset : ndarray (njoints,)
        ``d_j`` [m]: distance from the origin of joint ``j``'s parent to joint ``j``'s origin.
    mass : ndarray (njoints,)
        Mass [kg] of the body of joint ``j``.
    lever : ndarray (njoints,)
        Distance [m] of its centre of mass from joint ``j``'s origin.
    iota : ndarray (njoints,)
        Largest principal moment [kg m^2] of its rotational inertia about the centre of mass.
    armature : ndarray (nv,)
        Motor reflected inertia [kg m^2].
    chains : tuple
        Per joint id, the joint ids from the base to it.
    """

    offset: np.ndarray
    mass: np.ndarray
    lever: np.ndarray
    iota: np.ndarray
    armature: np.ndarray
    chains: tuple


@lru_cache(maxsize=64)
def chain_constants(robot: Robot) -> ChainConstants:
    """:class:`ChainConstants` of ``robot`` (cached); ``ValueError`` for a joint that is not revolute."""
    model = robot.model
    nj = model.njoints
    offset, mass, lever, iota = (np.zeros(nj) for _ in range(4))
    chains = [()]
    for j in range(1, nj):
        if not model.joints[j].shortname().startswith("JointModelR"):  # RX, RY, RZ, RevoluteUnaligned, RUB*
            raise ValueError(f"joint {model.names[j]!r} is a {model.joints[j].shortname()}: the bounds between checked "
                             f"instants are derived for revolute joints only")
        offset[j] = np.linalg.norm(model.jointPlacements[j].translation)
        I = model.inertias[j]
        mass[j] = I.mass
        lever[j] = np.linalg.norm(I.lever)
        iota[j] = float(np.max(np.linalg.eigvalsh(I.inertia))) if I.mass > 0 else 0.0
        c, k = [], j
        while k > 0:
            c.append(k)
            k = model.parents[k]
        chains.append(tuple(c[::-1]))
    return ChainConstants(offset, mass, lever, iota, np.array(model.armature, float), tuple(chains))


def _rates(vsup, asup, idx):
    """``Omega_k``, ``Omega_{k-1}``, ``Psi_k``, ``Psi_{k-1}`` (n, m) along the chain of velocity indices ``idx``."""
    v, a = vsup[:, idx], asup[:, idx]
    om = np.cumsum(v, axis=1)
    om_lt = np.concatenate([np.zeros((v.shape[0], 1)), om[:, :-1]], axis=1)
    psi = np.cumsum(a + v * om_lt, axis=1)
    psi_lt = np.concatenate([np.zeros((v.shape[0], 1)), psi[:, :-1]], axis=1)
    return om, om_lt, psi, psi_lt


def _columns(d, rho, om, om_lt, psi, psi_lt):
    """``R_k`` (m,), ``C1_k``, ``C2_k`` (n, m) for a point within ``rho`` of the last joint's origin; ``d`` (m,) the
    chain's offsets (``d[0]`` unused)."""
    m = d.size
    R = np.array([d[k + 1:].sum() + rho for k in range(m)])
    n = om.shape[0]
    R1, R2 = np.zeros((n, m)), np.zeros((n, m))
    tail1 = om[:, -1] * rho
    tail2 = (psi[:, -1] + om[:, -1] ** 2) * rho
    acc1, acc2 = tail1.copy(), tail2.copy()
    for k in range(m - 1, -1, -1):  # R1_k = sum_{b>k} Omega_{b-1} d_b + Omega_m rho
        R1[:, k], R2[:, k] = acc1, acc2
        if k >= 1:
            acc1 = acc1 + om[:, k - 1] * d[k]
            acc2 = acc2 + (psi[:, k - 1] + om[:, k - 1] ** 2) * d[k]
    C1 = om_lt * R + R1
    C2 = (psi_lt + om_lt ** 2) * R + 2.0 * om_lt * R1 + R2
    return R, C1, C2


def _sym(A):
    return 0.5 * (A + np.swapaxes(A, -1, -2))


def _eigs(Q):
    """Eigenvalues (ascending) of symmetric matrices (..., k, k): closed form for k <= 2."""
    k = Q.shape[-1]
    if k == 1:
        return Q[..., 0, :]
    if k == 2:
        a, b, d = Q[..., 0, 0], 0.5 * (Q[..., 0, 1] + Q[..., 1, 0]), Q[..., 1, 1]
        mean, r = 0.5 * (a + d), np.hypot(0.5 * (a - d), b)
        return np.stack([mean - r, mean + r], axis=-1)
    if k == 3:
        return _eigs3(_sym(Q))
    return np.linalg.eigvalsh(_sym(Q))


def _eigs3(A):
    """Eigenvalues (ascending) of symmetric 3 x 3 matrices in closed form (the trigonometric solution of the
    characteristic cubic), each widened outwards by ``1e-7`` of the matrix's spread: the arc cosine loses up to the
    square root of the rounding where two eigenvalues nearly coincide, and these values are used as bounds."""
    q = (A[..., 0, 0] + A[..., 1, 1] + A[..., 2, 2]) / 3.0
    p1 = A[..., 0, 1] ** 2 + A[..., 0, 2] ** 2 + A[..., 1, 2] ** 2
    p2 = (A[..., 0, 0] - q) ** 2 + (A[..., 1, 1] - q) ** 2 + (A[..., 2, 2] - q) ** 2 + 2.0 * p1
    p = np.sqrt(p2 / 6.0)
    safe = np.where(p > 0, p, 1.0)
    B = (A - q[..., None, None] * np.eye(3)) / safe[..., None, None]
    r = np.clip(np.linalg.det(B) / 2.0, -1.0, 1.0)
    phi = np.arccos(r) / 3.0
    hi = q + 2.0 * p * np.cos(phi)
    lo = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    mid = 3.0 * q - hi - lo
    slack = 1e-7 * p + 1e-15 * np.abs(q)
    return np.stack([lo - slack, mid, hi + slack], axis=-1)


def _opnorm(Q):
    """An upper bound of the spectral norm of symmetric matrices (..., k, k): exact for k <= 2, else the smaller of
    the Frobenius norm and the largest absolute row sum (each at least the spectral norm)."""
    if Q.shape[-1] <= 2:
        return np.max(np.abs(_eigs(Q)), axis=-1)
    Q = _sym(Q)
    return np.minimum(np.sqrt(np.sum(Q * Q, axis=(-2, -1))), np.max(np.sum(np.abs(Q), axis=-1), axis=-1))


def _vnorm(S, x):
    """|S x| over the last axis."""
    return np.linalg.norm(np.einsum("nij,nj->ni", S, x), axis=1)


def _quad(A0, A1, B0, B1, mid, memo=None, name=None):
    """The product ``(A0 + xi A1)(B0 + xi B1)`` about ``xi = mid``: its value there and its first and second
    coefficients in ``delta = xi - mid``. Its coefficients in ``xi`` (three matrix products) are kept in ``memo``
    under ``name``, for the other parts of the same target."""
    if memo is None or name not in memo:
        if memo is not None and memo.get("point"):  # a site (xi = 0 only): the value alone
            P = (A0 @ B0, None, None)
        else:
            P = (A0 @ B0, A0 @ B1 + A1 @ B0, A1 @ B1)
        if memo is None:
            memo = {}
        memo[name] = P
    P0, P1, P2 = memo[name]
    if P1 is None:
        return P0, None, None
    return P0 + mid * (P1 + mid * P2), P1 + 2.0 * mid * P2, P2


def _once(memo, name, make):
    """``make()``, kept in ``memo`` under ``name`` (the parts of one target share it)."""
    if name not in memo:
        memo[name] = make()
    return memo[name]


def _slack_sym(S, Q1, Q2, eps):
    """Largest change of the eigenvalues of ``S Q(mid + delta) S`` over ``|delta| <= eps`` (Weyl), ``Q`` of
    coefficients ``Q1`` (delta) and ``Q2`` (delta^2); ``S`` None for the identity."""
    if eps == 0:
        return 0.0
    if S is None:
        return eps * _opnorm(_sym(Q1)) + eps * eps * _opnorm(_sym(Q2))
    return eps * _opnorm(S @ _sym(Q1) @ S) + eps * eps * _opnorm(S @ _sym(Q2) @ S)


def _kinetic_rates(robot: Robot, z, vsup, asup):
    """Bounds of ``|d/dt (y^T M y)|`` and ``|d2/dt2 (y^T M y)|`` (n,) for every fixed joint vector with
    ``|y_i| <= z_i`` (z: (n, nv)) while the configuration moves within the rates ``vsup``, ``asup`` (module
    docstring: the kinetic energy of ``y``, its bodies' velocities and angular velocities)."""
    cc = chain_constants(robot)
    n = z.shape[0]
    K1c, K2 = np.zeros(n), np.zeros(n)
    for j in range(1, len(cc.chains)):
        if cc.mass[j] == 0.0 and cc.iota[j] == 0.0:
            continue
        chain = cc.chains[j]
        bidx = [robot.model.joints[k].idx_v for k in chain]
        bom, bom_lt, bpsi, bpsi_lt = _rates(vsup, asup, bidx)
        bR, bC1, bC2 = _columns(cc.offset[list(chain)], cc.lever[j], bom, bom_lt, bpsi, bpsi_lt)
        yb = z[:, bidx]
        P0, P1, P2 = np.sum(yb * bR, axis=1), np.sum(yb * bC1, axis=1), np.sum(yb * bC2, axis=1)
        Z0, Z1 = yb.sum(axis=1), np.sum(yb * bom_lt, axis=1)
        Z2 = np.sum(yb * (bpsi_lt + bom_lt ** 2), axis=1)
        Ob, Pb = bom[:, -1], bpsi[:, -1]
        m_b, io = cc.mass[j], cc.iota[j]
        K1c += 2 * m_b * P0 * P1 + 2 * io * Z0 * Z1 + 2 * Ob * io * Z0 ** 2
        K2 += (2 * m_b * (P1 ** 2 + P0 * P2) + 2 * io * (Z1 ** 2 + Z0 * Z2) + 8 * Ob * io * Z0 * Z1
               + (2 * Pb + 4 * Ob ** 2) * io * Z0 ** 2)
    return K1c, K2


def chain_kinetic_bound(robot: Robot, chain, M_a, M_b, dq_a, dq_b, motion, h):
    """Upper bound (n,) [J], over each interval, of ``T_C = 1/2 qdot_C^T M_CC qdot_C``: the kinetic energy of the
    joints ``chain`` (velocity indices) moving alone, which bounds the energy of every collision of a point they move.

    Why: for a point moved by the joints ``C`` only and any direction ``u`` (``g = J_C^T u``), Cauchy-Schwarz in the
    metric ``A = ((M^-1)_CC)^-1`` gives ``(u . v)^2 = (g^T qdot_C)^2 <= (qdot_C^T A qdot_C) (g^T A^-1 g)``, and
    ``g^T A^-1 g = u^T J M^-1 J^T u``, so the clamped energy ``1/2 (u . v)^2 / (u^T J M^-1 J^T u)`` is at most
    ``1/2 qdot_C^T A qdot_C <= T_C`` (``A``, a Schur complement of ``M``, is at most ``M_CC``); a finite ``M_h`` only
    lowers it. Between the instants, with ``x = qdot_C`` (``|x_i| <= v_i``, ``|x_i'| <= a_i``, ``|x_i''| <= j_i``),
    ``T'' = x'^T M x' + x^T M x'' + 2 x^T M' x' + 1/2 x^T M'' x``; ``|M_ik| <= sqrt(mu_i mu_k)``, ``mu_i`` the largest
    ``M_ii`` (a chord from both ends with :func:`_kinetic_rates` of ``e_i``), ``|x^T M' y| <= 1/2 K1(|x| + |y|)``
    (polarisation) and ``|x^T M'' x| <= K2(|x|)``; then the chord ``T <= max(T_a, T_b) + h^2/8 sup |T''|`` (``T`` is
    C^2 between checked instants)."""
    vsup, asup, jsup = motion
    n, nv = vsup.shape
    sel = np.zeros(nv)
    sel[list(chain)] = 1.0
    xa, xb = dq_a * sel, dq_b * sel
    Ta = 0.5 * np.einsum("ni,nij,nj->n", xa, M_a, xa)
    Tb = 0.5 * np.einsum("ni,nij,nj->n", xb, M_b, xb)
    v, a, j = vsup * sel, asup * sel, jsup * sel
    root = np.zeros((n, nv))
    for i in chain:
        e = np.zeros((n, nv))
        e[:, i] = 1.0
        _, k2 = _kinetic_rates(robot, e, vsup, asup)
        root[:, i] = np.sqrt(np.maximum(M_a[:, i, i], M_b[:, i, i]) + h * h / 8.0 * k2)
    K1va, _ = _kinetic_rates(robot, v + a, vsup, asup)
    _, K2v = _kinetic_rates(robot, v, vsup, asup)
    ra, rv, rj = np.sum(root * a, axis=1), np.sum(root * v, axis=1), np.sum(root * j, axis=1)
    T2 = ra * ra + rv * rj + K1va + 0.5 * K2v
    return np.maximum(Ta, Tb) + h * h / 8.0 * T2


def shared_terms(robot: Robot, Minv_a, M_a, M_b, motion, h):
    """What every target's bound on the same intervals shares (module docstring): the bounds of the unit-``M_a``
    joint vector's entries, the range of ``K(t_b) / K(t_a)`` (the generalised eigenvalues of ``(M_b, M_a)``), and the
    bounds of ``|K'|`` and ``|K''|``."""
    vsup, asup, _ = motion
    yrow = np.sqrt(np.maximum(np.diagonal(Minv_a, axis1=1, axis2=2), 0.0))  # |y_i| <= sqrt((M_a^-1)_ii)
    K1c, K2 = _kinetic_rates(robot, yrow, vsup, asup)
    # K(t_b) / K(t_a) lies in the eigenvalues of L^-1 M_b L^-T (M_a = L L^T): within 1 +- the largest absolute row sum
    # of L^-1 (M_b - M_a) L^-T (Gershgorin; the configuration moves little between checked instants)
    Li = np.linalg.inv(np.linalg.cholesky(M_a))
    spread = np.max(np.sum(np.abs(Li @ (M_b - M_a) @ np.swapaxes(Li, 1, 2)), axis=2), axis=1)
    # K(t_a) = 1, K(t_b) within 1 +- spread: |K'| <= spread / h + h/2 sup|K''| (mean value, Taylor)
    K1 = np.minimum(K1c, spread / h + 0.5 * h * K2)
    k_lo = 1.0 - spread - h * h / 8.0 * K2
    k_hi = 1.0 + spread + h * h / 8.0 * K2
    return {"yrow": yrow, "K1": K1, "K2": K2, "k_lo": k_lo, "k_hi": k_hi}


def _part_bound(robot, tgt, a, b, Minv_a, Minv_b, M_b, dq_a, dq_b, E_a, E_b, motion, h, c, shared, memo, x0, x1):
    """The bound of :func:`energy_bound` for the points ``xi`` in ``[x0, x1]`` of the target (module docstring)."""
    cc = chain_constants(robot)
    vsup, asup, jsup = motion
    n, k = h.size, tgt.k
    rho = _defect(tgt, a, b, Minv_a, Minv_b, M_b, c, x0, x1, memo)
    with np.errstate(divide="ignore", invalid="ignore"):
        lead = np.where(rho < 1.0, np.maximum(E_a, E_b / np.where(rho < 1.0, 1.0 - rho, 1.0)), np.inf)
    mid, eps = 0.5 * (x0 + x1), 0.5 * (x1 - x0)
    idx = list(tgt.chain)
    d = cc.offset[list(tgt.chain_joints)]
    p0, p1 = tgt.start + x0 * tgt.axis, tgt.start + x1 * tgt.axis
    rho = max(np.linalg.norm(p0), np.linalg.norm(p1))
    om, om_lt, psi, psi_lt = _rates(vsup, asup, idx)
    R, C1, C2 = _columns(d, rho, om, om_lt, psi, psi_lt)
    va, aa, ja = vsup[:, idx], asup[:, idx], jsup[:, idx]
    nu1 = np.sum(aa * R, axis=1) + np.sum(va * C1, axis=1)
    nu2 = np.sum(ja * R, axis=1) + 2.0 * np.sum(aa * C1, axis=1) + np.sum(va * C2, axis=1)
    om_u, psi_u = (np.zeros(n), np.zeros(n)) if tgt.world else (om[:, -1], psi[:, -1])

    # directions theta = S eta, |eta| = 1, S = C_a(mid)^-1/2: at t_a the inverse reduced mass is 1 in every one
    Ga = a.G0 + mid * a.G1
    Gb = b.G0 + mid * b.G1
    Ya0, Ya1, Yb0, Yb1 = _once(memo, "Y", lambda: (
        Minv_a @ np.swapaxes(a.G0, 1, 2), Minv_a @ np.swapaxes(a.G1, 1, 2),
        Minv_b @ np.swapaxes(b.G0, 1, 2), Minv_b @ np.swapaxes(b.G1, 1, 2)))
    Wa, Wa1, Wa2 = _quad(a.G0, a.G1, Ya0, Ya1, mid, memo, "Wa")
    eye = np.eye(k)
    ev, V = np.linalg.eigh(_sym(Wa) + c * eye)
    ev = np.maximum(ev, 1e-300)
    S = V @ (ev[:, :, None] ** -0.5 * np.swapaxes(V, 1, 2))
    snorm = ev[:, 0] ** -0.5          # |theta| <= snorm
    th2_lo = 1.0 / ev[:, -1]         # |theta|^2 >= 1 / lambda_max(C_a)

    # the normal speed n = theta . b
    ba0 = np.einsum("nkv,nv->nk", a.G0, dq_a)
    ba1 = np.einsum("nkv,nv->nk", a.G1, dq_a)
    bb0 = np.einsum("nkv,nv->nk", b.G0, dq_b)
    bb1 = np.einsum("nkv,nv->nk", b.G1, dq_b)
    ba, bb = ba0 + mid * ba1, bb0 + mid * bb1
    n_a = _vnorm(S, ba) + eps * _vnorm(S, ba1)
    n_b = _vnorm(S, bb) + eps * _vnorm(S, bb1)
    dn = _vnorm(S, bb - ba) + eps * _vnorm(S, bb1 - ba1)
    va0 = np.einsum("nij,nj->ni", a.J0, dq_a)
    va1 = np.einsum("nij,nj->ni", a.J1, dq_a)
    vb0 = np.einsum("nij,nj->ni", b.J0, dq_b)
    vb1 = np.einsum("nij,nj->ni", b.J1, dq_b)
    v_a = np.maximum(np.linalg.norm(va0 + x0 * va1, axis=1), np.linalg.norm(va0 + x1 * va1, axis=1))
    v_b = np.maximum(np.linalg.norm(vb0 + x0 * vb1, axis=1), np.linalg.norm(vb0 + x1 * vb1, axis=1))
    vsup_I = 0.5 * (v_a + v_b + h * nu1)
    n2 = snorm * ((psi_u + om_u ** 2) * vsup_I + 2.0 * om_u * nu1 + nu2)
    n1 = dn / h + 0.5 * h * n2
    n0 = 0.5 * (n_a + n_b + h * n1)

    # w = u . J y, y unit in M_a
    y_c = shared["yrow"][:, idx]
    g1 = np.sum(y_c * C1, axis=1)
    g2 = np.sum(y_c * C2, axis=1)
    JaT0, JaT1 = np.swapaxes(a.J0, 1, 2), np.swapaxes(a.J1, 1, 2)
    JbT0, JbT1 = np.swapaxes(b.J0, 1, 2), np.swapaxes(b.J1, 1, 2)
    MJa0, MJa1, MJb0, MJb1 = _once(memo, "MJ", lambda: (Minv_a @ JaT0, Minv_a @ JaT1, Minv_a @ JbT0,
                                                         Minv_a @ JbT1))
    Aa, Aa1, Aa2 = _quad(a.J0, a.J1, MJa0, MJa1, mid, memo, "Aa")
    Ab, Ab1, Ab2 = _quad(b.J0, b.J1, MJb0, MJb1, mid, memo, "Ab")
    jy_a = np.sqrt(np.maximum(_eigs(Aa)[:, -1] + _slack_sym(None, Aa1, Aa2, eps), 0.0))
    jy_b = np.sqrt(np.maximum(_eigs(Ab)[:, -1] + _slack_sym(None, Ab1, Ab2, eps), 0.0))
    jy = 0.5 * (jy_a + jy_b + h * g1)
    w1 = snorm * (om_u * jy + g1)
    w2 = snorm * ((psi_u + om_u ** 2) * jy + 2.0 * om_u * g1 + g2)
    ew = _eigs(S @ _sym(Wa) @ S)
    dw = _slack_sym(S, Wa1, Wa2, eps)
    wa_lo = np.sqrt(np.maximum(ew[:, 0] - dw, 0.0))
    wa_hi = np.sqrt(np.maximum(ew[:, -1] + dw, 0.0))
    Nb, Nb1, Nb2 = _quad(b.G0, b.G1, Ya0, Ya1, mid, memo, "Nb")
    eg = _eigs(S @ _sym(Nb) @ S)
    dg = _slack_sym(S, Nb1, Nb2, eps)
    with np.errstate(divide="ignore", invalid="ignore"):
        wb_lo = np.where(eg[:, 0] - dg > 0, (eg[:, 0] - dg) / np.maximum(wa_hi, 1e-300), 0.0)
        wb_hi = np.where(wa_lo > 0, (np.abs(eg).max(axis=1) + dg) / np.maximum(wa_lo, 1e-300), np.inf)
    w0 = np.minimum(np.maximum(wa_hi, wb_hi), snorm * jy) + h * h / 8.0 * w2
    w_lo = np.minimum(wa_lo, wb_lo) - h * h / 8.0 * w2

    K1, K2, k_lo, k_hi = shared["K1"], shared["K2"], shared["k_lo"], shared["k_hi"]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        kl = np.where(k_lo > 0, k_lo, 1.0)
        D1 = 2 * w0 * w1 / kl + w0 ** 2 * K1 / kl ** 2
        D2 = (2 * (w1 ** 2 + w0 * w2) / kl + 4 * w0 * w1 * K1 / kl ** 2 + w0 ** 2 * K2 / kl ** 2
              + 2 * w0 ** 2 * K1 ** 2 / kl ** 3)
        # D >= c |theta|^2 + w_lo^2 / K_hi everywhere; and D(theta, t_a) = theta^T (W_a(xi) + c I) theta >= 1 - dw
        # (|eta| = 1 at the part's middle, Weyl over the part), so D >= 1 - dw - h sup|D'| on the interval
        d_lo = np.maximum(c * th2_lo + np.where(w_lo > 0, w_lo, 0.0) ** 2 / k_hi, 1.0 - dw - h * D1)
        ok = (k_lo > 0) & (d_lo > 0)
        dl = np.where(ok, d_lo, 1.0)
        phi2 = ((n1 ** 2 + n0 * n2) / dl + 2 * n0 * n1 * D1 / dl ** 2 + 0.5 * n0 ** 2 * D2 / dl ** 2
                + n0 ** 2 * D1 ** 2 / dl ** 3)
        bound = lead + h * h / 8.0 * phi2
        # the reduced mass along a unit direction u = theta / |theta| (theta = S eta) is |theta|^2 / D(theta, t) at
        # most, and |theta| <= snorm: at most snorm^2 / d_lo over the part and the interval
        mass = np.where(ok, snorm ** 2 / dl, np.inf)
        growth = np.where(ok, 1.0 / dl, np.inf)
    return np.where(ok & np.isfinite(bound), bound, np.inf), mass, growth


def speed_bound(robot: Robot, a: TargetStates, b: TargetStates, dq_a, dq_b, motion, h, x0=0.0, x1=None, *,
                acceleration: bool = False):
    """Upper bound [m/s] (n,) of the speed ``|v|`` of every point ``xi`` in ``[x0, x1]`` [m] of the target (default
    all of it) at every instant of each interval; with ``acceleration``, also the bound ``nu1`` [m/s^2] (n,) of
    ``|dv/dt|`` there.

    ``|v(t)| <= (|v_a| + |v_b| + h nu1) / 2`` (a Lipschitz step from both ends, ``nu1`` the bound of ``|v'|`` of the
    module docstring for a point within ``max(|p(x0)|, |p(x1)|)`` of its joint's origin); ``|v|`` at an instant is
    largest at one end of the span (``v`` is affine along it). Other arguments as :func:`energy_bound`'s."""
    tgt: Target = a.target
    if tgt.still:
        return (np.zeros(h.size), np.zeros(h.size)) if acceleration else np.zeros(h.size)
    x1 = tgt.length if x1 is None else x1
    cc = chain_constants(robot)
    vsup, asup, _ = motion
    idx = list(tgt.chain)
    d = cc.offset[list(tgt.chain_joints)]
    rho = max(np.linalg.norm(tgt.start + x0 * tgt.axis), np.linalg.norm(tgt.start + x1 * tgt.axis))
    R, C1, _ = _columns(d, rho, *_rates(vsup, asup, idx))
    nu1 = np.sum(asup[:, idx] * R, axis=1) + np.sum(vsup[:, idx] * C1, axis=1)

    def ends(ts, dq):
        v0 = np.einsum("nij,nj->ni", ts.J0, dq)
        v1 = np.einsum("nij,nj->ni", ts.J1, dq)
        return np.maximum(np.linalg.norm(v0 + x0 * v1, axis=1), np.linalg.norm(v0 + x1 * v1, axis=1))

    out = 0.5 * (ends(a, dq_a) + ends(b, dq_b) + h * nu1)
    return (out, nu1) if acceleration else out


def mass_growth(robot: Robot, a: TargetStates, b: TargetStates, Minv_a, Minv_b, M_b, dq_a, dq_b, motion, h, human_mass,
                *, shared):
    """``g`` (n,): along every admissible unit direction ``u`` of the target's points, the reduced mass (with
    ``M_h = human_mass``) at every instant of each interval is at most ``g`` times its value at the interval's start.

    With ``theta = S eta`` proportional to ``u`` (``|eta| = 1``, ``S = C_a^-1/2``, ``C_a = W_a + c I``), ``theta^T (W(t)
    + c I) theta >= D(theta, t) >= D_lo`` (module docstring) and ``|S^-1 u|^2 = u^T C_a u``, so ``u^T (W(t) + c I) u >=
    D_lo u^T C_a u``: ``g = 1 / D_lo`` (``inf`` where the stated quantities give none). Arguments as
    :func:`energy_bound`'s (``shared`` from :func:`shared_terms`)."""
    tgt: Target = a.target
    n = h.size
    if tgt.still:
        return np.full(n, np.inf)
    c = 1.0 / human_mass if np.isfinite(human_mass) else 0.0
    zero = np.zeros(n)
    return _part_bound(robot, tgt, a, b, Minv_a, Minv_b, M_b, dq_a, dq_b, zero, zero, motion, h, c, shared,
                       {"point": tgt.length == 0}, 0.0, tgt.length)[2]


def _defect(tgt, a, b, Minv_a, Minv_b, M_b, c, x0, x1, memo=None):
    """``rho`` (n,): the relative Cauchy-Schwarz defect at ``t_b`` over the target's points ``xi`` in ``[x0, x1]``
    (module docstring)."""
    memo = {} if memo is None else memo
    Ya0, Ya1, Yb0, Yb1 = _once(memo, "Y", lambda: (
        Minv_a @ np.swapaxes(a.G0, 1, 2), Minv_a @ np.swapaxes(a.G1, 1, 2),
        Minv_b @ np.swapaxes(b.G0, 1, 2), Minv_b @ np.swapaxes(b.G1, 1, 2)))
    X0, X1, MX0, MX1 = _once(memo, "X", lambda: (Ya0 - Yb0, Ya1 - Yb1, M_b @ (Ya0 - Yb0), M_b @ (Ya1 - Yb1)))
    XT0, XT1 = np.swapaxes(X0, 1, 2), np.swapaxes(X1, 1, 2)
    mid, eps = 0.5 * (x0 + x1), 0.5 * (x1 - x0)
    Dq, Dq1, Dq2 = _quad(XT0, XT1, MX0, MX1, mid, memo, "Dq")
    Cb, Cb1, Cb2 = _quad(b.G0, b.G1, Yb0, Yb1, mid, memo, "Cb")
    dq_hi = _eigs(Dq)[:, -1] + _slack_sym(None, Dq1, Dq2, eps)
    cb_lo = _eigs(Cb)[:, 0] - _slack_sym(None, Cb1, Cb2, eps) + c
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(cb_lo > 0, np.maximum(dq_hi, 0.0) / cb_lo, np.inf)


def _rows(ts: TargetStates, rows) -> TargetStates:
    return TargetStates(ts.target, ts.G0[rows], ts.G1[rows], ts.J0[rows], ts.J1[rows], ts.rotation[rows])


def energy_bound(robot: Robot, a: TargetStates, b: TargetStates, Minv_a, Minv_b, M_a, M_b, dq_a, dq_b, E_a, E_b,
                 motion, h, human_mass, *, shared=None, parts: int = 8, limit=None, judge=None):
    """Upper bound of the worst-direction energy over a target at every instant of each interval (module docstring).

    Parameters
    ----------
    robot : Robot
    a, b : TargetStates
        The target at the start and the end of each of the n intervals.
    Minv_a, Minv_b, M_a, M_b : ndarray (n, nv, nv)
        Inverse and mass matrices there.
    dq_a, dq_b : ndarray (n, nv)
        Joint velocities [rad/s] there.
    E_a, E_b : ndarray (n,)
        The exact worst energy over the target there [J] (:func:`robots.targets.worst_energy`).
    motion : tuple of ndarray (n, nv)
        ``(v, a, j)``: bounds of ``|qdot|``, ``|qddot|``, ``|qdddot|`` over each interval.
    h : ndarray (n,)
        Interval lengths [s].
    human_mass : float
        ``M_h`` [kg] (``inf``: clamped).
    shared : dict, optional
        :func:`shared_terms` of these intervals (computed here if not given; share it between targets).
    parts : int
        A segment is bounded in this many equal parts (each with the slack of its own half-length), where the bound of
        the whole segment in one part exceeds ``limit``.
    limit : float, optional
        [J]: intervals whose one-part bound is at most this need no finer one (default: every interval gets
        ``parts``). Not used with ``judge``.
    judge : callable, optional
        ``judge(E, V, mu) -> ratios (m, H)`` for bounds (m,) of the energy [J], of the speed of every point [m/s]
        (:func:`speed_bound`) and of the reduced mass of every point and direction [kg] (``|theta|^2 / D`` is at most
        ``snorm^2 / D_lo``, module docstring; ``inf`` where there is none) over a part of the target: the ratios to
        their limits of H hazards, non-decreasing in each argument (e.g. energy over budget, or a damped speed
        ratio, :meth:`vsensor.DampedLimit.speed_ratio_bound`). Each part is judged with its own three bounds (closer
        than the largest energy with the largest mass of different parts); rows with a ratio above 1 get the
        finer parts and the kinetic bound.

    Returns
    -------
    ndarray (n,)
        The bound [J] (``inf`` where the stated quantities give none); with ``judge``, also the ratios (n, H): per
        hazard the smallest over the coverings tried (the whole target, its parts, the kinetic bound) of the largest
        over their parts.
    """
    tgt: Target = a.target
    n = h.size
    if tgt.still:
        return (np.zeros(n), judge(np.zeros(n), np.zeros(n), np.full(n, np.inf))) if judge else np.zeros(n)
    c = 1.0 / human_mass if np.isfinite(human_mass) else 0.0
    if shared is None:
        shared = shared_terms(robot, Minv_a, M_a, M_b, motion, h)
    L = tgt.length
    above = -np.inf if limit is None else limit
    args = (robot, tgt, a, b, Minv_a, Minv_b, M_b, dq_a, dq_b, E_a, E_b, motion, h, c, shared, {"point": L == 0})

    def part(sub, x0, x1):
        """Energy bound, and with a judge its ratios, over the points [x0, x1] of the rows of ``sub``."""
        e, mass, _ = _part_bound(*sub, x0, x1)
        if judge is None:
            return e, None
        sa, sb, dqa, dqb, mot, hh = sub[2], sub[3], sub[7], sub[8], sub[11], sub[12]
        return e, judge(e, speed_bound(robot, sa, sb, dqa, dqb, mot, hh, x0, x1), mass)

    def over(e, r):  # the rows a finer bound may help: above the limit
        return (np.max(r, axis=1) > 1.0) if r is not None else (e > above)

    out, ratio = part(args, 0.0, L)
    rows = np.nonzero(over(out, ratio))[0] if L > 0 and parts > 1 else np.zeros(0, dtype=np.intp)
    if rows.size:
        sub = (robot, tgt, _rows(a, rows), _rows(b, rows), Minv_a[rows], Minv_b[rows], M_b[rows], dq_a[rows],
               dq_b[rows], E_a[rows], E_b[rows], tuple(m[rows] for m in motion), h[rows], c,
               {k: v[rows] for k, v in shared.items()}, {})
        cuts = np.linspace(0.0, L, int(parts) + 1)
        fine, fine_r = np.full(rows.size, -np.inf), None
        for x0, x1 in zip(cuts[:-1], cuts[1:]):
            e, r = part(sub, float(x0), float(x1))
            fine = np.maximum(fine, e)
            fine_r = r if fine_r is None or r is None else np.maximum(fine_r, r)
        out[rows] = np.minimum(out[rows], fine)
        if ratio is not None:
            ratio[rows] = np.minimum(ratio[rows], fine_r)
    # where the bound is above the limit (or none), the chain's kinetic energy may be lower
    rows = np.nonzero(~(np.max(ratio, axis=1) <= 1.0) if ratio is not None else ~(out <= above))[0]
    if rows.size:
        kin = chain_kinetic_bound(robot, tgt.chain, M_a[rows], M_b[rows], dq_a[rows], dq_b[rows],
                                  tuple(m[rows] for m in motion), h[rows])
        out[rows] = np.minimum(out[rows], kin)
        if ratio is not None:
            v = speed_bound(robot, _rows(a, rows), _rows(b, rows), dq_a[rows], dq_b[rows],
                            tuple(m[rows] for m in motion), h[rows])
            ratio[rows] = np.minimum(ratio[rows], judge(kin, v, np.full(rows.size, np.inf)))
    return (out, ratio) if judge is not None else out
