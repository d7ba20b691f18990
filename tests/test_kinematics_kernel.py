"""Tests for the site-kinematics kernel of robots.kinematics: joint_states (the one pinocchio pass), the
LOCAL Jacobians derived from it, site_layout, passing states= on, and the reduced mass."""

import math

import numpy as np
import pinocchio as pin
import pytest

import robots
import vsensor
from robots import kinematics

UR5 = robots.ur5()
PANDA = robots.sample_sites(robots.example_robot("panda"), spacing=0.15)  # 7 dof, sites on every link


def _random_q(robot, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    lo, hi = np.maximum(lo, -3.0), np.minimum(hi, 3.0)
    return rng.uniform(lo, hi, (n, robot.model.nq))


def _rates(robot, n, seed):
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, robot.model.nv))


# --- joint_states against pinocchio's own algorithms --------------------------------------------------


@pytest.mark.parametrize("robot", [UR5, PANDA], ids=["ur5", "panda"])
def test_joint_states_equal_pinocchio(robot):
    q = _random_q(robot, 6, 1)
    states = robots.joint_states(robot, q)
    model = robot.model
    nv, njoints = model.nv, model.njoints
    assert states.joints == tuple(range(1, njoints))  # every joint but the universe
    assert states.q.shape == (6, model.nq) and states.inverse_mass_matrix.shape == (6, nv, nv)
    assert states.jacobian.shape == (6, 6, nv) and states.placement.shape == (6, njoints - 1, 4, 4)
    data = model.createData()  # independent of robot.data
    for k in range(6):
        Minv = pin.computeMinverse(model, data, q[k])
        Minv = np.triu(Minv) + np.triu(Minv, 1).T
        np.testing.assert_allclose(states.inverse_mass_matrix[k], Minv, rtol=1e-12, atol=1e-12)
        M = pin.crba(model, data, q[k])
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(states.inverse_mass_matrix[k] @ M, np.eye(nv), atol=1e-9)
        J = pin.computeJointJacobians(model, data, q[k])
        np.testing.assert_allclose(states.jacobian[k], J, atol=1e-12)
        pin.forwardKinematics(model, data, q[k])
        for i, j in enumerate(states.joints):
            np.testing.assert_allclose(states.placement[k, i], data.oMi[j].homogeneous, atol=1e-12)


def test_joint_states_selected_joints_and_single_configuration():
    q = _random_q(UR5, 4, 2)
    full = robots.joint_states(UR5, q)
    for joints in [(3, 5), (5, 3, 3), (1, 2, 6), (2,), (0, 4), (1, 2, 3, 4, 5, 6), ()]:
        sub = robots.joint_states(UR5, q, joints)
        assert sub.joints == tuple(sorted(set(joints)))
        np.testing.assert_array_equal(sub.inverse_mass_matrix, full.inverse_mass_matrix)
        np.testing.assert_array_equal(sub.jacobian, full.jacobian)
        for i, j in enumerate(sub.joints):
            want = np.eye(4) if j == 0 else full.placement[:, full.joints.index(j)]
            np.testing.assert_array_equal(sub.placement[:, i], np.broadcast_to(want, sub.placement[:, i].shape))
    one = robots.joint_states(UR5, q[2], (3, 5))
    assert len(one) == 1 and one.q.shape == (1, 6)
    np.testing.assert_array_equal(one.placement[0], full.placement[2, [2, 4]])


def test_joint_states_copy_q_and_are_repeatable():
    q = _random_q(UR5, 3, 3)
    states = robots.joint_states(UR5, q)
    q_before = q.copy()
    q[:] = 0.0
    np.testing.assert_array_equal(states.q, q_before)
    again = robots.joint_states(UR5, q_before)
    for name in ("inverse_mass_matrix", "jacobian", "placement"):
        np.testing.assert_array_equal(getattr(again, name), getattr(states, name))


def test_joint_states_without_pinocchio_views(monkeypatch):
    """The fallback (a getter call per array and configuration, if pinocchio did not hand out views of its
    buffers) gives the same numbers as the fast path."""
    q = _random_q(PANDA, 5, 4)
    fast = robots.joint_states(PANDA, q, (2, 4, 7))
    monkeypatch.setattr(kinematics, "_live_views", lambda robot: None)
    slow = robots.joint_states(PANDA, q, (2, 4, 7))
    for name in ("inverse_mass_matrix", "jacobian", "placement"):
        np.testing.assert_array_equal(getattr(slow, name), getattr(fast, name))


