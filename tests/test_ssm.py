"""Tests of speed and separation monitoring combined with PFL (planner.ssm, issue 7).

The reference quantities are computed independently of planner.ssm: the clause 5.5.4 distance written
out term by term, a time-stepping simulation of the braking approach, pinocchio's ``crba`` and
``computeFrameJacobian`` for the site Jacobians and effective masses, and brute-force nearest points.
"""

import csv
import math
import os

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import planner
import robots
from planner import ssm
from planner import MARGIN
from vsensor_cli import main as cli

Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
Q1 = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])
SPEC = planner.SafetySpec(sites=["A", "B", "C"], body_region="forehead", contact="transient", limit_set="quasi-static")
GRID = 200
DENSE_PER_INTERVAL = 20  # twice the certificate's
#: A fast-sensor model (for tests where the conservative defaults would forbid all motion)
FAST = ssm.SeparationModel(reaction_time=0.1, deceleration=2.0, intrusion_distance=0.2, sensor_uncertainty=0.05,
                           robot_uncertainty=0.01)
MODELS = (ssm.DEFAULT_SEPARATION, FAST)


def clause_distance(v, m):
    """ISO/TS 15066 clause 5.5.4, constant deceleration: S_h + S_r + S_s + C + Z_d + Z_r."""
    t_s = v / m.deceleration
    s_h = m.human_speed * (m.reaction_time + t_s)
    s_r = v * m.reaction_time
    s_s = v * v / (2.0 * m.deceleration)
    return s_h + s_r + s_s + m.intrusion_distance + m.sensor_uncertainty + m.robot_uncertainty


def simulate_contact_speed(v, d, m, dt=1e-5):
    """Robot speed when the gap closes, by explicit time stepping (robot reacts, then brakes; person walks)."""
    gap = d - m.intrusion_distance - m.sensor_uncertainty - m.robot_uncertainty
    t, speed = 0.0, v
    while True:
        if gap <= 0:
            return speed
        if speed <= 0:
            return 0.0
        a = 0.0 if t < m.reaction_time else m.deceleration
        new = max(speed - a * dt, 0.0)
        gap -= 0.5 * (speed + new) * dt + m.human_speed * dt
        speed, t = new, t + dt


# ------------------------------------------------------------------------------------------- model

@pytest.mark.parametrize("m", MODELS)
def test_allowed_speed_is_clause_5_5_4_without_pfl(m):
    v = np.linspace(0.0, 3.0, 61)[1:]
    d = clause_distance(v, m)
    np.testing.assert_allclose(ssm.allowed_speed(d, 0.0, m), v, rtol=1e-12)
    np.testing.assert_allclose(ssm.protective_distance(v, 0.0, m), d, rtol=1e-12)
    # inside the smallest protective distance (S_p at v = 0) pure SSM allows nothing
    assert ssm.allowed_speed(clause_distance(0.0, m) * (1 - 1e-9), 0.0, m) == 0.0


def test_defaults_are_the_documented_values():
    m = ssm.SeparationModel()
    assert (m.human_speed, m.reaction_time, m.deceleration) == (1.6, 0.7, 1.0)
    assert (m.intrusion_distance, m.sensor_uncertainty, m.robot_uncertainty) == (1.2, 0.1, 0.02)
    # 1.6 m/s walking, 0.7 s reaction, 1 m/s^2: S_p(0.5 m/s) by hand
    s_p = 1.6 * (0.7 + 0.5) + 0.5 * 0.7 + 0.125 + 1.2 + 0.1 + 0.02
    assert ssm.protective_distance(0.5) == pytest.approx(s_p, rel=1e-12)
    assert ssm.allowed_speed(s_p) == pytest.approx(0.5, rel=1e-12)


def test_intrusion_distance_iso_13855():
    assert ssm.intrusion_distance(0.0) == pytest.approx(1.2)
    assert ssm.intrusion_distance(0.5) == pytest.approx(1.0)
    assert ssm.intrusion_distance(1.0) == pytest.approx(0.85)  # 1200 - 400 = 800 mm, not less than 850 mm
    with pytest.raises(ValueError, match="1.5"):
        ssm.intrusion_distance(1.5)


@settings(max_examples=150, deadline=None)
@given(d1=st.floats(0.0, 8.0), d2=st.floats(0.0, 8.0), vp=st.floats(0.0, 2.0), vp2=st.floats(0.0, 2.0),
       fast=st.booleans())
def test_allowed_speed_monotone_and_at_least_pfl(d1, d2, vp, vp2, fast):
    m = FAST if fast else ssm.DEFAULT_SEPARATION
    lo, hi = sorted((d1, d2))
    a, b = ssm.allowed_speed(lo, vp, m), ssm.allowed_speed(hi, vp, m)
    assert vp <= a <= b + 1e-15
    p_lo, p_hi = sorted((vp, vp2))
    assert ssm.allowed_speed(hi, p_lo, m) <= ssm.allowed_speed(hi, p_hi, m) + 1e-15


