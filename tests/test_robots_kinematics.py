"""Tests for robots.kinematics: effective mass and site kinematics, checked against independent computations."""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
import vsensor

ROBOT = robots.ur5()
BARE = robots.ur5(armature=0.0)  # same links, no motor inertia

joint_angles = st.lists(st.floats(-math.pi, math.pi), min_size=6, max_size=6).map(np.array)
rates = st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6).map(np.array)
unit3 = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1).map(
    lambda v: np.array(v) / np.linalg.norm(v))
site_names = st.sampled_from(["A", "B", "C"])


def _not_singular(robot, q, site):
    fid = robot.model.getFrameId(robot.sites[site].frame)
    J = pin.computeFrameJacobian(robot.model, robot.data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    return np.linalg.svd(J, compute_uv=False)[-1] > 1e-3


def impulse_mass(robot, q, site, u, f=1.0):
    """Independent effective mass: apply an impulse f u at the site, read the velocity change along u.

    delta_qdot = M^-1 J^T u f is obtained from forward dynamics (pinocchio.aba) at zero velocity as the
    difference of accelerations with and without the generalised force J^T u f (gravity cancels)."""
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(robot.sites[site].frame)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
    v0 = np.zeros(model.nv)
    dqd = pin.aba(model, data, q, v0, J.T @ u * f) - pin.aba(model, data, q, v0, np.zeros(model.nv))
    return f / (u @ J @ dqd)


def crba_mass(robot, q, site, u, armature=None):
    """Independent effective mass from the crba mass matrix: 1 / (u^T J M^-1 J^T u); u (3,) or (K, 3)."""
    A = crba_inverse_inertia(robot, q, site, armature)
    u = np.asarray(u)
    return 1.0 / np.einsum("...i,ij,...j->...", u, A, u)


def crba_inverse_inertia(robot, q, site, armature=None):
    """J M^-1 J^T (3x3) with M from crba (plus diag(armature) if given, on a zero-armature copy)."""
    model = pin.Model(robot.model)
    if armature is not None:
        model.armature = np.zeros(model.nv)
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    if armature is not None:
        M = M + np.diag(armature)
    fid = model.getFrameId(robot.sites[site].frame)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
    return J @ np.linalg.solve(M, J.T)


# --- effective mass ------------------------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(joint_angles, site_names, unit3)
def test_effective_mass_equals_unit_impulse_response(q, site, u):
    if not _not_singular(ROBOT, q, site):
        return
    m = robots.effective_mass(ROBOT, q, site, u)
    assert m == pytest.approx(impulse_mass(ROBOT, q, site, u), rel=1e-8)
    assert m == pytest.approx(impulse_mass(ROBOT, q, site, u, f=37.0), rel=1e-8)  # linear in f


@settings(max_examples=40, deadline=None)
@given(joint_angles, site_names, unit3)
def test_armature_raises_effective_mass_by_the_formula(q, site, u):
    if not _not_singular(ROBOT, q, site):
        return
    with_arm = robots.effective_mass(ROBOT, q, site, u)
    without = robots.effective_mass(BARE, q, site, u)
    assert with_arm >= without * (1 - 1e-12)
    # with the armature: M + diag(armature), M from crba of the bare links
    assert with_arm == pytest.approx(crba_mass(BARE, q, site, u, armature=ROBOT.armature), rel=1e-8)
    assert without == pytest.approx(crba_mass(BARE, q, site, u), rel=1e-8)


def test_armature_dominates_at_the_wrist():
    # C (wrist 2) moving by wrist-1 rotation, hit along that motion.
    q = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    kin = robots.site_kinematics(ROBOT, q[None], np.array([[0, 0, 0, 1.0, 0, 0]]), sites=["C"], mode="velocity")
    u = kin.direction[0, 0]
    # more than half of the effective mass is reflected motor inertia
    assert robots.effective_mass(ROBOT, q, "C", u) > 2 * robots.effective_mass(BARE, q, "C", u)


def test_effective_mass_one_link_closed_form():
    """A point mass m_p at distance L on one revolute link with armature I_a: along the tangent the
    effective mass is m_p + I_a / L^2; along the link it is infinite (the direction is blocked)."""
    m_p, L, I_a = 2.0, 0.5, 0.3
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j", np.array([10.0]), np.array([1.0]),
                       np.array([-3.0]), np.array([3.0]))
    model.appendBodyToJoint(j, pin.Inertia(m_p, np.array([L, 0, 0]), np.zeros((3, 3))), pin.SE3.Identity())
    model.addBodyFrame("link", j, pin.SE3.Identity(), 0)
    robot = robots.from_model(model, armature=I_a)
    robot = robots.add_site(robot, "tip", "link", [L, 0, 0], vsensor.Cylinder(0.04), axis=[1, 0, 0])
    q = np.array([0.7])
    tangent = np.array([-math.sin(0.7), math.cos(0.7), 0.0])
    assert robots.effective_mass(robot, q, "tip", tangent) == pytest.approx(m_p + I_a / L**2, rel=1e-12)
    radial = np.array([math.cos(0.7), math.sin(0.7), 0.0])
    assert robots.effective_mass(robot, q, "tip", radial) > 1e12
    kin = robots.site_kinematics(robot, q[None], np.array([[1.0]]), mode="worst")
    assert kin.effective_mass[0, 0] == pytest.approx(m_p + I_a / L**2, rel=1e-12)
    speed, mass = robots.site_energy(robot, q[None], np.array([[1.0]]), mode="worst")
    assert mass[0, 0] == pytest.approx(m_p + I_a / L**2, rel=1e-12) and speed[0, 0] == pytest.approx(L)
    np.testing.assert_allclose(kin.velocity[0, 0], L * tangent, atol=1e-15)
    assert kin.normal_speed[0, 0] == pytest.approx(L)