def test_joint_states_bad_input():
    with pytest.raises(ValueError, match=r"q must have shape \(N, 6\) or \(6,\)"):
        robots.joint_states(UR5, np.zeros((2, 5)))
    with pytest.raises(ValueError, match="q must be finite"):
        robots.joint_states(UR5, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match=r"joint ids 0 \.\. 6 .* got 7"):
        robots.joint_states(UR5, np.zeros(6), [1, 7])
    with pytest.raises(ValueError, match=r"\(integers\), got 1.5"):
        robots.joint_states(UR5, np.zeros(6), [1.5])
    with pytest.raises(ValueError, match="sequence of pinocchio joint ids"):
        robots.joint_states(UR5, np.zeros(6), 3)


_FIELDS = ("q", "inverse_mass_matrix", "jacobian", "placement")


@pytest.mark.parametrize("robot, joints", [(UR5, (3, 5)), (UR5, None), (UR5, (1, 2, 5)), (PANDA, (2, 4, 7))],
                         ids=["ur5-sites", "ur5-all", "ur5-uneven", "panda"])
def test_joint_states_known_rows_are_bit_identical(robot, joints):
    """known= copies the rows it holds and runs the pass on the others only: the same arrays, bit for bit,
    as one pass over every row (and as concatenating two passes), for any number of known rows."""
    q = _random_q(robot, 12, 12)
    whole = robots.joint_states(robot, q, joints)
    for m in (0, 1, 5, 11, 12):
        known = robots.joint_states(robot, q[:m], joints)
        before = {name: getattr(known, name).copy() for name in _FIELDS}
        got = robots.joint_states(robot, q, joints, known=known)
        glued = robots.JointStates.concatenate([known, robots.joint_states(robot, q[m:], joints)])
        assert got.joints == whole.joints and len(got) == 12
        for name in _FIELDS:
            np.testing.assert_array_equal(getattr(got, name), getattr(whole, name), err_msg=f"{name}, {m} known")
            np.testing.assert_array_equal(getattr(got, name), getattr(glued, name), err_msg=f"{name}, {m} known")
            assert not np.shares_memory(getattr(got, name), getattr(known, name))  # copied, not shared
            np.testing.assert_array_equal(getattr(known, name), before[name])  # known left as it was
    one = robots.joint_states(robot, q[3], joints, known=robots.joint_states(robot, q[3], joints))
    np.testing.assert_array_equal(one.placement, whole.placement[3:4])


def test_joint_states_known_without_pinocchio_views(monkeypatch):
    q = _random_q(PANDA, 6, 13)
    fast = robots.joint_states(PANDA, q, (2, 4, 7))
    monkeypatch.setattr(kinematics, "_live_views", lambda robot: None)
    slow = robots.joint_states(PANDA, q, (2, 4, 7), known=fast.take(np.arange(2)))
    for name in _FIELDS:
        np.testing.assert_array_equal(getattr(slow, name), getattr(fast, name))


def test_joint_states_known_errors_are_clear():
    q = _random_q(UR5, 6, 14)
    known = robots.joint_states(UR5, q[:3], (3, 5))
    with pytest.raises(ValueError, match="known must be a robots.JointStates .*got tuple"):
        robots.joint_states(UR5, q, (3, 5), known=(q[:3],))
    with pytest.raises(ValueError, match=r"known holds the placements of joints \(3, 5\), not of the joints "
                                         r"\(1, 2, 3, 4, 5, 6\) asked for"):
        robots.joint_states(UR5, q, known=known)  # default joints: every joint
    with pytest.raises(ValueError, match="known has 3 configurations, more than the 2 of q"):
        robots.joint_states(UR5, q[:2], (3, 5), known=known)
    with pytest.raises(ValueError, match=r"other configurations than the first 3 rows of q \(first at row 1:"):
        robots.joint_states(UR5, q[[0, 4, 2, 3]], (3, 5), known=known)
    with pytest.raises(ValueError, match="other configurations than the first 3 rows of q .*row 0"):
        robots.joint_states(UR5, q[3:], (3, 5), known=known)  # the right rows, but not first
    panda = robots.joint_states(PANDA, _random_q(PANDA, 2, 15), (3, 5))
    with pytest.raises(ValueError, match=r"known.q has shape \(2, 7\), expected \(2, 6\) for robot"):
        robots.joint_states(UR5, q, (3, 5), known=panda)