@pytest.mark.parametrize("m", MODELS)
@pytest.mark.parametrize("vp", [0.0, 0.05, 0.3, 1.0])
def test_allowed_speed_limits(m, vp):
    # as d shrinks it is v_PFL: exactly so inside C + Z + (v_PFL + v_h) T_r
    inner = m.intrusion_distance + m.sensor_uncertainty + m.robot_uncertainty + (vp + m.human_speed) * m.reaction_time
    d = np.linspace(0.0, inner, 50)
    np.testing.assert_allclose(ssm.allowed_speed(d, vp, m), vp, atol=1e-12)
    # beyond it the speed grows, and without PFL it is the pure SSM limit
    assert ssm.allowed_speed(inner + 0.5, vp, m) > vp
    if vp == 0:
        far = np.linspace(inner + 0.01, 6.0, 40)
        v = ssm.allowed_speed(far, separation=m)
        assert np.all(v > 0)
        np.testing.assert_allclose(clause_distance(v, m), far, rtol=1e-12)


@settings(max_examples=60, deadline=None)
@given(d=st.floats(0.0, 6.0), vp=st.floats(0.0, 1.5), fast=st.booleans())
def test_allowed_speed_reaches_the_person_at_the_pfl_speed(d, vp, fast):
    """Braking as modelled from v_allow(d), the robot reaches the person at exactly v_PFL (when v_allow > v_PFL)."""
    m = FAST if fast else ssm.DEFAULT_SEPARATION
    v = ssm.allowed_speed(d, vp, m)
    vc = ssm.contact_speed(v, d, m)
    assert vc <= vp + 1e-9
    if v > vp + 1e-6:
        assert vc == pytest.approx(vp, abs=1e-9)
        assert ssm.contact_speed(v * 1.01, d, m) > vp  # any faster and the contact is too fast
        assert ssm.protective_distance(v, vp, m) == pytest.approx(d, rel=1e-9)


@pytest.mark.parametrize("v,d,vp", [(0.8, 2.9, 0.0), (1.2, 3.0, 0.25), (0.5, 1.0, 0.2), (2.0, 6.0, 0.1)])
def test_contact_speed_matches_time_stepping(v, d, vp):
    m = FAST if d < 2 else ssm.DEFAULT_SEPARATION
    assert ssm.contact_speed(v, d, m) == pytest.approx(simulate_contact_speed(v, d, m), abs=2e-4)
    va = ssm.allowed_speed(d, vp, m)
    assert simulate_contact_speed(va, d, m) <= vp + 2e-4


def test_measured_stopping_data():
    a = 1.5
    dense = np.linspace(0.0, 3.0, 3001)
    table = ssm.StoppingData(dense, dense / a, dense**2 / (2 * a))
    m_tab = ssm.SeparationModel(stopping=table)
    m_exact = ssm.SeparationModel(deceleration=a)
    d = np.linspace(0.0, 7.0, 300)
    for vp in (0.0, 0.2):
        exact, tab = ssm.allowed_speed(d, vp, m_exact), ssm.allowed_speed(d, vp, m_tab)
        np.testing.assert_allclose(tab, np.minimum(exact, 3.0), atol=2e-4)
    # chord of the convex S_s(v): the table never allows more than the exact braking (v_PFL = 0)
    assert np.all(ssm.allowed_speed(d, 0.0, m_tab) <= ssm.allowed_speed(d, 0.0, m_exact) + 1e-12)
    # a coarse measured table: the allowed speed solves S_p(v) = d on the interpolated tables
    coarse = ssm.SeparationModel(stopping=ssm.StoppingData([0.25, 0.5, 1.0], [0.2, 0.3, 0.45], [0.03, 0.08, 0.25]))
    for dd, vp in ((2.6, 0.0), (2.9, 0.1), (3.5, 0.2), (3.5, 0.25), (3.5, 0.5)):
        v = ssm.allowed_speed(dd, vp, coarse)
        assert vp < v < 1.0
        assert ssm.protective_distance(v, vp, coarse) == pytest.approx(dd, rel=1e-12)
        w = ssm.contact_speed(v, dd, coarse)
        if vp in (0.0, 0.25, 0.5):  # a measured speed: the contact is exactly at v_PFL
            assert w == pytest.approx(vp, abs=1e-9)
        else:  # between measured speeds the remaining stop from v_PFL is not credited beyond the knot below
            assert w <= vp + 1e-12
    # so v_PFL between two measured speeds buys no more than the measured speed below it
    assert ssm.allowed_speed(3.5, 0.2, coarse) < ssm.allowed_speed(3.5, 0.25, coarse)
    assert ssm.allowed_speed(2.9, 0.1, coarse) == pytest.approx(ssm.allowed_speed(2.9, 0.0, coarse), rel=1e-12)
    assert ssm.allowed_speed(50.0, 0.0, coarse) == 1.0  # never beyond the largest measured speed
    with pytest.raises(ValueError, match="1.5"):
        ssm.protective_distance(1.5, 0.0, coarse)