# --- site kinematics -----------------------------------------------------------------------------------


def _ke(robot, q, dq):
    M = pin.crba(robot.model, robot.data, q)
    M = np.triu(M) + np.triu(M, 1).T
    return 0.5 * dq @ M @ dq


@settings(max_examples=40, deadline=None)
@given(joint_angles, rates, st.sampled_from([math.inf, 4.4, 40.0]))
def test_worst_transfers_at_least_the_velocity_energy(q, dq, human_mass):
    worst = robots.site_kinematics(ROBOT, q[None], dq[None], mode="worst", human_mass=human_mass)
    vel = robots.site_kinematics(ROBOT, q[None], dq[None], mode="velocity", human_mass=human_mass)
    assert np.all(worst.energy >= vel.energy * (1 - 1e-9) - 1e-15)
    # and never more than the robot's kinetic energy (Cauchy-Schwarz in the M metric)
    assert np.all(worst.energy <= _ke(ROBOT, q, dq) * (1 + 1e-9) + 1e-15)
    for kin in (worst, vel):
        # directions: unit, perpendicular to the link axis, facing the motion
        np.testing.assert_allclose(np.linalg.norm(kin.direction, axis=-1), 1.0, rtol=1e-12)
        np.testing.assert_allclose(np.einsum("nsi,nsi->ns", kin.direction, kin.axis), 0.0, atol=1e-12)
        assert np.all(kin.normal_speed >= 0)