# --- LOCAL Jacobians -------------------------------------------------------------------------------------


@pytest.mark.parametrize("robot", [UR5, PANDA], ids=["ur5", "panda"])
def test_local_jacobians_equal_pinocchio(robot):
    q = _random_q(robot, 5, 5)
    states = robots.joint_states(robot, q)
    Jl = robots.local_jacobians(robot, states)
    model, data = robot.model, robot.model.createData()
    assert Jl.shape == (5, model.njoints - 1, 6, model.nv)
    for k in range(5):
        pin.computeJointJacobians(model, data, q[k])
        for i, j in enumerate(states.joints):
            np.testing.assert_allclose(Jl[k, i], pin.getJointJacobian(model, data, j, pin.LOCAL), rtol=0, atol=1e-12)
    sub = robots.local_jacobians(robot, states, [states.joints[-1], states.joints[0]])
    np.testing.assert_array_equal(sub[:, 0], Jl[:, 0])
    np.testing.assert_array_equal(sub[:, 1], Jl[:, -1])


def _tree_robot():
    """Three revolute joints, two branches: j1 carries j2 and j3 (siblings), so j3 is moved by dofs 0 and 2
    (not a run of dofs); sites on both branches."""
    model = pin.Model()
    lim = dict(effort=np.array([10.0]), velocity=np.array([1.0]), lower=np.array([-3.0]), upper=np.array([3.0]))
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1", *lim.values())
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.3, 0.0, 0.1])), "j2", *lim.values())
    j3 = model.addJoint(j1, pin.JointModelRX(), pin.SE3(np.eye(3), np.array([-0.2, 0.1, 0.0])), "j3", *lim.values())
    for j, name in ((j1, "b1"), (j2, "b2"), (j3, "b3")):
        model.appendBodyToJoint(j, pin.Inertia(1.5, np.array([0.2, 0.05, 0.0]), np.diag([0.02, 0.03, 0.04])),
                                pin.SE3.Identity())
        model.addBodyFrame(name, j, pin.SE3.Identity(), 0)
    robot = robots.from_model(model, armature=0.01)
    return robots.add_sites(robot, [("s2", "b2", [0.4, 0.0, 0.0], vsensor.Cylinder(0.04), [1.0, 0.0, 0.0]),
                                    ("s3", "b3", [0.0, 0.3, 0.1], vsensor.Cylinder(0.04), [0.0, 1.0, 0.0]),
                                    ("t3", "b3", [0.0, 0.2, 0.2], vsensor.Sphere(0.03), None)])


def test_branching_robot_local_jacobians_and_energy():
    robot = _tree_robot()
    assert robots.site_layout(robot, ["s3"]).mask[0].tolist() == [True, False, True]
    q, dq = _random_q(robot, 20, 9), _rates(robot, 20, 10)
    states = robots.joint_states(robot, q)
    Jl = robots.local_jacobians(robot, states)
    model, data = robot.model, robot.model.createData()
    for k in range(20):
        pin.computeJointJacobians(model, data, q[k])
        for i, j in enumerate(states.joints):
            np.testing.assert_allclose(Jl[k, i], pin.getJointJacobian(model, data, j, pin.LOCAL), rtol=0, atol=1e-12)
    for mode in ("worst", "velocity"):
        kin = robots.site_kinematics(robot, q, dq, mode=mode, human_mass=4.4)
        speed, mass = robots.site_energy(robot, q, dq, mode=mode, human_mass=4.4, states=states)
        np.testing.assert_allclose(speed, kin.normal_speed, rtol=1e-9, atol=1e-12)
        moving = kin.normal_speed > 1e-9
        np.testing.assert_allclose(mass[moving], kin.effective_mass[moving], rtol=1e-8)


def test_local_jacobians_need_the_joints():
    states = robots.joint_states(UR5, np.zeros(6), (3,))
    with pytest.raises(ValueError, match=r"states lacks joint 5 \('wrist_2_joint'\)"):
        robots.local_jacobians(UR5, states, [3, 5])


# --- site layout -----------------------------------------------------------------------------------------


