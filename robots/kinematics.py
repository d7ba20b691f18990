"""Site kinematics along a joint path and the effective mass of the robot at a contact site.

The effective mass of the robot at a point in a unit direction ``u`` (Khatib 1995) is

    m(u) = 1 / (u^T J M^-1 J^T u)   [kg],

``J`` (3 x n) the linear Jacobian of the site point in the world frame (pinocchio
``LOCAL_WORLD_ALIGNED``), ``M`` the joint-space mass matrix including the motor reflected inertia
(``model.armature`` on its diagonal). Per configuration, ``M^-1`` (pinocchio ``computeMinverse``) and
the joint Jacobians (``computeJointJacobians``) are computed once and shared by every site: a site's
Jacobian is the world-frame spatial Jacobian of its supporting joints shifted to the site point,
``J_p = J_lin - [p]x J_ang``; the rest is vectorised over grid points and sites.

Collision direction modes (``u`` is always perpendicular to the link axis for a cylinder or edge site,
which can only be hit radially; a sphere site can be hit along any direction):

``"velocity"``
    along the site's velocity component perpendicular to the link axis;
``"worst"`` (default, conservative)
    the ``u`` that maximises the energy the robot can transfer, 1/2 mu(u) (u . v)^2, with
    mu = m M_h / (m + M_h). With ``u = P w`` (``P`` an orthonormal basis of the admissible plane),
    (u . v)^2 mu(u) = (w . b)^2 / (w^T C w), b = P^T v, C = P^T (J M^-1 J^T + I/M_h) P: a generalised
    eigenproblem with a rank-one left side, solved in closed form by ``w = C^-1 b`` (maximum
    ``b^T C^-1 b``, Cauchy-Schwarz in the C metric). No grid search;
``"fixed"``
    a world direction, or the direction from the site to a human position, given by the user
    (projected onto the admissible plane).

If the site does not move across its axis (``b = 0``) the ``velocity`` and ``worst`` directions are
undefined; the direction of largest effective mass in the admissible plane is used (normal speed 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin

from . import _checks
from .model import Robot

MODES = ("worst", "velocity", "fixed")

_DEGENERATE = 1e-20  # |b|^2 / |v|^2 below which a site is taken as not moving across its axis


@dataclass(frozen=True, eq=False)
class SiteKinematics:
    """Kinematics of contact sites along a joint path; N grid points, S sites.

    Attributes
    ----------
    sites : tuple of str
        Site names, in the order of axis 1 of every array.
    mode : str
        Direction mode used (``"worst"``, ``"velocity"`` or ``"fixed"``).
    human_mass : float
        Effective mass of the human body part M_h [kg] used by ``"worst"`` (``inf`` = constrained).
    position : numpy.ndarray, shape (N, S, 3)
        Site points [m] in the world frame.
    velocity : numpy.ndarray, shape (N, S, 3)
        Site velocity per unit path speed, J q' [m per unit of s] (multiply by ds/dt for m/s).
    axis : numpy.ndarray, shape (N, S, 3)
        Unit link axis in the world frame (zeros for sphere sites).
    direction : numpy.ndarray, shape (N, S, 3)
        Unit collision direction u in the world frame.
    normal_speed : numpy.ndarray, shape (N, S)
        u . J q' [m per unit of s]; >= 0 for ``"worst"`` and ``"velocity"``, may be negative (moving
        away) for ``"fixed"``.
    effective_mass : numpy.ndarray, shape (N, S)
        Robot effective mass m(u) [kg] along ``direction``.
    """

    sites: tuple
    mode: str
    human_mass: float
    position: np.ndarray
    velocity: np.ndarray
    axis: np.ndarray
    direction: np.ndarray
    normal_speed: np.ndarray
    effective_mass: np.ndarray

    @property
    def reduced_mass(self) -> np.ndarray:
        """Two-body reduced mass mu = m M_h / (m + M_h) [kg], shape (N, S)."""
        return 1.0 / (1.0 / self.effective_mass + 1.0 / self.human_mass)

    @property
    def energy(self) -> np.ndarray:
        """Transferable energy per unit path speed squared, 1/2 mu (u . J q')^2 [J per (unit of s/s)^2]."""
        return 0.5 * self.reduced_mass * self.normal_speed**2

    def index(self, site: str) -> int:
        """Column of ``site`` in the arrays."""
        try:
            return self.sites.index(site)
        except ValueError:
            raise ValueError(f"site {site!r} not in {self.sites}") from None


def _site_list(robot: Robot, sites):
    if sites is None:
        names = tuple(robot.sites)
        if not names:
            raise ValueError(f"robot {robot.name!r} has no sites; add some with robots.add_sites or sample_sites")
    elif isinstance(sites, str):
        names = (sites,)
    else:
        names = tuple(s.name if hasattr(s, "name") else s for s in sites)
        if not names:
            raise ValueError("sites must name at least one site")
    return tuple(robot.site(n) for n in names)


def _support_mask(model: pin.Model, joint: int) -> np.ndarray:
    mask = np.zeros(model.nv, dtype=bool)
    for j in model.supports[joint][1:]:
        iv = model.joints[j].idx_v
        mask[iv:iv + model.joints[j].nv] = True
    return mask


@lru_cache(maxsize=32)
def _site_layout(robot: Robot, names: tuple):
    """Per-robot constants of a site list: supporting joints, local points and axes, joint masks.

    Cached per (robot, sites): robots are immutable records (``eq=False``: hashed by identity)."""
    model = robot.model
    sites = [robot.site(n) for n in names]
    frames = [model.frames[robot.frame_id(s.frame)] for s in sites]
    parents = sorted({f.parentJoint for f in frames})
    slot = {j: i for i, j in enumerate(parents)}
    par = np.array([slot[f.parentJoint] for f in frames])
    local_p = np.array([f.placement.translation for f in frames])  # (S,3) in the parent joint frame
    local_a = np.array([f.placement.rotation @ s.axis if s.axis is not None else np.zeros(3)
                        for f, s in zip(frames, sites)])
    mask = np.array([_support_mask(model, f.parentJoint) for f in frames])  # (S,nv)
    for arr in (par, local_p, local_a, mask):
        arr.flags.writeable = False  # shared by every call through the cache
    return parents, par, local_p, local_a, mask


def _site_arrays(robot: Robot, q: np.ndarray, sites):
    """Per configuration: site points (N,S,3), world link axes (N,S,3), pinocchio's world-frame joint
    Jacobian (N,6,nv) with each site's joint mask (S,nv), and the symmetric M^-1 (N,nv,nv)."""
    model, data = robot.model, robot.data
    n_pts, nv = q.shape[0], model.nv
    parents, par, local_p, local_a, mask = _site_layout(robot, tuple(s.name for s in sites))
    Jw = np.empty((n_pts, 6, nv))
    Minv = np.empty((n_pts, nv, nv))
    H = np.empty((n_pts, len(parents), 4, 4))
    oMi = data.oMi
    minv = pin.computeMinverse
    shape_j, shape_m = (6, nv), (nv, nv)
    for k in range(n_pts):
        # computeMinverse fills data.oMi and the world joint Jacobian data.J on its way (see _local_arrays)
        Minv[k] = minv(model, data, q[k]).reshape(shape_m)
        Jw[k] = data.J.reshape(shape_j)
        for i, j in enumerate(parents):
            H[k, i] = oMi[j].homogeneous
    R, t = H[..., :3, :3], H[..., :3, 3]
    Minv = np.triu(Minv) + np.swapaxes(np.triu(Minv, 1), 1, 2)
    Rs = R[:, par]  # (N,S,3,3)
    pos = (Rs @ local_p[:, :, None])[..., 0] + t[:, par]
    axis = (Rs @ local_a[:, :, None])[..., 0]
    return pos, axis, Jw, mask, Minv


def _cross(a, b):
    """Cross product over the last axis (broadcast); ``np.cross`` is several times slower on small axes."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _projected_jacobian(Jw, pos, mask, P):
    """Site Jacobians projected on the directions P: ``G = P^T J_site``, shape (N, S, k, nv).

    ``J_site = (J_lin - [p]x J_ang) diag(mask)`` is the linear Jacobian of the site point ``p`` from the
    world-frame spatial Jacobian ``Jw`` (N, 6, nv) of pinocchio, restricted to the joints that move the
    site's link (``mask`` (S, nv)). Since ``a^T [p]x = (p x a)^T``, ``P^T J_site = [P^T, (p x P)^T] Jw``:
    one batched (S k x 6) @ (6 x nv) product per configuration, shared by every site.
    """
    n_pts, n_sites, _, k = P.shape
    Pt = np.swapaxes(P, -1, -2)  # (N,S,k,3)
    rows = np.concatenate([Pt, _cross(pos[:, :, None, :], Pt)], axis=-1)  # (N,S,k,6)
    G = (rows.reshape(n_pts, n_sites * k, 6) @ Jw).reshape(n_pts, n_sites, k, -1)
    return G * mask[None, :, None, :]


def _site_velocity(Jw, pos, mask, dq):
    """Site velocities J_site dq (N, S, 3) from the shared world Jacobian, without forming J_site."""
    twist = Jw @ (mask[None, :, :] * dq[:, None, :]).swapaxes(1, 2)  # (N,6,S): per-site masked joint rates
    lin, ang = twist[:, :3, :].swapaxes(1, 2), twist[:, 3:, :].swapaxes(1, 2)  # (N,S,3)
    return lin - _cross(pos, ang)


def _plane_basis(axis: np.ndarray) -> np.ndarray:
    """Orthonormal basis (..., 3, 2) of the plane perpendicular to unit ``axis`` (..., 3)."""
    ref = np.zeros_like(axis)
    use_y = np.abs(axis[..., 0]) > 0.9
    ref[..., 0] = ~use_y
    ref[..., 1] = use_y
    e1 = np.cross(axis, ref)
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    e2 = np.cross(axis, e1)
    return np.stack([e1, e2], axis=-1)


def _largest_mass_direction(B: np.ndarray) -> np.ndarray:
    """Unit w minimising w^T B w (largest effective mass) for symmetric B (..., k, k)."""
    _, vecs = _eigh2(B) if B.shape[-1] == 2 else np.linalg.eigh(B)
    return vecs[..., :, 0]


def _eigh2(C: np.ndarray):
    """Closed-form eigen-decomposition of symmetric 2x2 matrices (..., 2, 2): ascending values, vectors."""
    a, b, c = C[..., 0, 0], C[..., 0, 1], C[..., 1, 1]
    half_tr, half_diff = 0.5 * (a + c), 0.5 * (a - c)
    r = np.hypot(half_diff, b)
    lam = np.stack([half_tr - r, half_tr + r], axis=-1)
    theta = 0.5 * np.arctan2(2 * b, a - c)  # angle of the eigenvector of the larger eigenvalue
    ct, st = np.cos(theta), np.sin(theta)
    V = np.empty(C.shape)
    V[..., 0, 1], V[..., 1, 1] = ct, st
    V[..., 0, 0], V[..., 1, 0] = -st, ct
    return lam, V


def _psd_solve(C: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Minimum-norm solution of C w = b for symmetric positive semi-definite C (..., k, k).

    C is singular when the site is moved by fewer joints than the plane has dimensions (e.g. a point on
    the shoulder, moved by joint 1 only, with M_h = inf); b then lies in the range of C (b = P^T J q')."""
    if C.shape[-1] == 2:
        lam, V = _eigh2(C)
    else:
        lam, V = np.linalg.eigh(C)
    tol = 1e-12 * np.max(np.abs(lam), axis=-1, keepdims=True)
    inv = np.where(lam > tol, 1.0 / np.where(lam > tol, lam, 1.0), 0.0)
    return np.einsum("...ij,...j,...kj,...k->...i", V, inv, V, b)


def _solve2(C: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve 2x2 symmetric PSD systems C w = b (..., 2, 2) in closed form; minimum-norm where singular."""
    a, o, c = C[..., 0, 0], C[..., 0, 1], C[..., 1, 1]
    det = a * c - o * o
    ok = det > 1e-12 * (a + c) ** 2
    safe = np.where(ok, det, 1.0)
    w = np.stack([(c * b[..., 0] - o * b[..., 1]) / safe, (a * b[..., 1] - o * b[..., 0]) / safe], axis=-1)
    if not ok.all():
        w[~ok] = _psd_solve(C[~ok], b[~ok])
    return w


def _choose(P, G, Minv, v, mode, human_mass, target):
    """Collision directions for one group of sites with admissible-plane bases P (N, S, 3, k).

    G = P^T J (N, S, k, nv) is the site Jacobian in plane coordinates, so B = G M^-1 G^T (k x k) is
    the inverse operational-space inertia restricted to the plane. Returns the unit directions u
    (N, S, 3), their plane coordinates w (N, S, k) and B."""
    n_pts, n_sites, k, nv = G.shape
    GM = (G.reshape(n_pts, n_sites * k, nv) @ Minv).reshape(G.shape)  # one batched product per grid point
    if k == 2:  # the common case (cylinder sites): three products, symmetric 2x2 (a batched matmul is slower)
        b00, b01 = np.sum(GM[..., 0, :] * G[..., 0, :], -1), np.sum(GM[..., 0, :] * G[..., 1, :], -1)
        b11 = np.sum(GM[..., 1, :] * G[..., 1, :], -1)
        B = np.stack([np.stack([b00, b01], -1), np.stack([b01, b11], -1)], -2)
    else:
        B = GM @ np.swapaxes(G, -1, -2)
    Pt = np.swapaxes(P, -1, -2)
    b = (Pt @ (target if mode == "fixed" else v)[..., None])[..., 0]
    bb = np.sum(b * b, axis=-1)
    if mode == "fixed":
        degenerate = bb <= _DEGENERATE  # target is unit: the direction is (nearly) along the axis
    else:  # no motion across the axis, relative to the site's speed (scale-free)
        degenerate = (bb <= _DEGENERATE * np.sum(v * v, axis=-1)) | (bb == 0)
    if mode == "worst":
        C = B + np.eye(k) / human_mass
        w = _solve2(C, b) if k == 2 else _psd_solve(C, b)
    else:
        w = b.copy()
    if degenerate.any():
        w[degenerate] = _largest_mass_direction(B[degenerate])
    w /= np.linalg.norm(w, axis=-1, keepdims=True)
    w = np.where((np.sum(w * b, axis=-1) < 0)[..., None], -w, w)  # face the motion (or the target)
    u = (P @ w[..., None])[..., 0]
    return u, w, B


def _path_inputs(robot: Robot, q_path, dq_ds, human_mass):
    """Checked (human_mass, q (N, nq), dq (N, nq)) of the path functions."""
    human_mass = _checks.positive("human_mass", human_mass, allow_inf=True)
    q = _checks.configurations(robot, q_path, "q_path")
    dq = _checks.configurations(robot, dq_ds, "dq_ds")
    if dq.shape != q.shape:
        raise ValueError(f"dq_ds must have the shape of q_path {q.shape}, got {dq.shape}")
    return human_mass, q, dq


def site_kinematics(robot: Robot, q_path, dq_ds, sites=None, mode: str = "worst", human_mass: float = math.inf,
                    direction=None, human_position=None) -> SiteKinematics:
    """Positions, velocities, collision directions and effective masses of sites along a joint path.

    Parameters
    ----------
    robot : Robot
    q_path : array_like, shape (N, nq)
        Joint configurations [rad] at the grid points of the path q(s).
    dq_ds : array_like, shape (N, nq)
        Path tangent dq/ds [rad per unit of s] at the same points.
    sites : sequence of str, optional
        Site names; default: all sites of the robot, in insertion order.
    mode : {"worst", "velocity", "fixed"}
        How the collision direction is chosen (module docstring); ``"worst"`` is the conservative default.
    human_mass : float
        Effective mass M_h [kg] of the human body part, used by ``"worst"``; ``inf`` (default) for a
        constrained contact.
    direction : array_like, shape (3,) or (N, 3) or (N, S, 3), optional
        ``"fixed"`` mode: collision direction in the world frame (need not be unit; projected
        perpendicular to the link axis for cylinder and edge sites).
    human_position : array_like, shape (3,), optional
        ``"fixed"`` mode, instead of ``direction``: a point [m] in the world; u points from the site
        towards it (projected as above).

    Returns
    -------
    SiteKinematics
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(map(repr, MODES))}, got {mode!r}")
    human_mass, q, dq = _path_inputs(robot, q_path, dq_ds, human_mass)
    site_objs = _site_list(robot, sites)
    n_pts, n_sites = q.shape[0], len(site_objs)
    target = None
    if mode == "fixed":
        if (direction is None) == (human_position is None):
            raise ValueError("mode 'fixed' needs exactly one of direction= or human_position=")
    elif direction is not None or human_position is not None:
        raise ValueError(f"direction= and human_position= are only used with mode='fixed', got mode={mode!r}")

    pos, axis, Jw, mask, Minv = _site_arrays(robot, q, site_objs)
    v = _site_velocity(Jw, pos, mask, dq)  # J q', (N,S,3)

    if mode == "fixed":
        if direction is not None:
            d = _checks.array("direction", direction)
            if d.shape in ((3,), (n_pts, 3)):
                d = np.broadcast_to(d.reshape(-1, 1, 3) if d.ndim == 2 else d, (n_pts, n_sites, 3))
            elif d.shape != (n_pts, n_sites, 3):
                raise ValueError(f"direction must have shape (3,), ({n_pts}, 3) or ({n_pts}, {n_sites}, 3), "
                                 f"got {d.shape}")
            if np.any(np.linalg.norm(d, axis=-1) == 0):
                raise ValueError("direction must be non-zero")
            target = np.array(d, dtype=float)
        else:
            h = _checks.array("human_position", human_position, (3,))
            target = h - pos
        target = target / np.maximum(np.linalg.norm(target, axis=-1, keepdims=True), 1e-300)

    u = np.empty_like(pos)
    mass = np.empty((n_pts, n_sites))
    has_axis = np.array([s.axis is not None for s in site_objs])
    for group, sel in ((True, has_axis), (False, ~has_axis)):
        if not sel.any():
            continue
        if sel.all():
            sel = slice(None)
        if group:
            P = _plane_basis(axis[:, sel])
        else:
            P = np.broadcast_to(np.eye(3), pos[:, sel].shape[:2] + (3, 3))
        G = _projected_jacobian(Jw, pos[:, sel], mask[sel], P)
        u_g, w, B = _choose(P, G, Minv, v[:, sel], mode, human_mass, None if target is None else target[:, sel])
        u[:, sel] = u_g
        wBw = np.sum(w * (B @ w[..., None])[..., 0], axis=-1)
        with np.errstate(divide="ignore"):
            mass[:, sel] = 1.0 / wBw
    return SiteKinematics(sites=tuple(s.name for s in site_objs), mode=mode, human_mass=human_mass,
                          position=pos, velocity=v, axis=axis, direction=u,
                          normal_speed=np.sum(u * v, axis=-1), effective_mass=mass)


def site_jacobians(robot: Robot, q_path, sites=None):
    """World positions, link axes and linear Jacobians of sites, and M^-1, along a joint path.

    For callers that need the site geometry itself (distances to a person, directions of their own
    choosing): one pinocchio pass per configuration shared by every site, as :func:`site_kinematics`.

    Parameters
    ----------
    robot : Robot
    q_path : array_like, shape (N, nq)
        Joint configurations [rad].
    sites : sequence of str, optional
        Site names; default all sites of the robot.

    Returns
    -------
    position : numpy.ndarray, shape (N, S, 3)
        Site points [m], world frame.
    axis : numpy.ndarray, shape (N, S, 3)
        Unit link axes, world frame (zeros for sphere sites).
    jacobian : numpy.ndarray, shape (N, S, 3, nv)
        Linear Jacobians of the site points, world frame (``LOCAL_WORLD_ALIGNED``) [m/rad].
    inverse_mass_matrix : numpy.ndarray, shape (N, nv, nv)
        Symmetric M^-1 (armature included).
    """
    q = _checks.configurations(robot, q_path, "q_path")
    pos, axis, Jw, mask, Minv = _site_arrays(robot, q, _site_list(robot, sites))
    eye = np.broadcast_to(np.eye(3), pos.shape + (3,))
    return pos, axis, _projected_jacobian(Jw, pos, mask, eye), Minv


@lru_cache(maxsize=32)
def _local_layout(robot: Robot, names: tuple):
    """Per-robot constants for :func:`site_energy`, cached per (robot, sites).

    Returns the sites' parent joints and, per group of sites with a k-dimensional admissible plane
    (k = 2 for cylinder and edge sites, 3 for spheres), the group's site columns (ordered by parent
    joint) and, per parent joint, the block of those sites it carries with the constant rows that turn
    the joint's LOCAL spatial Jacobian (6 x nv) into site quantities in the parent joint frame:
    ``[e^T, (p x e)^T]`` for the plane basis vectors ``e`` (the point velocity ``v = lin + ang x p``
    projected on ``e``), then, for cylinder sites, the same for the link axis.
    """
    model = robot.model
    sites = [robot.site(n) for n in names]
    frames = [model.frames[robot.frame_id(s.frame)] for s in sites]
    parents = tuple(sorted({f.parentJoint for f in frames}))
    slot_of = {j: i for i, j in enumerate(parents)}
    groups = []
    for k in (2, 3):
        # the group's sites, ordered by parent joint so that each joint's rows form one block
        cols = sorted((i for i, s in enumerate(sites) if (s.axis is not None) == (k == 2)),
                      key=lambda i: (slot_of[frames[i].parentJoint], i))
        if not cols:
            continue
        blocks, start = [], 0
        for slot, joint in enumerate(parents):
            mine = [i for i in cols if frames[i].parentJoint == joint]
            if not mine:
                continue
            plane, along = [], []
            for i in mine:
                f, site = frames[i], sites[i]
                p = f.placement.translation
                if k == 2:
                    a = f.placement.rotation @ site.axis
                    E = _plane_basis(a[None])[0].T  # (2,3) rows e1, e2
                    along.append(np.r_[a, np.cross(p, a)])
                else:
                    E = np.eye(3)
                plane.extend(np.c_[E, np.cross(p, E)])
            rows = np.array(plane + along)  # (n k + n_axis, 6): plane rows first
            blocks.append((slot, start, start + len(mine), rows))
            start += len(mine)
        groups.append((np.array(cols), k, tuple(blocks)))
    return parents, tuple(groups)


def _local_arrays(robot: Robot, q: np.ndarray, parents: tuple):
    """Per configuration: each parent joint's LOCAL spatial Jacobian (len(parents), N, 6, nv) and the
    symmetric M^-1 (N, nv, nv), from one pinocchio pass per configuration shared by every site.

    ``computeMinverse`` (the ABA-based inverse) fills ``data.oMi`` and the world joint Jacobian
    ``data.J`` in its first forward pass (pinocchio ``algorithm/aba.hxx``, ComputeMinverseForwardStep1),
    so ``getJointJacobian`` reads the Jacobians without a second kinematics pass;
    ``tests/test_robots_kinematics.py`` checks the result against ``site_kinematics``."""
    model, data = robot.model, robot.data
    n_pts, nv = q.shape[0], model.nv
    Jl = np.empty((len(parents), n_pts, 6, nv))
    Minv = np.empty((n_pts, nv, nv))
    minv, get, LOCAL = pin.computeMinverse, pin.getJointJacobian, pin.LOCAL
    if nv == 1:  # pinocchio returns 1-d arrays for one dof
        for k, qk in enumerate(q):
            Minv[k] = minv(model, data, qk).reshape(1, 1)
            for i, j in enumerate(parents):
                Jl[i, k] = get(model, data, j, LOCAL).reshape(6, 1)
    elif len(parents) == 1:
        (j0,), (J0,) = parents, Jl
        for k, qk in enumerate(q):
            Minv[k] = minv(model, data, qk)
            J0[k] = get(model, data, j0, LOCAL)
    elif len(parents) == 2:
        (j0, j1), (J0, J1) = parents, Jl
        for k, qk in enumerate(q):
            Minv[k] = minv(model, data, qk)
            J0[k] = get(model, data, j0, LOCAL)
            J1[k] = get(model, data, j1, LOCAL)
    else:
        slots = tuple(zip(parents, Jl))
        for k, qk in enumerate(q):
            Minv[k] = minv(model, data, qk)
            for j, Ji in slots:
                Ji[k] = get(model, data, j, LOCAL)
    iu, ju = np.triu_indices(nv, 1)
    Minv[:, ju, iu] = Minv[:, iu, ju]  # computeMinverse fills the upper triangle only
    return Jl, Minv


def _plane_energy(G, A, dq, Minv, k, mode, human_mass):
    """Normal speed and effective mass (N, n) of n sites from their plane Jacobians ``G = P^T J``
    (N, n k, nv, rows site-major) and, for cylinders, axis Jacobians ``A = a^T J`` (N, n, nv)."""
    n_pts, nv = dq.shape
    n = G.shape[1] // k
    b = (G @ dq[:, :, None]).reshape(n_pts, n, k)  # P^T J q'
    GM = (G @ Minv).reshape(n_pts, n, k, nv)
    Gs = G.reshape(n_pts, n, k, nv)
    bb = np.sum(b * b, axis=-1)
    if k == 3:  # spheres: any direction; B is 3x3
        B = np.einsum("nsiv,nsjv->nsij", GM, Gs)
        w = _psd_solve(B + np.eye(3) / human_mass, b) if mode == "worst" else b.copy()
        degenerate = bb == 0
        if degenerate.any():
            w[degenerate] = _largest_mass_direction(B[degenerate])
        w /= np.linalg.norm(w, axis=-1, keepdims=True)
        wBw = np.einsum("nsi,nsij,nsj->ns", w, B, w)
        with np.errstate(divide="ignore"):
            return np.abs(np.sum(w * b, axis=-1)), 1.0 / wBw
    # B = P^T J M^-1 J^T P (symmetric 2x2) and C = B + I/M_h, by components
    B00 = np.einsum("nsv,nsv->ns", GM[:, :, 0], Gs[:, :, 0])
    B01 = np.einsum("nsv,nsv->ns", GM[:, :, 0], Gs[:, :, 1])
    B11 = np.einsum("nsv,nsv->ns", GM[:, :, 1], Gs[:, :, 1])
    b0, b1 = b[..., 0], b[..., 1]
    axial = (A @ dq[:, :, None])[..., 0]
    # no motion across the axis, relative to the site's speed (as site_kinematics)
    degenerate = (bb <= _DEGENERATE * (bb + axial**2)) | (bb == 0)
    special = degenerate.copy()
    if mode == "worst":
        c = 1.0 / human_mass
        c00, c11 = B00 + c, B11 + c
        det = c00 * c11 - B01 * B01
        special |= ~(det > 1e-12 * (c00 + c11) ** 2)  # singular C: minimum-norm solve below
        w0, w1 = c11 * b0 - B01 * b1, c00 * b1 - B01 * b0  # det * C^-1 b (det > 0)
    else:
        w0, w1 = b0.copy(), b1.copy()
    if special.any():
        Bs = np.stack([np.stack([B00[special], B01[special]], -1), np.stack([B01[special], B11[special]], -1)], -2)
        ws = _psd_solve(Bs + np.eye(2) / human_mass, b[special]) if mode == "worst" else b[special]
        deg = degenerate[special]
        if deg.any():
            ws[deg] = _largest_mass_direction(Bs[deg])
        w0[special], w1[special] = ws[:, 0], ws[:, 1]
    norm = np.hypot(w0, w1)
    w0, w1 = w0 / norm, w1 / norm
    wBw = w0 * w0 * B00 + 2.0 * w0 * w1 * B01 + w1 * w1 * B11
    with np.errstate(divide="ignore"):
        return np.abs(w0 * b0 + w1 * b1), 1.0 / wBw  # w faces the motion: |u . v|


def site_energy(robot: Robot, q_path, dq_ds, sites=None, mode: str = "worst", human_mass: float = math.inf):
    """Normal speed and effective mass of sites along a joint path: what the transferable energy needs.

    The same numbers as :func:`site_kinematics` (``normal_speed``, ``effective_mass``) for the
    ``"worst"`` and ``"velocity"`` modes, which do not depend on where the robot is in the world: they
    are computed in each site's parent-joint frame, where the admissible plane is constant, so no world
    placement is formed. About twice as fast; the planner's hot path. For ``"fixed"`` directions, or to
    get positions and directions, use :func:`site_kinematics`.

    Parameters
    ----------
    robot : Robot
    q_path, dq_ds : array_like, shape (N, nq)
        Joint configurations [rad] and path tangents dq/ds [rad per unit of s] (or joint velocities
        [rad/s], then the speeds are in m/s).
    sites : sequence of str, optional
        Site names; default all sites of the robot.
    mode : {"worst", "velocity"}
    human_mass : float
        M_h [kg] used by ``"worst"``; ``inf`` (default) for a constrained contact.

    Returns
    -------
    normal_speed : numpy.ndarray, shape (N, S)
        u . J q' >= 0 [m per unit of s].
    effective_mass : numpy.ndarray, shape (N, S)
        m(u) [kg].
    """
    if mode not in ("worst", "velocity"):
        raise ValueError(f"mode must be 'worst' or 'velocity' (use site_kinematics for 'fixed'), got {mode!r}")
    human_mass, q, dq = _path_inputs(robot, q_path, dq_ds, human_mass)
    names = tuple(s.name for s in _site_list(robot, sites))
    parents, groups = _local_layout(robot, names)
    Jl, Minv = _local_arrays(robot, q, parents)
    n_pts, nv = q.shape[0], robot.model.nv
    normal_speed, mass = np.empty((n_pts, len(names))), np.empty((n_pts, len(names)))
    for cols, k, blocks in groups:
        n_g = cols.size
        G = np.empty((n_pts, n_g * k, nv))  # P^T J_site, rows site-major, sites grouped by parent joint
        A = np.empty((n_pts, n_g if k == 2 else 0, nv))  # a^T J_site along the link axis (cylinders)
        for slot, start, stop, rows in blocks:  # per parent joint, one product for all the sites it carries
            n = stop - start
            np.matmul(rows[:n * k], Jl[slot], out=G[:, start * k:stop * k])
            if k == 2:
                np.matmul(rows[n * k:], Jl[slot], out=A[:, start:stop])
        normal_speed[:, cols], mass[:, cols] = _plane_energy(G, A, dq, Minv, k, mode, human_mass)
    return normal_speed, mass


def effective_mass(robot: Robot, q, site, direction) -> float:
    """Effective mass [kg] of the robot at ``site`` along ``direction`` in configuration ``q``.

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (nq,)
        Joint configuration [rad].
    site : str
        Site name (a key of ``robot.sites``).
    direction : array_like, shape (3,)
        Unit collision direction in the world frame (used as given, not projected).

    Returns
    -------
    float
        m = 1 / (u^T J M^-1 J^T u) [kg]; ``inf`` if the direction is blocked (u outside the range of J).
    """
    q = _checks.array("q", q, finite=False)
    if q.ndim != 1:
        raise ValueError(f"q must have shape ({robot.model.nq},), got shape {q.shape}")
    q = _checks.configurations(robot, q)
    u = _checks.unit_vector("direction", direction)
    pos, _, Jw, mask, Minv = _site_arrays(robot, q, _site_list(robot, [site]))
    g = _projected_jacobian(Jw, pos, mask, u.reshape(1, 1, 3, 1))[0, 0, 0]
    val = float(g @ Minv[0] @ g)
    return math.inf if val <= 0 else 1.0 / val