@settings(max_examples=25, deadline=None)
@given(joint_angles, rates, site_names, st.sampled_from([math.inf, 4.4]))
def test_worst_direction_is_the_maximum_over_the_plane(q, dq, site, human_mass):
    """Brute force (test only): scan 3600 directions in the plane perpendicular to the axis, then
    rescan finely around the best one (near a singularity the maximum is a narrow peak)."""
    kin = robots.site_kinematics(ROBOT, q[None], dq[None], sites=[site], mode="worst", human_mass=human_mass)
    a, v = kin.axis[0, 0], kin.velocity[0, 0]
    e1 = np.cross(a, [0.3, 0.5, 0.8])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)

    def energies(phi):
        u = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
        mu = 1.0 / (1.0 / crba_mass(ROBOT, q, site, u) + 1.0 / human_mass)
        return 0.5 * mu * (u @ v) ** 2

    phi = np.linspace(0, math.pi, 3600, endpoint=False)
    for _ in range(3):
        e = energies(phi)
        step = phi[1] - phi[0]
        phi = phi[np.argmax(e)] + np.linspace(-step, step, 401)
    best = float(max(np.max(e), np.max(energies(phi))))
    assert kin.energy[0, 0] >= best * (1 - 1e-9) - 1e-15  # J per unit sdot^2; tiny: denormal round-off
    assert kin.energy[0, 0] <= best * (1 + 1e-4) + 1e-12
    # the reported effective mass is the independent one along the reported direction
    u = kin.direction[0, 0]
    assert kin.effective_mass[0, 0] == pytest.approx(crba_mass(ROBOT, q, site, u), rel=1e-8)


@settings(max_examples=25, deadline=None)
@given(joint_angles, rates)
def test_velocity_mode_direction_and_finite_difference_velocity(q, dq):
    kin = robots.site_kinematics(ROBOT, q[None], dq[None], mode="velocity")
    h = 1e-6
    plus = robots.site_kinematics(ROBOT, (q + h * dq)[None], dq[None], mode="velocity").position
    minus = robots.site_kinematics(ROBOT, (q - h * dq)[None], dq[None], mode="velocity").position
    np.testing.assert_allclose(kin.velocity, (plus - minus) / (2 * h), atol=1e-8)
    for s in range(3):
        v, a, u = kin.velocity[0, s], kin.axis[0, s], kin.direction[0, s]
        v_perp = v - (v @ a) * a
        if np.linalg.norm(v_perp) > 1e-6:
            np.testing.assert_allclose(u, v_perp / np.linalg.norm(v_perp), atol=1e-9)
            assert kin.normal_speed[0, s] == pytest.approx(np.linalg.norm(v_perp), rel=1e-9)


def test_site_kinematics_positions_axes_and_shapes():
    rng = np.random.default_rng(7)
    q = rng.uniform(-3, 3, (11, 6))
    dq = rng.uniform(-1, 1, (11, 6))
    kin = robots.site_kinematics(ROBOT, q, dq)
    assert kin.sites == ("A", "B", "C") and kin.mode == "worst" and kin.human_mass == math.inf
    for arr in (kin.position, kin.velocity, kin.axis, kin.direction):
        assert arr.shape == (11, 3, 3)
    assert kin.normal_speed.shape == kin.effective_mass.shape == (11, 3)
    model, data = ROBOT.model, ROBOT.data
    for n in range(11):
        pin.framesForwardKinematics(model, data, q[n])
        for s, name in enumerate(kin.sites):
            site = ROBOT.sites[name]
            M = data.oMf[model.getFrameId(site.frame)]
            np.testing.assert_allclose(kin.position[n, s], M.translation, atol=1e-12)
            np.testing.assert_allclose(kin.axis[n, s], M.rotation @ site.axis, atol=1e-12)
    # subset and order of sites
    sub = robots.site_kinematics(ROBOT, q, dq, sites=["C", "A"])
    np.testing.assert_allclose(sub.effective_mass[:, 0], kin.effective_mass[:, 2])
    assert sub.index("A") == 1


