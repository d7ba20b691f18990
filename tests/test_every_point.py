"""The collision limits hold at every instant of the retimed motion and at every point of the covered links.

Every claim is checked by evaluating the robot and the trajectory directly, never by calling the bound under test
(:mod:`robots.bounds`): pinocchio's frame Jacobian and mass matrix (the armature added here) at each instant, each
point of a link segment every 1 mm, the worst collision direction across the link in closed form (the largest of
``1/2 mu(u) (u . v)^2`` over unit ``u`` in the plane across the link is ``1/2 b^T (W + I / M_h)^-1 b``, ``b`` the
velocity and ``W`` the inverse effective-mass matrix in that plane: Cauchy-Schwarz), the trajectory sampled densely
around its worst place and a bounded optimiser over t there.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize_scalar

import planner
import robots

TOL = 1.0 + 1e-9


def corner(q0, d1, d2, radius, length=0.3, spacing=2e-3, arc_points=9):
    """From ``q0`` along the unit direction ``d1`` for ``length`` [rad], turning on a quarter circle of ``radius``
    [rad] into the orthogonal unit direction ``d2`` for ``length``: the lines sampled every ``spacing``, the arc at
    ``arc_points``. Returns the waypoints and the corner point."""
    d1, d2 = np.asarray(d1, float), np.asarray(d2, float)
    c = q0 + length * d1
    n = int(math.ceil((length - radius) / spacing))
    line1 = q0 + np.linspace(0.0, length - radius, n + 1)[:, None] * d1
    centre = c - radius * d1 + radius * d2
    th = np.linspace(0.0, math.pi / 2, arc_points)[1:-1]
    arc = centre + radius * (-np.cos(th)[:, None] * d2 + np.sin(th)[:, None] * d1)
    line2 = c + radius * d2 + np.linspace(0.0, length - radius, n + 1)[:, None] * d2
    return np.vstack([line1, arc, line2]), c


def _row_space(A):
    """Orthonormal rows spanning the row space of ``A`` (SVD; a direction whose singular value is below 1e-10 of the
    largest is one the joints cannot move the point in: blocked, left out)."""
    _, sv, vt = np.linalg.svd(A, full_matrices=False)
    return vt[sv > 1e-10 * max(sv.max(), 1e-300)]


class Evaluator:
    """The worst transferable energy [J] over the points of named sites and link segments (every ``step`` [m], and
    just inside each end) at configurations and joint velocities, from pinocchio directly (module docstring)."""

    def __init__(self, robot, names, step=1e-3):
        self.robot = robot
        model = pin.Model(robot.model)
        model.armature = np.zeros(robot.nq)
        self.model, self.data = model, model.createData()
        segs = {n: s for n, s in zip(robots.segment_names(robot), robot.links)}
        self.parts = []
        for name in names:
            if name in segs:
                s = segs[name]
                a, b = np.asarray(s.start, float), np.asarray(s.end, float)
                L = float(np.linalg.norm(b - a))
                xi = np.linspace(0.0, 1.0, max(int(math.ceil(L / step)), 1) + 1)
                # and just inside each end: an end on a joint's axis is where E may be largest, as a limit
                near = np.array([1e-7, 1e-6, 1e-5, 1e-4]) * step / L
                xi = np.unique(np.r_[xi, near, 1.0 - near])
                pts = a[None, :] + xi[:, None] * (b - a)[None, :]
                self.parts.append((name, model.getFrameId(s.frame), pts, (b - a) / L, True))
            else:
                site = robot.site(name)
                axis = None if site.axis is None else np.asarray(site.axis, float)
                self.parts.append((name, model.getFrameId(site.frame), np.zeros((1, 3)), axis, False))

    def __call__(self, q, qd, human_mass, speeds=None, masses=None):
        """Per name, the largest energy over its points and admissible directions at ``(q, qd)``; and into the dict
        ``speeds`` if given, per name the largest speed [m/s] of its points; into ``masses``, per name the extreme
        eigenvalues (points, 2) of the inverse reduced-mass matrix ``G M^-1 G^T + I / M_h`` at its points."""
        model, data = self.model, self.data
        M = pin.crba(model, data, q).copy()
        M = np.triu(M) + np.triu(M, 1).T + np.diag(self.robot.armature)
        Minv = np.linalg.inv(M)
        Lc = np.linalg.cholesky(Minv)
        z = np.linalg.solve(Lc, qd)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        c = 0.0 if math.isinf(human_mass) else 1.0 / human_mass
        out = {}
        for name, fid, pts, axis, segment in self.parts:
            Jf = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            R, o = data.oMf[fid].rotation, data.oMf[fid].translation
            r = pts @ R.T  # the points relative to the frame origin, world axes
            Jl, Ja = Jf[:3], Jf[3:]
            # J_p = J_lin - [r]x J_ang
            Jp = Jl[None] - np.cross(r[:, :, None], Ja[None], axis=1)
            if axis is None:  # a sphere: any direction
                P = np.eye(3)
            else:
                w = R @ axis
                e1 = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0])
                e1 /= np.linalg.norm(e1)
                P = np.column_stack([e1, np.cross(w, e1)])
            if speeds is not None:
                speeds[name] = float(np.max(np.linalg.norm(Jp @ qd, axis=1)))
            G = np.einsum("ik,nkv->niv", P.T, Jp)
            if masses is not None:
                ev = np.linalg.eigvalsh(G @ Minv @ np.swapaxes(G, 1, 2) + c * np.eye(P.shape[1]))
                masses[name] = ev[:, [0, -1]]
            if c > 0:
                bvec = G @ qd
                W = G @ Minv @ np.swapaxes(G, 1, 2) + c * np.eye(P.shape[1])
                e = 0.5 * np.einsum("ni,ni->n", bvec, np.linalg.solve(W, bvec[..., None])[..., 0])
            else:  # clamped: with M^-1 = L L^T, A = G L and z = L^-1 qdot, E = 1/2 |projection of z on A's rows|^2
                e = np.array([0.5 * np.sum((_row_space(Gi @ Lc) @ z) ** 2) for Gi in G])
            out[name] = float(np.max(e))
            del o
        return out


def worst_ratio(robot, result, names=None, rate=2000.0, around=None, width=4e-6, fine=4001):
    """Largest energy / E* over the covered names of a certified retime, every point every 1 mm, sampled at
    ``rate`` and at ``fine`` instants within ``width`` [s] of each time in ``around``, then a bounded optimiser over
    t at the five largest samples."""
    hazards = [e for e in result.certificate.of("pfl")]
    names = sorted({h.site for h in hazards}) if names is None else names
    ev = Evaluator(robot, names)
    tr = result.trajectory
    groups = {}
    for h in hazards:
        if h.site in names:
            groups.setdefault(h.human_mass, {}).setdefault(h.site, min(
                groups.get(h.human_mass, {}).get(h.site, math.inf), h.energy_budget))

    def f(t):
        q, qd = tr(np.atleast_1d(t)), tr.velocity(np.atleast_1d(t))
        out = np.zeros(q.shape[0])
        for i in range(q.shape[0]):
            for m_h, budgets in groups.items():
                e = ev(q[i], qd[i], m_h)
                out[i] = max(out[i], max(e[n] / b for n, b in budgets.items()))
        return out

    t = np.linspace(0.0, tr.duration, int(tr.duration * rate) + 1)
    for tc in (around or ()):
        t = np.r_[t, np.linspace(max(tc - width, 0.0), min(tc + width, tr.duration), fine)]
    t = np.unique(t)
    v = f(t)
    best = float(v.max())
    for k in np.argsort(v)[-5:]:
        lo, hi = t[max(k - 1, 0)], t[min(k + 1, t.size - 1)]
        if hi > lo:
            r = minimize_scalar(lambda x: -float(f(x)[0]), bounds=(lo, hi), method="bounded",
                                options={"xatol": 1e-12})
            best = max(best, -r.fun)
    return best


def corner_time(result, c):
    """The instant the trajectory is nearest the corner point ``c``."""
    tr = result.trajectory
    t = np.linspace(0.0, tr.duration, 200001)
    k = int(np.argmin(np.sum((tr(t) - c) ** 2, axis=1)))
    r = minimize_scalar(lambda x: float(np.sum((tr(np.array([x]))[0] - c) ** 2)),
                        bounds=(t[max(k - 1, 0)], t[min(k + 1, t.size - 1)]), method="bounded",
                        options={"xatol": 1e-13})
    return float(r.x)


@pytest.fixture(scope="module")
def ur5():
    return robots.ur5()


# ------------------------------------------------------------------------------- between the checked instants

def test_ur5_corner_site_c_within_its_budget_at_every_instant(ur5):
    """A corner between (e2 + e6)/sqrt 2 and (e2 - e6)/sqrt 2 rounded to 1e-8 rad: joint 6 does not move site C, so
    C moves sqrt 2 faster inside the corner, for a few nanoseconds. The certificate covers every instant, and C's
    energy stays within the forehead's budget there, sampled every 1 ps around the corner."""
    e = np.eye(6)
    d1, d2 = (e[1] + e[5]) / math.sqrt(2), (e[1] - e[5]) / math.sqrt(2)
    q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    path, c = corner(q0, d1, d2, 1e-8)
    spec = planner.SafetySpec(sites=("C",), body_region="forehead", contact="transient", limit_set="quasi-static")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = planner.retime(ur5, path, spec, gridpoints=300)
    assert res.certificate.passed
    (entry,) = res.certificate.of("pfl")
    assert entry.scope == "every instant" and entry.bound_ratio <= 1.0
    assert entry.bound_ratio >= entry.sampled_ratio and entry.gap >= 0.0
    tc = corner_time(res, c)
    worst = worst_ratio(ur5, res, ["C"], rate=4000.0, around=[tc], width=2e-8, fine=20001)
    assert worst <= TOL
    # the corner binds: C is near its budget there (the check is not vacuous)
    assert worst_ratio(ur5, res, ["C"], rate=1.0, around=[tc], width=2e-8, fine=2001) > 0.98