def test_bad_model_input():
    with pytest.raises(ValueError, match=r"reaction_time.*-0\.1"):
        ssm.SeparationModel(reaction_time=-0.1)
    with pytest.raises(ValueError, match="deceleration"):
        ssm.SeparationModel(deceleration=0.0)
    with pytest.raises(ValueError, match="human_speed.*nan"):
        ssm.SeparationModel(human_speed=float("nan"))
    with pytest.raises(ValueError, match="distance.*NaN"):
        ssm.allowed_speed([1.0, float("nan")])
    with pytest.raises(ValueError, match="-0.5"):
        ssm.allowed_speed(-0.5)
    with pytest.raises(ValueError, match="pfl_speed"):
        ssm.allowed_speed(1.0, -0.1)
    with pytest.raises(ValueError, match=r"time must not decrease"):
        ssm.StoppingData([0.5, 1.0], [0.3, 0.2], [0.1, 0.2])
    with pytest.raises(ValueError, match=r"time must be >= 0, got -0\.2"):
        ssm.StoppingData([0.5, 1.0], [-0.2, 0.2], [0.1, 0.2])
    with pytest.raises(ValueError, match="strictly increasing"):
        ssm.StoppingData([0.5, 0.5], [0.2, 0.3], [0.1, 0.2])
    with pytest.raises(ValueError, match="SeparationModel"):
        ssm.allowed_speed(1.0, 0.0, separation={"reaction_time": 0.1})


# ------------------------------------------------------------------------------------------- zones

@pytest.mark.parametrize("zone", [ssm.PointZone([0.3, -0.2, 0.5]),
                                  ssm.BoxZone([-0.5, -0.2, 0.0], [0.1, 0.4, 1.8]),
                                  ssm.CapsuleZone([0.2, 0.1, 0.0], [0.4, 0.1, 1.7], 0.25)])
def test_zone_nearest_point_brute_force(zone):
    rng = np.random.default_rng(3)
    queries = rng.uniform(-2.0, 2.0, (40, 3))
    if isinstance(zone, ssm.PointZone):
        members = zone.position[None]
    elif isinstance(zone, ssm.BoxZone):
        members = rng.uniform(zone.lower, zone.upper, (200000, 3))
    else:
        t = rng.uniform(0, 1, 200000)[:, None]
        r = zone.radius * rng.uniform(0, 1, 200000) ** (1 / 3)
        u = rng.normal(size=(200000, 3))
        members = zone.start + t * (zone.end - zone.start) + u / np.linalg.norm(u, axis=1, keepdims=True) * r[:, None]
    near = zone.nearest(queries)
    d_zone = np.linalg.norm(near - queries, axis=1)
    d_brute = np.min(np.linalg.norm(members[None, :, :] - queries[:, None, :], axis=2), axis=1)
    assert np.all(d_zone <= d_brute + 1e-12)          # nothing in the zone is closer
    assert np.all(d_brute - d_zone <= 0.05)           # and the sampled zone gets close to it
    inside = members[:5]
    np.testing.assert_allclose(zone.nearest(inside), inside)  # points of the zone are their own nearest


def test_zone_bad_input():
    with pytest.raises(ValueError, match="position.*nan"):
        ssm.PointZone([0.0, float("nan"), 1.0])
    with pytest.raises(ValueError, match="lower"):
        ssm.BoxZone([0, 0, 1], [1, 1, 0])
    with pytest.raises(ValueError, match="radius"):
        ssm.CapsuleZone([0, 0, 0], [0, 0, 1], -0.1)


# ---------------------------------------------------------------------------------- independent kinematics