def test_site_layout_is_cached_and_matches_the_frames():
    layout = robots.site_layout(UR5, ["C", "A"])
    assert robots.site_layout(UR5, ("C", "A")) is layout  # one layout per (robot, sites)
    assert robots.site_layout(UR5, [UR5.sites["C"], "A"]) is layout
    assert layout.sites == ("C", "A")
    model = UR5.model
    for s, name in enumerate(layout.sites):
        frame = model.frames[model.getFrameId(UR5.sites[name].frame)]
        assert layout.joints[layout.slot[s]] == frame.parentJoint
        np.testing.assert_array_equal(layout.point[s], frame.placement.translation)
        np.testing.assert_allclose(layout.axis[s], frame.placement.rotation @ UR5.sites[name].axis, atol=1e-15)
        supports = [j for j in model.supports[frame.parentJoint][1:]]
        assert layout.mask[s].tolist() == [j + 1 in supports for j in range(model.nv)]
    assert robots.site_joints(UR5, ["C", "A"]) == layout.joints == tuple(sorted(layout.joints))
    assert robots.site_joints(UR5) == robots.site_layout(UR5).joints
    with pytest.raises(ValueError):
        layout.point[0, 0] = 1.0  # read-only: shared through the cache


def test_sphere_site_layout_has_zero_axis():
    robot = robots.add_site(UR5, "tcp", "tool0", [0, 0, 0.05], vsensor.Sphere(0.02))
    layout = robots.site_layout(robot, ["tcp", "A"])
    np.testing.assert_array_equal(layout.axis[0], np.zeros(3))
    assert np.linalg.norm(layout.axis[1]) == pytest.approx(1.0, abs=1e-15)


# --- states= passed on -----------------------------------------------------------------------------------


def _path(robot, n=12, seed=6):
    return _random_q(robot, n, seed), _rates(robot, n, seed + 1)