# ------------------------------------------------------------------------------------- every point of the links

@pytest.mark.parametrize("name, j1, j2, radius", [
    ("panda", 1, 3, 1e-8), ("panda", 0, 4, 1e-5), ("iiwa14", 1, 3, 1e-8), ("iiwa14", 2, 5, 1e-5)])
def test_seven_axis_corners_every_point_of_every_link(name, j1, j2, radius):
    """A corner of 1e-8..1e-5 rad between (e_j1 + e_j2)/sqrt 2 and (e_j1 - e_j2)/sqrt 2 on the 7-axis arms, every
    link segment covered (the default): each point of each segment, every 1 mm, within the chest's budget at
    every instant, sampled densely around the corner and optimised over t."""
    robot = robots.panda() if name == "panda" else robots.iiwa14()
    n = robot.nq
    e = np.eye(n)
    q0 = np.array([0.0, -0.6, 0.0, -2.0, 0.0, 1.6, 0.8]) if name == "panda" else np.array(
        [0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0])
    d1, d2 = (e[j1] + e[j2]) / math.sqrt(2), (e[j1] - e[j2]) / math.sqrt(2)
    path, c = corner(q0, d1, d2, radius)
    spec = planner.SafetySpec(body_region="chest", contact="transient")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = planner.retime(robot, path, spec, gridpoints=150)
    assert res.certificate.passed
    names = set(robots.segment_names(robot))
    entries = res.certificate.of("pfl")
    assert {x.site for x in entries} == names
    assert all(x.scope == "every instant" and x.bound_ratio <= 1.0 for x in entries)
    tc = corner_time(res, c)
    worst = worst_ratio(robot, res, sorted(names), rate=400.0, around=[tc], width=20 * radius + 1e-6, fine=801)
    assert worst <= TOL
    assert worst > 0.9  # some point binds