def site_state(robot, q, qd, site_name):
    """Site point, velocity, J M^-1 J^T (3x3) and world link axis from pinocchio crba and
    computeFrameJacobian, per row of q."""
    model = robot.model
    data = model.createData()
    site = robot.sites[site_name]
    fid = model.getFrameId(site.frame)
    n = q.shape[0]
    M, J = np.empty((n, model.nv, model.nv)), np.empty((n, 3, model.nv))
    pos, R = np.empty((n, 3)), np.empty((n, 3, 3))
    for k in range(n):  # pinocchio per sample; the linear algebra below is batched over the samples
        M[k] = pin.crba(model, data, q[k])
        J[k] = pin.computeFrameJacobian(model, data, q[k], fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        placement = pin.updateFramePlacement(model, data, fid)
        pos[k] = placement.translation
        R[k] = placement.rotation
    M = np.triu(M) + np.swapaxes(np.triu(M, 1), 1, 2)
    vel = np.einsum("nij,nj->ni", J, np.asarray(qd, float))
    lam = J @ np.linalg.solve(M, np.swapaxes(J, 1, 2))
    axis = np.zeros((n, 3))
    if site.axis is not None:
        a = R @ site.axis
        axis = a / np.linalg.norm(a, axis=1, keepdims=True)
    return pos, vel, lam, axis


def independent_allowed(d, vp, m):
    """v_allow from the clause-5.5.4-style condition, solved as a quadratic the way numpy.roots does it (the
    eigenvalues of the companion matrix), batched over the points."""
    d, vp = np.broadcast_arrays(np.asarray(d, float), np.asarray(vp, float))
    D = np.maximum(d.ravel() - m.intrusion_distance - m.sensor_uncertainty - m.robot_uncertainty, 0.0)
    vpi = vp.ravel()
    a, vh, tr = m.deceleration, m.human_speed, m.reaction_time
    # (v + vh) tr + (v^2 - vp^2)/(2a) + vh (v - vp)/a - D = 0, coefficients p0 v^2 + p1 v + p2
    p0, p1, p2 = 1 / (2 * a), tr + vh / a, vh * tr - vpi**2 / (2 * a) - vh * vpi / a - D
    companion = np.zeros((D.size, 2, 2))
    companion[:, 0, 0], companion[:, 0, 1], companion[:, 1, 0] = -p1 / p0, -p2 / p0, 1.0
    roots = np.linalg.eigvals(companion)
    return np.maximum(vpi, np.max(roots.real, axis=1)).reshape(d.shape)


def independent_pfl_speed(lam, n, spec, robot, site, inv_m=None):
    """sqrt(2 E*/mu) along n (or for the inverse mass ``inv_m``) with the site's budgets (planner.resolve: E*)."""
    hz = [h for h in planner.resolve(spec, robot) if h.site == site]
    if inv_m is None:
        inv_m = np.einsum("...i,...ij,...j->...", n, lam, n)
    return np.min([np.sqrt(2 * (1 - MARGIN) * h.energy_budget * (inv_m + 1 / h.human_mass)) for h in hz], axis=0)


def independent_ratios(robot, traj, t, zone, m, pfl=True):
    """Per site of SPEC, closing speed / v_allow (t.size,) of ``traj`` at the times ``t`` against ``zone``, from the
    site states, the independent v_PFL and the independent v_allow (0 where not closing)."""
    q, qd = traj(t), traj.velocity(t)
    out = {}
    for site in SPEC.sites:
        pos, vel, lam, axis = site_state(robot, q, qd, site)
        diff = zone.nearest(pos) - pos
        dist = np.linalg.norm(diff, axis=1)
        n = diff / dist[:, None]
        closing = np.sum(n * vel, axis=1)
        vp = independent_pfl_closing(lam, n, vel, axis, SPEC, robot, site) if pfl else np.zeros(t.size)
        va = independent_allowed(np.maximum(dist - robot.sites[site].impactor.radius, 0.0), vp, m)
        out[site] = np.where(closing > 0, closing / va, 0.0)
    return out


def independent_pfl_closing(lam, n, vel, axis, spec, robot, site):
    """The PFL-safe speed as a closing speed: min of the point model along n and the link model (n projected
    across the link axis, normalised, as the planner's fixed mode), per row."""
    vp_n = independent_pfl_speed(lam, n, spec, robot, site)
    u = n - np.sum(n * axis, axis=-1, keepdims=True) * axis
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    vp_u = independent_pfl_speed(lam, u, spec, robot, site)
    closing, normal = np.sum(n * vel, axis=-1), np.sum(u * vel, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        link = np.where((normal > 0) & (closing > 0), vp_u * closing / normal, np.inf)
    return np.minimum(vp_n, link)


@pytest.fixture(scope="module")
def robot():
    return robots.ur5()


@pytest.fixture(scope="module")
def waypoints(robot):
    return robots.cartesian_line(robot, Q0, Q1, n=50).q


def operator(distance, regions=None):
    """A standing operator (capsule, floor to 1.7 m, radius 0.2 m) ``distance`` from the paper path's sites."""
    y = -0.69 - 0.2 - distance  # the sites reach y = -0.69 m on the paper path
    return ssm.CapsuleZone([-0.3, y, 0.0], [-0.3, y, 1.7], 0.2, body_region=regions, name="operator")


# ---------------------------------------------------------------------------------------- online

@pytest.fixture(scope="module")
def many_sites(robot):
    r = robots.sample_sites(robot, spacing=0.09)
    return r, planner.SafetySpec(sites=list(r.sites)[:20], body_region="forehead", contact="transient",
                                 limit_set="quasi-static")


def test_override_is_one_when_nobody_is_near(robot):
    qd = np.array([1.0, -0.8, 0.6, 0.5, -0.4, 0.3])
    far = np.array([[30.0, 0.0, 1.0], [0.0, -25.0, 0.5], [-20.0, 20.0, 1.7]])
    assert ssm.speed_override(robot, Q0, qd, far, SPEC) == 1.0
    assert ssm.speed_override(robot, Q0, qd, far, SPEC, pfl=False) == 1.0
    assert ssm.speed_override(robot, Q0, qd, np.empty((0, 3)), SPEC) == 1.0
    assert ssm.speed_override(robot, Q0, np.zeros(6), [[-0.3, -0.1, 0.45]], SPEC) == 1.0  # standing still


@pytest.mark.parametrize("seed", range(8))
def test_override_keeps_every_pair_within_allowed_speed(many_sites, seed):
    robot, spec = many_sites
    if seed in (4, 5):  # clamped contact (M_h = inf): v_PFL may vanish along blocked directions
        spec = planner.SafetySpec(sites=spec.sites, body_region="hand", contact="quasi-static")
    if seed >= 6:  # several exposed body regions: the smallest v_PFL over them
        spec = planner.SafetySpec(sites=spec.sites, body_region=("forehead", "hand", "chest"), contact="transient",
                                  limit_set="quasi-static")
    rng = np.random.default_rng(seed)
    q = Q0 + rng.uniform(-1.0, 1.0, 6)
    qd = rng.uniform(-2.0, 2.0, 6)
    pts = rng.uniform(-1.5, 1.5, (50, 3))
    m = FAST if seed % 2 else ssm.DEFAULT_SEPARATION
    for pfl in (True, False):
        k = ssm.speed_override(robot, q, qd, pts, spec, m, pfl=pfl)
        assert 0.0 <= k <= 1.0
        worst = 0.0
        for site in spec.sites:
            pos, vel, lam, axis = (a[0] for a in site_state(robot, q[None], qd[None], site))
            diff = pts - pos
            dist = np.linalg.norm(diff, axis=1)
            n = diff / dist[:, None]
            closing = n @ vel
            vp = independent_pfl_closing(lam, n, vel, axis, spec, robot, site) if pfl else np.zeros(len(pts))
            va = independent_allowed(np.maximum(dist - robot.sites[site].impactor.radius, 0.0), vp, m)
            assert np.all(k * closing <= va * (1 + 1e-9) + 1e-12), (site, pfl)
            with np.errstate(divide="ignore", invalid="ignore"):
                worst = max(worst, np.max(np.where(closing > 0, closing / va, 0.0)))
        if worst > 1:
            assert k == pytest.approx(1.0 / worst, rel=1e-9)  # tight: the binding pair is at v_allow exactly
        else:
            assert k == 1.0


def test_override_zero_inside_protective_distance_without_pfl(robot):
    qd = 0.5 * (Q1 - Q0)
    pos, vel, lam, axis = (a[0] for a in site_state(robot, Q0[None], qd[None], "C"))
    m = ssm.DEFAULT_SEPARATION
    u = vel / np.linalg.norm(vel)
    inside = clause_distance(0.0, m) - 0.1 + robot.sites["C"].impactor.radius  # within S_p even at zero speed
    person = pos + inside * u  # straight ahead of site C
    assert ssm.speed_override(robot, Q0, qd, [person], SPEC, pfl=False) == 0.0
    # with PFL the robot may still close in at the PFL-safe speed of that contact
    k = ssm.speed_override(robot, Q0, qd, [person], SPEC)
    vp = independent_pfl_closing(lam, u, vel, axis, SPEC, robot, "C")
    assert 0 < k < 1
    assert k * np.linalg.norm(vel) <= vp * (1 + 1e-9)
    assert vp < independent_pfl_speed(lam, u, SPEC, robot, "C")  # the link model is the stricter one here
    # a person on a site: the whole speed counts, the largest effective mass over all directions
    k_on = ssm.speed_override(robot, Q0, qd, [pos], SPEC)
    lam_min = np.linalg.eigvalsh(lam)[0]
    assert 0 < k_on * np.linalg.norm(vel) <= independent_pfl_speed(None, None, SPEC, robot, "C", lam_min) * (1 + 1e-9)


def test_override_bad_input(robot):
    qd = np.ones(6)
    with pytest.raises(ValueError, match=r"human_points must be finite, got nan at index \(1, 2\)"):
        ssm.speed_override(robot, Q0, qd, [[1.0, 0.0, 0.0], [0.0, 1.0, float("nan")]], SPEC)
    with pytest.raises(ValueError, match="human_points must have shape"):
        ssm.speed_override(robot, Q0, qd, [[1.0, 0.0]], SPEC)
    with pytest.raises(ValueError, match="qd must be finite"):
        ssm.speed_override(robot, Q0, [0, 0, float("inf"), 0, 0, 0], [[1.0, 0.0, 0.0]], SPEC)
    with pytest.raises(ValueError, match="shape"):
        ssm.speed_override(robot, Q0[:5], qd, [[1.0, 0.0, 0.0]], SPEC)
    with pytest.raises(ValueError, match="SafetySpec"):
        ssm.speed_override(robot, Q0, qd, [[1.0, 0.0, 0.0]], {"sites": ["A"]})


# ---------------------------------------------------------------------------------------- offline

_RESULTS = {}


def _retime(robot, waypoints, distance, pfl=True, m=ssm.DEFAULT_SEPARATION):
    key = (distance, pfl, m)
    if key not in _RESULTS:
        _RESULTS[key] = ssm.retime(robot, waypoints, SPEC, [operator(distance)], separation=m, pfl=pfl,
                                   gridpoints=GRID)
    return _RESULTS[key]


@pytest.mark.parametrize("distance,pfl,fast", [(0.3, True, False), (3.0, True, False), (0.6, False, True)])
def test_offline_retime_never_exceeds_allowed_speed(robot, waypoints, distance, pfl, fast):
    m = FAST if fast else ssm.DEFAULT_SEPARATION
    res = _retime(robot, waypoints, distance, pfl, m)
    assert res.certificate.passed
    assert res.kinematic_duration <= res.duration
    traj = res.trajectory
    t_grid = traj.times
    frac = np.arange(DENSE_PER_INTERVAL) / DENSE_PER_INTERVAL
    t = np.unique(np.r_[(t_grid[:-1, None] + np.diff(t_grid)[:, None] * frac).ravel(),
                        np.arange(0.0, traj.duration, 5e-4), traj.duration])
    zone = operator(distance)
    worst = 0.0
    for site, ratio in independent_ratios(robot, traj, t, zone, m, pfl).items():
        i = int(np.argmax(ratio))
        assert ratio[i] <= 1.0 + 1e-6, f"site {site}: {ratio[i]:.8f} x v_allow at t = {t[i]:.4f} s"
        worst = max(worst, ratio[i])
    # the distance bound is active somewhere (the check can fail); the bound between the checked instants slows the
    # motion a little where it does not prove them (0.3 % of the speed here, measured)
    assert worst > 0.995
    rep = max(res.certificate.zones, key=lambda r: r.speed_ratio)
    assert rep.speed_ratio == pytest.approx(worst, abs=1e-3)
    if pfl:
        assert all(max(r.force_ratio, r.pressure_ratio) <= 1.0 for r in res.certificate.zones)
        assert max(r.force_ratio for r in res.certificate.zones) > 0.98  # a contact near the PFL limit


def test_distance_buys_speed(robot, waypoints):
    near, far = _retime(robot, waypoints, 0.3), _retime(robot, waypoints, 3.0)
    assert far.duration < near.duration
    # far away the person does not limit the motion: kinematic time optimum
    very_far = ssm.retime(robot, waypoints, SPEC, operator(8.0), gridpoints=GRID)
    joint_limits_only = planner.retime(robot, waypoints, planner.JointLimitConstraint(robot), gridpoints=GRID)
    assert very_far.duration == pytest.approx(joint_limits_only.duration, rel=1e-9)
    assert very_far.duration == pytest.approx(very_far.kinematic_duration, rel=1e-4)
    # SSM+PFL is never slower than SSM only (same zone, same model)
    assert _retime(robot, waypoints, 0.6, True, FAST).duration <= _retime(robot, waypoints, 0.6, False, FAST).duration


def test_ssm_only_inside_protective_distance_cannot_move(robot, waypoints):
    with pytest.raises(ValueError, match="cannot certify.*operator"):
        ssm.retime(robot, waypoints, SPEC, [operator(0.3)], pfl=False, gridpoints=GRID)


def test_box_zone_and_own_regions(robot, waypoints):
    box = ssm.BoxZone([-0.6, -1.6, 0.0], [0.0, -1.2, 1.0], body_region=["hand", "upper_arm"], name="bench")
    res = ssm.retime(robot, waypoints, SPEC, [box, operator(1.5)], gridpoints=GRID)
    assert res.certificate.passed
    assert {r.zone for r in res.certificate.zones} == {"bench", "operator"}
    assert all(r.speed_ratio <= 1 + 1e-9 for r in res.certificate.zones)


def test_certify_never_takes_a_non_finite_state_as_safe(robot, waypoints, monkeypatch):
    """A NaN closing speed at one sample (a state the model cannot judge) is never certified: it raises."""
    res = _retime(robot, waypoints, 3.0)
    offline = __import__("planner.ssm.offline", fromlist=["_evaluate"])
    real = offline._evaluate

    def poisoned(*args, **kwargs):
        out = real(*args, **kwargs)
        for _, ap, _, _ in out:
            ap["closing"][len(ap["closing"]) // 2, 0] = np.nan
        return out

    monkeypatch.setattr(offline, "_evaluate", poisoned)
    with pytest.raises(ValueError, match="NaN"):
        ssm.certify(robot, res.trajectory, SPEC, [operator(3.0)])


def test_offline_bad_input(robot, waypoints):
    with pytest.raises(ValueError, match="zones"):
        ssm.retime(robot, waypoints, SPEC, [], gridpoints=GRID)
    with pytest.raises(ValueError, match="zones must be"):
        ssm.retime(robot, waypoints, SPEC, [(0.0, 0.0, 1.0)], gridpoints=GRID)
    with pytest.raises(ValueError, match="gridpoints"):
        ssm.retime(robot, waypoints, SPEC, operator(1.0), gridpoints=2)


# -------------------------------------------------------------------------------------- CLI replay

@pytest.fixture(scope="module")
def replay_files(tmp_path_factory, robot):
    d = tmp_path_factory.mktemp("replay")
    path = robots.cartesian_line(robot, Q0, Q1, n=20).q
    traj = planner.time_optimal(robot, path, gridpoints=100)
    # 50 Hz samples whose interpolation keeps the joint limits (TOPP-RA keeps them at its grid points only)
    out = planner.sample_output(robot, traj, [planner.JointLimitConstraint(robot)], 50.0)
    names = list(robot.joint_names)
    with open(d / "traj.csv", "w") as fh:
        fh.write(",".join(["t"] + names + [f"qd_{n}" for n in names] + [f"qdd_{n}" for n in names]) + "\n")
        for k in range(out.t.size):
            fh.write(",".join(repr(float(v)) for v in np.r_[out.t[k], out.q[k], out.qd[k], out.qdd[k]]) + "\n")
    with open(d / "human.csv", "w") as fh:  # a person walking towards the path from -y, two points
        fh.write("t,x0,y0,z0,x1,y1,z1\n")
        for ti in np.arange(0.0, 3.0, 0.05):
            y = -0.5 - (2.0 - 1.0 * min(ti, 1.5))
            fh.write(f"{ti:.3f},-0.3,{y:.4f},1.0,-0.3,{y:.4f},0.4\n")
    return d, traj


PAPER = ["--sites", "A,B,C", "--contact", "transient", "--limits", "quasi-static"]


def test_cli_replay(replay_files, robot, capsys):
    d, traj = replay_files
    out = d / "out"
    assert cli.main(["replay", str(d / "traj.csv"), str(d / "human.csv"), *PAPER, "--out-dir", str(out)]) == 0
    text = capsys.readouterr().out
    assert "override: min" in text
    with open(out / "override.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "tau", "override", "target", "allowed"]
    data = np.array(rows[1:], float)
    t, tau, k, target, allowed = data.T
    np.testing.assert_allclose(np.diff(t), 1 / 500, rtol=1e-6)
    assert np.all((k >= 0) & (k <= 1)) and k.min() < 0.9 and k[0] == 1.0
    np.testing.assert_allclose(np.diff(tau)[:-1], k[:-2] / 500, atol=1e-9)  # the trajectory advances at k
    assert np.all(k <= allowed * (1 + 1e-9)) and np.all(target <= allowed * (1 + 1e-12))
    # the bound at every tick is the library's override at that state of the interpolated samples
    from planner import interpolate_samples
    from vsensor_cli.io import read_human_track, read_samples

    track = read_human_track(d / "human.csv")
    written = read_samples(d / "traj.csv")
    spline, _ = interpolate_samples(written.t, written.q, written.qd, written.qdd)
    for i in range(0, t.size, 97):
        expect = ssm.speed_override(robot, spline(tau[i]), spline(tau[i], 1), track.at(t[i]), SPEC)
        assert allowed[i] == pytest.approx(expect, rel=1e-9)
    assert os.path.getsize(out / "override.png") > 1000


def test_cli_replay_not_finished_exits_1(replay_files, robot, tmp_path, capsys):
    """A person standing next to the path for good, SSM only: the override stops the robot, the replay ends at
    its stated cut-off, says NOT finished and exits 1."""
    d, traj = replay_files
    human = tmp_path / "stay.csv"
    human.write_text("t,x,y,z\n0.0,-0.3,-0.8,0.6\n")
    code = cli.main(["replay", str(d / "traj.csv"), str(human), *PAPER, "--ssm-only", "--rate", "100",
                     "--out-dir", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code == 1 and "NOT finished" in out
    T = float(np.loadtxt(d / "traj.csv", delimiter=",", skiprows=1)[-1, 0])  # the written trajectory's duration
    cutoff = float(out.split("the cut-off: ")[1].split(" s")[0])
    assert cutoff == pytest.approx(max(T, 0.0) + 5 * T, rel=1e-3)
    t, q, qd, _ = traj.sample(50)
    run = ssm.replay(robot, t, q, [0.0], [[[-0.3, -0.8, 0.6]]], SPEC, qd=qd, pfl=False, rate=100.0)
    assert not run.finished and run.t[-1] >= run.time_limit - 0.01 and run.override.min() == 0.0


@pytest.mark.parametrize("content,message", [
    ("t,x,y,z\n0,0,0,1\n0.1,0,nan,1\n", "not a finite number"),
    ("t,x,y,z\n0,0,0,1\n0.1,0,0,1\n0.1,0,0,1\n", "strictly increasing"),
    ("t,x,y,z\n-0.5,0,0,1\n0.1,0,0,1\n", "time must be >= 0"),
    ("t,x,y\n0,0,0\n", "1 + 3 P values"),
    ("t,x,y,z\n0,0,0,1\n0.1,0,0\n", "line 3 has 3 values, expected 4"),
])
def test_cli_replay_bad_human_track(replay_files, tmp_path, capsys, content, message):
    d, _ = replay_files
    bad = tmp_path / "human.csv"
    bad.write_text(content)
    out = tmp_path / "out"
    assert cli.main(["replay", str(d / "traj.csv"), str(bad), *PAPER, "--out-dir", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vsensor: error:") and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (out / "override.csv").exists() and not (out / "override.png").exists()


def test_cli_replay_bad_trajectory_and_options(replay_files, tmp_path, capsys):
    d, _ = replay_files
    traj = tmp_path / "traj.csv"
    lines = (d / "traj.csv").read_text().splitlines()
    first = lines[1].split(",")
    first[0] = "-0.1"
    traj.write_text("\n".join([lines[0], ",".join(first)] + lines[2:]) + "\n")
    out = tmp_path / "out"
    for args, message in (([str(traj), str(d / "human.csv")], "time must be >= 0"),
                          ([str(d / "traj.csv"), str(d / "human.csv"), "--reaction-time", "-1"], "must be >= 0"),
                          ([str(d / "traj.csv"), str(d / "human.csv"), "--deceleration", "0"], "must be > 0"),
                          ([str(d / "traj.csv"), str(d / "human.csv"), "--mode", "velocity"], "do not apply"),
                          ([str(d / "traj.csv"), str(d / "human.csv"), "--mode", "fixed", "--human-position",
                            "0,0,1"], "do not apply")):
        assert cli.main(["replay", *args, *PAPER, "--out-dir", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("vsensor") and "error:" in err and message in err and "Traceback" not in err
    assert not out.exists()


# ------------------------------------------------------------------------- between the checked instants

@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 4.0), min_size=2, max_size=2), st.lists(st.floats(0.0, 2.0), min_size=2, max_size=2),
       st.booleans())
def test_allowed_speed_non_decreasing_in_distance_and_pfl_speed(d, vp, measured):
    """The bound between the checked instants rests on v_allow(d, v_PFL) growing with both (planner.ssm.between),
    with the closed form and with measured stopping data."""
    m = (ssm.SeparationModel(stopping=ssm.StoppingData([0.25, 0.5, 1.0], [0.2, 0.3, 0.45], [0.03, 0.08, 0.25]))
         if measured else ssm.DEFAULT_SEPARATION)
    lo_d, hi_d = sorted(d)
    lo_v, hi_v = sorted(vp)
    base = ssm.allowed_speed(lo_d, lo_v, m)
    assert ssm.allowed_speed(hi_d, lo_v, m) >= base - 1e-12
    assert ssm.allowed_speed(lo_d, hi_v, m) >= base - 1e-12


def test_offline_speed_within_v_allow_at_every_instant_of_a_corner(robot):
    """A corner between (e2 + e6)/sqrt 2 and (e2 - e6)/sqrt 2 rounded to 1e-8 rad, the sites moving down towards a
    zone (combined SSM and PFL): site C moves sqrt 2 faster inside the corner for a few nanoseconds. The certificate bounds the speed
    ratio between its checked instants, and the independent re-check (every 0.2 ms, 20001 instants within 20 ns of
    the corner, an optimiser over t at the worst ones) stays within v_allow."""
    from scipy.optimize import minimize_scalar
    from test_every_point import corner, corner_time

    e = np.eye(6)
    path, c = corner(Q0, (e[1] + e[5]) / math.sqrt(2), (e[1] - e[5]) / math.sqrt(2), 1e-8)
    zone = ssm.BoxZone([-1.0, -0.5, -0.6], [0.0, 0.3, -0.15], name="bench")  # the sites move down towards it
    res = ssm.retime(robot, path, SPEC, [zone], gridpoints=150)
    assert res.certificate.passed
    reps = res.certificate.zones
    assert all(r.scope == "every instant" and r.speed_ratio <= r.bound_ratio <= 1.0 + ssm.SPEED_TOLERANCE
               for r in reps)
    traj = res.trajectory
    m = ssm.DEFAULT_SEPARATION

    def ratio(t):
        return np.max(list(independent_ratios(robot, traj, np.atleast_1d(t), zone, m).values()), axis=0)

    tc = corner_time(res, c)
    t = np.unique(np.r_[np.arange(0.0, traj.duration, 2e-4), traj.duration,
                        np.linspace(tc - 2e-8, tc + 2e-8, 20001)])
    r = ratio(t)
    worst = float(r.max())
    for k in np.argsort(r)[-3:]:
        lo, hi = t[max(k - 1, 0)], t[min(k + 1, t.size - 1)]
        opt = minimize_scalar(lambda x: -float(ratio(x)[0]), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-13})
        worst = max(worst, -float(opt.fun))
    assert worst <= 1.0 + 1e-6
    # the re-check finds the certificate's sampled worst, and the bound is above what it finds (inside the corner the
    # joint acceleration spikes, so the bound there is loose, and the engine slowed the corner for it)
    assert worst >= max(r.speed_ratio for r in reps) * (1 - 1e-6)
    assert worst <= max(r.bound_ratio for r in reps)