def test_fixed_direction_and_human_position():
    rng = np.random.default_rng(11)
    q = rng.uniform(-3, 3, (5, 6))
    dq = rng.uniform(-1, 1, (5, 6))
    d = np.array([0.0, 0.0, -1.0])
    kin = robots.site_kinematics(ROBOT, q, dq, mode="fixed", direction=d)
    for n in range(5):
        for s, name in enumerate(kin.sites):
            a = kin.axis[n, s]
            p = d - (d @ a) * a
            u = p / np.linalg.norm(p)
            np.testing.assert_allclose(kin.direction[n, s], u, atol=1e-12)
            assert kin.effective_mass[n, s] == pytest.approx(robots.effective_mass(ROBOT, q[n], name, u), rel=1e-9)
            assert kin.normal_speed[n, s] == pytest.approx(u @ kin.velocity[n, s], abs=1e-12)
    head = np.array([0.3, -0.4, 0.5])
    kin = robots.site_kinematics(ROBOT, q, dq, mode="fixed", human_position=head)
    to_head = head - kin.position
    radial = to_head - np.einsum("nsi,nsi->ns", to_head, kin.axis)[..., None] * kin.axis
    np.testing.assert_allclose(kin.direction, radial / np.linalg.norm(radial, axis=-1, keepdims=True), atol=1e-12)