@pytest.mark.parametrize("robot", [UR5, PANDA], ids=["ur5", "panda"])
@pytest.mark.parametrize("joints", ["all", "sites"])
def test_states_give_the_same_results(robot, joints):
    q, dq = _path(robot)
    sites = list(robot.sites)
    states = robots.joint_states(robot, q, None if joints == "all" else robots.site_joints(robot, sites))
    for mode in ("worst", "velocity"):
        a = robots.site_energy(robot, q, dq, sites=sites, mode=mode, human_mass=4.4)
        b = robots.site_energy(robot, q, dq, sites=sites, mode=mode, human_mass=4.4, states=states)
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    a = robots.site_kinematics(robot, q, dq, human_mass=4.4)
    b = robots.site_kinematics(robot, q, dq, human_mass=4.4, states=states)
    for name in ("position", "velocity", "axis", "direction", "normal_speed", "effective_mass"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    a = robots.site_kinematics(robot, q, dq, mode="fixed", direction=[0.0, 0.0, -1.0])
    b = robots.site_kinematics(robot, q, dq, mode="fixed", direction=[0.0, 0.0, -1.0], states=states)
    np.testing.assert_array_equal(a.effective_mass, b.effective_mass)
    for x, y in zip(robots.site_jacobians(robot, q, sites), robots.site_jacobians(robot, q, sites, states=states)):
        np.testing.assert_array_equal(x, y)
    one = states.take([3])
    u = np.array([0.0, 0.6, 0.8])
    assert (robots.effective_mass(robot, q[3], sites[-1], u, states=one)
            == robots.effective_mass(robot, q[3], sites[-1], u))


@pytest.mark.parametrize("robot", [UR5, PANDA], ids=["ur5", "panda"])
def test_site_energy_matches_site_kinematics_on_every_site(robot):
    """The LOCAL-frame path (numpy LOCAL Jacobians) against the world-frame one, 6 and 7 dof."""
    q, dq = _path(robot, n=30, seed=8)
    states = robots.joint_states(robot, q)
    for mode in ("worst", "velocity"):
        kin = robots.site_kinematics(robot, q, dq, mode=mode, human_mass=4.4, states=states)
        speed, mass = robots.site_energy(robot, q, dq, mode=mode, human_mass=4.4, states=states)
        np.testing.assert_allclose(speed, kin.normal_speed, rtol=1e-9, atol=1e-12)
        moving = kin.normal_speed > 1e-9
        assert moving.mean() > 0.8
        np.testing.assert_allclose(mass[moving], kin.effective_mass[moving], rtol=1e-8)


def test_site_energy_is_the_same_in_any_blocks(monkeypatch):
    """site_energy works through the configurations in blocks: the block size changes no bit of the result,
    on cylinders and spheres sharing a parent joint, sites given out of order, a site on the fixed base
    (never moves: speed 0, mass inf), and the branching robot (dofs not one run)."""
    robot = robots.add_sites(PANDA, [("ball", "panda_link4", [0.05, 0.0, 0.02], vsensor.Sphere(0.03), None),
                                     ("base", "universe", [0.0, 0.0, 0.1], vsensor.Sphere(0.03), None)])
    names = list(robot.sites)
    sites = [names[5], "ball", names[0], "base", names[2], names[-3]]  # names[5] and ball: both on link 4
    tree = _tree_robot()
    cases = [(robot, sites), (tree, None)]
    results = {}
    for block in (kinematics._ENERGY_BLOCK, 7, 2, 1):  # 23 rows: a last block of 2, of 1
        monkeypatch.setattr(kinematics, "_ENERGY_BLOCK", block)
        for r, (robot_, sites_) in enumerate(cases):
            q, dq = _path(robot_, n=23, seed=16)
            dq[4] = 0.0  # at rest
            for mode, m_h in (("worst", 4.4), ("worst", math.inf), ("velocity", 4.4)):
                got = robots.site_energy(robot_, q, dq, sites=sites_, mode=mode, human_mass=m_h)
                key = (r, mode, m_h)
                if key not in results:
                    results[key] = got
                    kin = robots.site_kinematics(robot_, q, dq, sites=sites_, mode=mode, human_mass=m_h)
                    np.testing.assert_allclose(got[0], kin.normal_speed, rtol=1e-9, atol=1e-12)
                    moving = kin.normal_speed > 1e-9
                    np.testing.assert_allclose(got[1][moving], kin.effective_mass[moving], rtol=1e-8)
                for x, y in zip(got, results[key]):
                    np.testing.assert_array_equal(x, y, err_msg=f"block {block}, {key}")
                for i in (0, 22):  # one configuration alone: its row of the path, bit for bit
                    one = robots.site_energy(robot_, q[i], dq[i:i + 1], sites=sites_, mode=mode, human_mass=m_h)
                    for x, y in zip(one, got):
                        np.testing.assert_array_equal(x, y[i:i + 1], err_msg=f"row {i}, block {block}, {key}")
    speed, mass = results[(0, "worst", 4.4)]
    assert np.all(speed[:, 3] == 0.0) and np.all(np.isinf(mass[:, 3]))  # the base site
    assert speed.flags.c_contiguous and mass.flags.c_contiguous
    empty = robots.site_energy(robot, np.zeros((0, 7)), np.zeros((0, 7)), sites=sites)
    assert empty[0].shape == empty[1].shape == (0, 6)


def test_take_and_concatenate_round_trip():
    q, dq = _path(UR5, n=10)
    states = robots.joint_states(UR5, q, (3, 5))
    idx = np.array([7, 0, 3, 3])
    part = states.take(idx)
    assert part.joints == states.joints and len(part) == 4
    for name in ("q", "inverse_mass_matrix", "jacobian", "placement"):
        np.testing.assert_array_equal(getattr(part, name), getattr(states, name)[idx])
    whole = robots.JointStates.concatenate([states.take(np.arange(4)), states.take(np.arange(4, 10))])
    for name in ("q", "inverse_mass_matrix", "jacobian", "placement"):
        np.testing.assert_array_equal(getattr(whole, name), getattr(states, name))
    # the rows taken give the site functions' rows
    speed, mass = robots.site_energy(UR5, q, dq, human_mass=4.4, states=states)
    s_part, m_part = robots.site_energy(UR5, q[idx], dq[idx], human_mass=4.4, states=part)
    np.testing.assert_array_equal(s_part, speed[idx])
    np.testing.assert_array_equal(m_part, mass[idx])
    assert len(states.take(np.array([], dtype=int))) == 0
    with pytest.raises(ValueError, match="1-d array of integers"):
        states.take(np.ones(10, dtype=bool))
    with pytest.raises(ValueError, match="1-d array of integers"):
        states.take(3)
    with pytest.raises(ValueError, match="different joints"):
        robots.JointStates.concatenate([states, robots.joint_states(UR5, q)])
    with pytest.raises(ValueError, match="at least one"):
        robots.JointStates.concatenate([])


def test_states_errors_are_clear():
    q, dq = _path(UR5, n=5)
    few = robots.joint_states(UR5, q, (3,))  # site C's parent joint is missing
    with pytest.raises(ValueError, match=r"states lacks joint 5 \('wrist_2_joint'\), needed by the sites"):
        robots.site_energy(UR5, q, dq, states=few)
    with pytest.raises(ValueError, match=r"states lacks joint 5"):
        robots.site_kinematics(UR5, q, dq, states=few)
    with pytest.raises(ValueError, match=r"states lacks joint 5 .*needed by site 'C'"):
        robots.effective_mass(UR5, q[0], "C", [1.0, 0.0, 0.0], states=few.take([0]))
    robots.site_energy(UR5, q, dq, sites=["A", "B"], states=few)  # A and B need joint 3 only
    states = robots.joint_states(UR5, q)
    with pytest.raises(ValueError, match=r"states.q has shape \(4, 6\), expected \(5, 6\)"):
        robots.site_energy(UR5, q, dq, states=states.take(np.arange(4)))
    with pytest.raises(ValueError, match=r"states.q has shape \(5, 6\), expected \(1, 6\)"):
        robots.effective_mass(UR5, q[0], "C", [1.0, 0.0, 0.0], states=states)
    with pytest.raises(ValueError, match="other configurations than q_path .*row 2"):
        robots.site_jacobians(UR5, q, states=states.take([0, 1, 3, 3, 4]))
    with pytest.raises(ValueError, match="states must be a robots.JointStates"):
        robots.site_energy(UR5, q, dq, states=(q,))
    panda_states = robots.joint_states(PANDA, _random_q(PANDA, 5, 0))
    with pytest.raises(ValueError, match=r"states.q has shape \(5, 7\), expected \(5, 6\)"):
        robots.site_energy(UR5, q, dq, states=panda_states)


# --- reduced mass ----------------------------------------------------------------------------------------


def test_vsensor_reduced_mass_closed_forms():
    assert vsensor.reduced_mass(5.0, 4.4) == pytest.approx(5.0 * 4.4 / 9.4, rel=1e-15)
    assert vsensor.reduced_mass(3.0, 3.0) == pytest.approx(1.5, rel=1e-15)
    assert vsensor.reduced_mass(5.0, math.inf) == 5.0  # clamped: the robot's own mass, exactly
    assert isinstance(vsensor.reduced_mass(5.0, 4.4), float)
    out = vsensor.reduced_mass(np.array([[1.0], [4.0]]), np.array([1.0, 4.0, math.inf]))
    np.testing.assert_allclose(out, [[0.5, 0.8, 1.0], [0.8, 2.0, 4.0]], rtol=1e-15)
    with pytest.raises(ValueError, match="robot_mass must be a positive finite number"):
        vsensor.reduced_mass(math.inf, 4.4)
    with pytest.raises(ValueError, match="human_mass must be a positive number"):
        vsensor.reduced_mass(5.0, 0.0)


def test_site_kinematics_reduced_mass_uses_vsensor():
    q, dq = _path(UR5, n=8)
    for human_mass in (4.4, math.inf):
        kin = robots.site_kinematics(UR5, q, dq, human_mass=human_mass)
        np.testing.assert_array_equal(kin.reduced_mass, vsensor.reduced_mass(kin.effective_mass, human_mass))
        np.testing.assert_allclose(kin.energy, 0.5 * kin.reduced_mass * kin.normal_speed**2, rtol=1e-15)
    # a direction no joint moves the site along (infinite effective mass): the human's mass alone
    blocked = robots.SiteKinematics(sites=("A",), mode="worst", human_mass=4.4, position=np.zeros((2, 1, 3)),
                                    velocity=np.zeros((2, 1, 3)), axis=np.zeros((2, 1, 3)),
                                    direction=np.zeros((2, 1, 3)), normal_speed=np.zeros((2, 1)),
                                    effective_mass=np.array([[math.inf], [6.0]]))
    np.testing.assert_allclose(blocked.reduced_mass, [[4.4], [6.0 * 4.4 / 10.4]], rtol=1e-15)