def test_default_coverage_is_every_link_segment_and_named(ur5):
    """Without sites a spec covers every link segment of the robot, and the certificate names them; the paper's
    sites A, B, C stay available by name."""
    panda = robots.panda()
    spec = planner.SafetySpec(body_region="chest", contact="transient")
    hz = planner.resolve(spec, panda)
    assert [h.site for h in hz] == list(robots.segment_names(panda))
    abc = planner.resolve(planner.SafetySpec(sites=("A", "B", "C"), body_region="chest", contact="transient"), ur5)
    assert [h.site for h in abc] == ["A", "B", "C"]
    with pytest.raises(ValueError, match="whole link segment.*mode='worst'"):
        planner.resolve(planner.SafetySpec(sites=("forearm_link",), body_region="chest", contact="transient",
                                           mode="fixed", human_position=(0.5, 0.0, 0.5)), ur5)


def test_ur5_whole_wrist_3_within_budget_where_three_sites_are_not(ur5):
    """Certified at A, B, C only, points of wrist 3 exceed the chest's budget; with the whole segment covered every
    point of it stays within, every 1 mm."""
    q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    q1 = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])
    path = np.linspace(q0, q1, 5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        abc = planner.retime(ur5, path, planner.SafetySpec(sites=("A", "B", "C"), body_region="chest",
                                                           contact="transient"), gridpoints=200)
        seg = planner.retime(ur5, path, planner.SafetySpec(sites=("wrist_3_link",), body_region="chest",
                                                           contact="transient"), gridpoints=200)
    chest = next(iter(seg.certificate.of("pfl")))
    ev = Evaluator(ur5, ["wrist_3_link"])
    t = np.linspace(0.0, abc.duration, 801)
    over = max(ev(q, qd, chest.human_mass)["wrist_3_link"] for q, qd in zip(abc.trajectory(t),
                                                                           abc.trajectory.velocity(t)))
    assert over / chest.energy_budget > 1.05
    assert seg.certificate.passed
    assert worst_ratio(ur5, seg, ["wrist_3_link"], rate=1000.0) <= TOL


# ------------------------------------------------------------------------- the bound against dense evaluation

def _split(ts, rows):
    return robots.TargetStates(ts.target, ts.G0[rows], ts.G1[rows], ts.J0[rows], ts.J1[rows], ts.rotation[rows])


@pytest.mark.parametrize("name, human_mass, seed", [("ur5", 4.4, 0), ("ur5", math.inf, 1), ("panda", 40.0, 2),
                                                    ("panda", math.inf, 3), ("iiwa14", 40.0, 4),
                                                    ("iiwa14", math.inf, 5)])
def test_bound_between_sparse_instants_covers_the_dense_worst(name, human_mass, seed):
    """At 25 instants of a plain time-optimal trajectory (intervals of 50-150 ms, far sparser than a certificate's),
    every link segment's bound over each interval is at least the worst energy found in it by evaluating the robot
    at 24 instants inside (and a bounded optimiser over t at its worst one), every point every 1 mm, free and clamped;
    at the instants themselves the exact worst (robots.worst_energy) agrees with that evaluation; the speed bound and
    the reduced mass's growth likewise."""
    robot = getattr(robots, name)()
    rng = np.random.default_rng(seed)
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    mid, span = 0.5 * (lo + hi), np.minimum(hi - lo, 2 * math.pi)
    path = mid + (rng.uniform(-0.3, 0.3, size=(3, robot.nq)) * span)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tr = planner.time_optimal(robot, path, gridpoints=80)
    t = np.linspace(0.0, tr.duration, 25)
    q, qd = tr(t), tr.velocity(t)
    states = robots.joint_states(robot, q)
    Minv = states.inverse_mass_matrix
    M = np.linalg.inv(Minv)
    pieces = planner.pieces.trajectory_pieces(tr)
    motion = pieces.interval_motion(t)
    h = np.diff(t)
    names = list(robots.segment_names(robot))
    ev = Evaluator(robot, names)
    inside = [np.linspace(t[i], t[i + 1], 26)[1:-1] for i in range(h.size)]
    dense = {n: np.zeros(h.size) for n in names}
    fastest = {n: np.zeros(h.size) for n in names}
    # the mass growth: per interval the largest ratio of the heaviest (lightest) direction's reduced mass inside it to
    # that at its start, over the points (a direction fixed in the link's frame is one of the plane's, so the claim
    # per direction bounds these two)
    start = [None] * h.size
    grew = {n: np.zeros(h.size) for n in names}
    for i, ti in enumerate(inside):
        mt = {}
        ev(q[i], qd[i], human_mass, None, mt)
        start[i] = mt
        for qq, vv in zip(tr(ti), tr.velocity(ti)):
            sp, ms = {}, {}
            e = ev(qq, vv, human_mass, sp, ms)
            for n in names:
                dense[n][i] = max(dense[n][i], e[n])
                fastest[n][i] = max(fastest[n][i], sp[n])
                a, b = start[i][n], ms[n]  # an infinite mass at the start (0) bounds nothing to check
                with np.errstate(divide="ignore", invalid="ignore"):
                    r = np.where(a > 0, a / np.where(b > 0, b, 0.0), 0.0)
                grew[n][i] = max(grew[n][i], float(np.max(r)))
    at = [ev(qq, vv, human_mass) for qq, vv in zip(q, qd)]
    for n in names:
        tgt = robots.target(robot, n)
        ts = robots.target_states(robot, states, tgt)
        exact = robots.worst_energy(robot, ts, Minv, qd, human_mass)[0]
        independent = np.array([a[n] for a in at])
        assert np.all(independent <= exact * (1 + 1e-9) + 1e-15)  # 1 mm points never above the exact worst
        assert np.allclose(independent, exact, rtol=2e-3, atol=1e-12 * max(exact.max(), 1e-30)), (n, np.max(np.abs(independent - exact) / np.maximum(exact, 1e-300)), int(np.argmax(np.abs(independent - exact) / np.maximum(exact, 1e-300))))
        rows = np.arange(h.size)
        bound = robots.energy_bound(robot, _split(ts, rows), _split(ts, rows + 1), Minv[:-1], Minv[1:], M[:-1],
                                    M[1:], qd[:-1], qd[1:], exact[:-1], exact[1:], motion, h, human_mass)
        assert np.all(np.isfinite(bound)), n
        assert np.all(dense[n] <= bound * (1 + 1e-9)), (n, np.max(dense[n] / bound))
        speed = robots.speed_bound(robot, _split(ts, rows), _split(ts, rows + 1), qd[:-1], qd[1:], motion, h)
        assert np.all(fastest[n] <= speed * (1 + 1e-9)), (n, np.max(fastest[n] / speed))
        shared = robots.bounds.shared_terms(robot, Minv[:-1], M[:-1], M[1:], motion, h)
        growth = robots.bounds.mass_growth(robot, _split(ts, rows), _split(ts, rows + 1), Minv[:-1], Minv[1:], M[1:],
                                           qd[:-1], qd[1:], motion, h, human_mass, shared=shared)
        assert np.all(grew[n] <= growth * (1 + 1e-9)), (n, np.max(grew[n] / growth))
        # its worst interval, optimised over t
        i = int(np.argmax(dense[n] / np.maximum(bound, 1e-300)))
        r = minimize_scalar(lambda x: -ev(tr(np.array([x]))[0], tr.velocity(np.array([x]))[0], human_mass)[n],
                            bounds=(t[i], t[i + 1]), method="bounded", options={"xatol": 1e-10})
        assert -r.fun <= bound[i] * (1 + 1e-9)


# ------------------------------------------------------------------------------------------------ damped tissue

def damped_worst(robot, names, hazard_limits, q, qd, step=1e-3, directions=360):
    """The largest ``v / v_max(mu)`` over the points of the named targets (every ``step`` [m]) and the admissible
    directions (``directions`` on the circle across a link, a Fibonacci sphere of ``4 directions`` for a site without
    an axis, then an optimiser over the angle at the worst point), from pinocchio directly; ``v_max`` the damped
    model's (:meth:`vsensor.DampedLimit.max_speed`). ``hazard_limits``: per name a list of (limit, M_h)."""
    ev = Evaluator(robot, names, step)
    model, data = ev.model, ev.data
    M = pin.crba(model, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T + np.diag(robot.armature)
    Minv = np.linalg.inv(M)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    best = 0.0
    for name, fid, pts, axis, segment in ev.parts:
        Jf = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        R = data.oMf[fid].rotation
        Jp = Jf[:3][None] - np.cross((pts @ R.T)[:, :, None], Jf[3:][None], axis=1)
        if axis is None:
            k = np.arange(4 * directions) + 0.5
            z = 1 - 2 * k / k.size
            ph = math.pi * (1 + 5 ** 0.5) * k
            U = np.column_stack([np.sqrt(1 - z * z) * np.cos(ph), np.sqrt(1 - z * z) * np.sin(ph), z])
        else:
            w = R @ axis
            e1 = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(w, e1)
            ph = np.linspace(0.0, 2 * math.pi, directions, endpoint=False)
            U = np.cos(ph)[:, None] * e1 + np.sin(ph)[:, None] * e2
        v = Jp @ qd                                   # (p, 3)
        n = v @ U.T                                   # (p, d)
        W = np.einsum("pav,vw,pbw->pab", Jp, Minv, Jp)  # (p, 3, 3)
        inv = np.einsum("da,pab,db->pd", U, W, U)
        for lim, m_h in hazard_limits[name]:
            c = 0.0 if math.isinf(m_h) else 1.0 / m_h
            moving = n > 1e-12
            mu = 1.0 / np.maximum(inv + c, 1e-300)
            r = np.zeros(n.shape)
            r[moving] = n[moving] / lim.max_speed(mu[moving])
            i, j = np.unravel_index(int(np.argmax(r)), r.shape)
            best = max(best, float(r[i, j]))
            if axis is not None and r[i, j] > 0:  # the angle optimised at the worst point
                def neg(a, i=i):
                    u = math.cos(a) * e1 + math.sin(a) * e2
                    nn = float(u @ v[i])
                    if nn <= 1e-12:
                        return 0.0
                    return -nn / float(lim.max_speed(1.0 / max(float(u @ W[i] @ u) + c, 1e-300)))
                dph = 2 * math.pi / directions
                opt = minimize_scalar(neg, bounds=(ph[j] - dph, ph[j] + dph), method="bounded",
                                      options={"xatol": 1e-10})
                best = max(best, -float(opt.fun))
    return best


def _damped_limits(result):
    out = {}
    con = next(c for c in result.constraints if c.kind == "pfl")
    for k, hz in enumerate(con.hazards):
        out.setdefault(hz.site, []).append((planner.pfl.damped_limit_of(hz.contact, hz.force_limit, hz.pressure_limit),
                                            hz.human_mass))
    return out


@pytest.mark.parametrize("case", ["corner C, forehead free", "wrist segments, hand clamped"])
def test_damped_within_its_speed_limit_at_every_instant_point_and_direction(ur5, case):
    """Damped tissue (d = 3 s/m): the certificate bounds the speed ratio v / v_max(mu) between the checked instants
    and over every direction, and the damped model evaluated directly (every point every 1 mm, 360 directions and an
    optimiser over the angle, 1 kHz and densely around the worst instants) stays within the largest safe speed.
    The UR5 corner of the undamped case (site C, forehead, free) and a line covering wrist 2 and wrist 3 whole
    (hand, clamped)."""
    if case.startswith("corner"):
        e = np.eye(6)
        path, c = corner(np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0]), (e[1] + e[5]) / math.sqrt(2),
                         (e[1] - e[5]) / math.sqrt(2), 1e-8)
        spec = planner.SafetySpec(sites=("C",), body_region="forehead", contact="transient",
                                  limit_set="quasi-static", damping=3.0)
        grid = 300
    else:
        path = np.linspace([0.0, -1.2, 1.5, -1.9, -1.57, 0.0], [1.2, -0.9, 1.1, -1.8, -1.2, 0.9], 5)
        spec = planner.SafetySpec(sites=("wrist_2_link", "wrist_3_link"), body_region="hand", contact="quasi-static",
                                  damping=3.0)
        c, grid = None, 100
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = planner.retime(ur5, path, spec, gridpoints=grid)
    assert res.certificate.passed
    entries = res.certificate.of("pfl")
    assert all(x.scope == "every instant" and x.speed_ratio <= x.bound_ratio <= 1.0 for x in entries)
    limits = _damped_limits(res)
    names = sorted(limits)
    tr = res.trajectory

    def worst_at(times, step):
        return np.array([damped_worst(ur5, names, limits, qq, vv, step=step)
                         for qq, vv in zip(tr(times), tr.velocity(times))])

    t = np.linspace(0.0, tr.duration, int(tr.duration * 1000.0) + 1)
    coarse = worst_at(t, 1e-2)
    around = [t[k] for k in np.argsort(coarse)[-3:]] + ([corner_time(res, c)] if c is not None else [])
    worst = float(coarse.max())
    for tc in around:
        width = 2e-8 if c is not None and tc == around[-1] else 1e-3
        tt = np.linspace(max(tc - width, 0.0), min(tc + width, tr.duration), 41)
        fine = worst_at(tt, 1e-3)
        worst = max(worst, float(fine.max()))
        k = int(np.argmax(fine))
        lo, hi = tt[max(k - 1, 0)], tt[min(k + 1, tt.size - 1)]
        r = minimize_scalar(lambda x: -float(worst_at(np.array([x]), 1e-3)[0]), bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-12})
        worst = max(worst, -float(r.fun))
    assert worst <= TOL
    assert worst > 0.95  # the damped limit binds (the check is not vacuous)