def test_sphere_site_worst_is_the_operational_space_maximum():
    robot = robots.add_site(ROBOT, "tcp", "tool0", [0, 0, 0.05], vsensor.Sphere(0.02))
    q = np.array([0.4, -1.0, 1.2, -1.5, -1.2, 0.3])
    dq = np.array([0.3, -0.2, 0.5, 0.1, 0.4, -0.6])
    kin = robots.site_kinematics(robot, q[None], dq[None], sites=["tcp"], human_mass=4.4)
    fid = robot.model.getFrameId("site_tcp")
    J = pin.computeFrameJacobian(robot.model, robot.data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    M = pin.crba(robot.model, robot.data, q)
    M = np.triu(M) + np.triu(M, 1).T
    A = J @ np.linalg.solve(M, J.T)
    v = J @ dq
    # max over all unit u of (u.v)^2 / (u^T (A + I/M_h) u) = v^T (A + I/M_h)^-1 v
    assert kin.energy[0, 0] == pytest.approx(0.5 * v @ np.linalg.solve(A + np.eye(3) / 4.4, v), rel=1e-9)
    np.testing.assert_array_equal(kin.axis[0, 0], np.zeros(3))


SAMPLED = robots.sample_sites(robots.ur5(sites=False), spacing=0.1)


@settings(max_examples=30, deadline=None)
@given(joint_angles, rates, st.sampled_from([math.inf, 4.4]))
def test_energy_bounds_on_every_link(q, dq, human_mass):
    """On all sampled sites (shoulder sites are moved by one joint only: rank-deficient plane inertia):
    velocity-mode energy <= worst-mode energy <= the robot's kinetic energy 1/2 q'^T M q'."""
    worst = robots.site_kinematics(SAMPLED, q[None], dq[None], mode="worst", human_mass=human_mass)
    vel = robots.site_kinematics(SAMPLED, q[None], dq[None], mode="velocity", human_mass=human_mass)
    ke = _ke(SAMPLED, q, dq)
    assert np.all(np.isfinite(worst.energy))
    assert np.all(worst.energy >= vel.energy * (1 - 1e-9) - 1e-15)
    assert np.all(worst.energy <= ke * (1 + 1e-7) + 1e-15)


def test_shared_work_matches_single_site_calls():
    r = robots.sample_sites(robots.ur5(sites=False), spacing=0.1)
    rng = np.random.default_rng(5)
    q = rng.uniform(-3, 3, (4, 6))
    kin = robots.site_kinematics(r, q, rng.uniform(-1, 1, (4, 6)), mode="velocity")
    for s, name in enumerate(kin.sites):
        for n in range(4):
            u = kin.direction[n, s]
            assert kin.effective_mass[n, s] == pytest.approx(crba_mass(r, q[n], name, u), rel=1e-7)


# --- bad input -----------------------------------------------------------------------------------------


def test_bad_input_raises_clear_errors():
    q = np.zeros(6)
    with pytest.raises(ValueError, match=r"q must have shape \(N, 6\) or \(6,\).*6 dof.*got shape \(5,\)"):
        robots.effective_mass(ROBOT, np.zeros(5), "C", [1, 0, 0])
    with pytest.raises(ValueError, match="q must be finite, got nan"):
        robots.effective_mass(ROBOT, [0, 0, np.nan, 0, 0, 0], "C", [1, 0, 0])
    with pytest.raises(ValueError, match="unknown site 'D'"):
        robots.effective_mass(ROBOT, q, "D", [1, 0, 0])
    with pytest.raises(ValueError, match="direction must be a unit 3-vector"):
        robots.effective_mass(ROBOT, q, "C", [1, 1, 0])
    with pytest.raises(ValueError, match=r"direction must have shape \(3\)"):
        robots.effective_mass(ROBOT, q, "C", [1, 0])
    with pytest.raises(ValueError, match="q_path must have shape"):
        robots.site_kinematics(ROBOT, np.zeros((3, 7)), np.zeros((3, 7)))
    with pytest.raises(ValueError, match=r"q_path must be finite, got inf at index \(1, 2\)"):
        bad = np.zeros((3, 6))
        bad[1, 2] = np.inf
        robots.site_kinematics(ROBOT, bad, np.zeros((3, 6)))
    with pytest.raises(ValueError, match="dq_ds must have the shape of q_path"):
        robots.site_kinematics(ROBOT, np.zeros((3, 6)), np.zeros((2, 6)))
    with pytest.raises(ValueError, match="mode must be one of 'worst', 'velocity', 'fixed', got 'best'"):
        robots.site_kinematics(ROBOT, np.zeros((3, 6)), np.zeros((3, 6)), mode="best")
    with pytest.raises(ValueError, match="human_mass must be a positive number"):
        robots.site_kinematics(ROBOT, np.zeros((3, 6)), np.zeros((3, 6)), human_mass=-4.4)
    with pytest.raises(ValueError, match="needs exactly one of direction= or human_position="):
        robots.site_kinematics(ROBOT, np.zeros((3, 6)), np.zeros((3, 6)), mode="fixed")
    with pytest.raises(ValueError, match="only used with mode='fixed'"):
        robots.site_kinematics(ROBOT, np.zeros((3, 6)), np.zeros((3, 6)), direction=[1, 0, 0])
    with pytest.raises(ValueError, match="unknown site 'Z'"):
        robots.site_kinematics(ROBOT, np.zeros((3, 6)), np.zeros((3, 6)), sites=["A", "Z"])
    with pytest.raises(ValueError, match="unknown frame 'nope'"):
        ROBOT.frame_id("nope")


def test_stationary_site_falls_back_to_largest_mass_direction():
    q = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    kin = robots.site_kinematics(ROBOT, q[None], np.zeros((1, 6)))
    assert np.all(kin.normal_speed == 0) and np.all(kin.energy == 0)
    # C: the fallback direction has the largest effective mass in the plane (scan, test only)
    a = kin.axis[0, 2]
    e1 = np.cross(a, [0.3, 0.5, 0.8])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    phi = np.linspace(0, math.pi, 720)
    scan = np.max(crba_mass(ROBOT, q, "C", np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2))
    assert kin.effective_mass[0, 2] >= scan * (1 - 1e-9)


def _energy_cases():
    rng = np.random.default_rng(11)
    q = rng.uniform(-3, 3, (40, 6))
    dq = rng.uniform(-1, 1, (40, 6))
    dq[0] = 0.0  # at rest
    dq[1:7] = np.eye(6)  # one joint at a time: shoulder sites move along their own axis or not at all
    return q, dq


@pytest.mark.parametrize("mode", ["worst", "velocity"])
@pytest.mark.parametrize("human_mass", [4.4, math.inf])
def test_site_energy_matches_site_kinematics(mode, human_mass):
    """The link-frame computation (no world placements) gives site_kinematics' speeds and masses, on
    every sampled site of the UR5 (cylinders; one, two or more parent joints) plus a sphere site."""
    robot = robots.add_site(SAMPLED, "tcp", "tool0", [0, 0, 0.05], vsensor.Sphere(0.02))
    q, dq = _energy_cases()
    kin = robots.site_kinematics(robot, q, dq, mode=mode, human_mass=human_mass)
    speed, mass = robots.site_energy(robot, q, dq, mode=mode, human_mass=human_mass)
    assert speed.shape == mass.shape == (40, len(robot.sites))
    np.testing.assert_allclose(speed, kin.normal_speed, rtol=1e-9, atol=1e-12)
    # where the site moves across its axis the direction, hence the mass, is defined: they agree
    moving = kin.normal_speed > 1e-9
    assert moving.sum() > 0.8 * moving.size
    np.testing.assert_allclose(mass[moving], kin.effective_mass[moving], rtol=1e-8)
    # elsewhere (at rest, or a point on a turning axis) both transfer no energy
    reduced = 1.0 / (1.0 / mass + 1.0 / human_mass)
    assert np.all(0.5 * reduced[~moving] * speed[~moving] ** 2 < 1e-16)
    # a subset of the sites, in another order, gives the same columns
    names = ["tcp", kin.sites[3], kin.sites[0]]
    sub_speed, _ = robots.site_energy(robot, q, dq, sites=names, mode=mode, human_mass=human_mass)
    np.testing.assert_allclose(sub_speed, speed[:, [kin.index(n) for n in names]], rtol=1e-12, atol=1e-15)


def test_site_energy_of_the_paper_sites_matches_site_kinematics():
    q, dq = _energy_cases()
    kin = robots.site_kinematics(ROBOT, q, dq, human_mass=4.4)
    speed, mass = robots.site_energy(ROBOT, q, dq, human_mass=4.4)
    np.testing.assert_allclose(speed, kin.normal_speed, rtol=1e-9, atol=1e-12)
    moving = kin.normal_speed > 1e-9
    assert np.all(moving[7:])  # every random motion moves every paper site
    np.testing.assert_allclose(mass[moving], kin.effective_mass[moving], rtol=1e-8)


def test_site_energy_bad_input():
    with pytest.raises(ValueError, match=r"mode must be 'worst' or 'velocity'.*got 'fixed'"):
        robots.site_energy(ROBOT, np.zeros((2, 6)), np.zeros((2, 6)), mode="fixed")
    with pytest.raises(ValueError, match=r"dq_ds must have the shape of q_path"):
        robots.site_energy(ROBOT, np.zeros((3, 6)), np.zeros((2, 6)))
    with pytest.raises(ValueError, match=r"human_mass"):
        robots.site_energy(ROBOT, np.zeros((3, 6)), np.zeros((3, 6)), human_mass=-1.0)


def test_site_jacobians_match_pinocchio_frames():
    """Positions, axes, Jacobians and M^-1 against pinocchio's own frame placement, frame Jacobian and crba."""
    q, _ = _energy_cases()
    pos, axis, J, Minv = robots.site_jacobians(SAMPLED, q[:5])
    names = list(SAMPLED.sites)
    assert pos.shape == (5, len(names), 3) and J.shape == (5, len(names), 3, 6) and Minv.shape == (5, 6, 6)
    model, data = SAMPLED.model, SAMPLED.model.createData()
    for n in range(5):
        M = pin.crba(model, data, q[n])
        np.testing.assert_allclose(Minv[n] @ (np.triu(M) + np.triu(M, 1).T), np.eye(6), atol=1e-9)
        pin.framesForwardKinematics(model, data, q[n])
        for s, name in enumerate(names):
            fid = model.getFrameId(SAMPLED.sites[name].frame)
            np.testing.assert_allclose(pos[n, s], data.oMf[fid].translation, atol=1e-12)
            np.testing.assert_allclose(axis[n, s], data.oMf[fid].rotation @ SAMPLED.sites[name].axis, atol=1e-12)
            Jf = pin.computeFrameJacobian(model, data, q[n], fid, pin.LOCAL_WORLD_ALIGNED)[:3]
            np.testing.assert_allclose(J[n, s], Jf, atol=1e-12)
