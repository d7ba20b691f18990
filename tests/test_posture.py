"""planner.optimize_posture: the optimised joint path keeps the tool path, is continuous, is certified (checked
here independently of the planner's hazard code) and is never slower than the input path's own retime."""

import math

import numpy as np
import pinocchio as pin
import pytest

import planner
import robots
import vsensor as vs

PANDA_HOME = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])
PANDA_SITES = ("panda_link3@62mm", "panda_link4@22mm", "panda_link5@18mm", "panda_link5@125mm", "panda_link7@18mm")
UR5_Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
UR5_Q1 = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])


@pytest.fixture(scope="module")
def panda_case():
    robot = robots.panda()
    R = robots.frame_pose(robot, PANDA_HOME).rotation  # tool pointing down
    q0 = robots.solve_ik(robot, pin.SE3(R, np.array([0.45, 0.15, 0.25])), PANDA_HOME)
    path = robots.cartesian_line(robot, q0, pin.SE3(R, np.array([0.45, -0.15, 0.25])), n=200)
    spec = [planner.SafetySpec(sites=PANDA_SITES, body_region="hand", contact="quasi-static"),
            planner.SafetySpec(sites=PANDA_SITES, body_region="chest", contact="transient")]
    res = planner.optimize_posture(robot, path.q, spec, knots=3, max_evaluations=40, surrogate_points=50,
                                   gridpoints=100)
    return robot, path, spec, res


def _tool_poses(robot, q):
    data = robot.model.createData()
    fid = robot.frame_id(robot.tool_frame)
    out = []
    for qk in q:
        pin.framesForwardKinematics(robot.model, data, qk)
        out.append(pin.SE3(data.oMf[fid]))
    return out


def _pose_gap(robot, traj, q_input, axis=None):
    """Largest tool position [m] and orientation [rad] gap, over the 1 kHz samples of ``traj``, to the input path
    (spline through ``q_input``, its default parameter) at the same path parameter."""
    reference = planner.as_path(q_input, robot.nq)
    assert np.allclose(reference.path_interval, traj.path.path_interval, rtol=0, atol=1e-12)
    t = np.r_[np.arange(0.0, traj.duration, 1e-3), traj.duration]
    s = traj.path_state(t)[0]
    a, b = _tool_poses(robot, traj.path(s)), _tool_poses(robot, reference(s))
    dp = max(float(np.linalg.norm(x.translation - y.translation)) for x, y in zip(a, b))
    if axis is None:
        dr = max(float(np.linalg.norm(pin.log3(y.rotation.T @ x.rotation))) for x, y in zip(a, b))
    else:
        dr = max(float(np.arccos(np.clip((x.rotation @ axis) @ (y.rotation @ axis), -1, 1))) for x, y in zip(a, b))
    return dp, dr


def _independent_check(robot, traj, sites, regions_contacts):
    """Worst ISO/TS 15066 ratio over the 1 kHz ticks and grid times of ``traj``: per site the velocity and the
    operational-space inertia from pinocchio's Jacobian and M^-1, the collision direction scanned over 180
    directions across the link axis (a lower bound of the worst direction), the exact peak by vsensor."""
    model, data = robot.model, robot.model.createData()
    t = np.unique(np.r_[np.arange(0.0, traj.duration, 1e-3), traj.duration, traj.times])
    q, qd = traj(t), traj.velocity(t)
    worst = 0.0
    for name in sites:
        site = robot.site(name)
        fid = robot.frame_id(site.frame)
        v = np.empty((t.size, 3))
        Linv = np.empty((t.size, 3, 3))
        axes = np.empty((t.size, 3))
        for k in range(t.size):
            pin.computeJointJacobians(model, data, q[k])
            pin.framesForwardKinematics(model, data, q[k])
            J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            Minv = pin.computeMinverse(model, data, q[k])
            Minv = np.triu(Minv) + np.triu(Minv, 1).T
            v[k] = J @ qd[k]
            Linv[k] = J @ Minv @ J.T
            axes[k] = data.oMf[fid].rotation @ site.axis
        for ang in np.linspace(0.0, 2 * np.pi, 180, endpoint=False):
            e1 = np.cross(axes, [0.0, 0.0, 1.0])
            bad = np.linalg.norm(e1, axis=1) < 1e-6
            e1[bad] = np.cross(axes[bad], [1.0, 0.0, 0.0])
            e1 /= np.linalg.norm(e1, axis=1)[:, None]
            e2 = np.cross(axes, e1)
            u = np.cos(ang) * e1 + np.sin(ang) * e2
            speed = np.maximum(np.einsum("ij,ij->i", u, v), 0.0)
            mass = 1.0 / np.einsum("ij,ijk,ik->i", u, Linv, u)
            for contact, human_mass, lim in regions_contacts(site):
                r = vs.peak(contact, mass, human_mass, speed)
                ratio = np.maximum(np.asarray(r.force) / lim.force, np.asarray(r.pressure) / lim.pressure)
                worst = max(worst, float(np.max(ratio)))
    return worst


def _panda_regions(site):
    hand, chest = vs.regions.HAND, vs.regions.CHEST
    return [(hand.contact(site.impactor), math.inf, hand.limits("quasi-static")),
            (chest.contact(site.impactor), chest.human_mass, chest.limits("transient"))]


def test_panda_never_slower_and_certified(panda_case):
    robot, path, spec, res = panda_case
    assert res.result.success and res.certificate.passed
    assert res.duration <= res.baseline.duration
    assert res.baseline.certificate.passed
    assert len(res.free) == 1 and "elbow" in res.free[0]
    assert set(res.rejected) <= {"joint position limits", "singular", "IK branch change", "IK did not converge",
                                 "not timeable"}
    assert all(f"({reason})" in res.note for reason in res.rejected)  # rejected candidates are reported
    assert 0.0 < res.seconds and res.evaluations > 0


def test_panda_tool_pose_held_at_every_sample(panda_case):
    robot, path, spec, res = panda_case
    assert res.optimized  # on this path the optimiser finds a faster posture: the check below is of a new path
    assert max(res.pose_error) < planner.posture.POSE_TOLERANCE
    dp, dr = _pose_gap(robot, res.trajectory, path.q)
    assert dp < 1e-5 and dr < 1e-4, (dp, dr)
    assert np.max(np.abs(res.waypoints - path.q)) > 1e-3  # the posture did change


def test_panda_independent_dense_check(panda_case):
    robot, path, spec, res = panda_case
    worst = _independent_check(robot, res.trajectory, PANDA_SITES, _panda_regions)
    assert worst <= 1.0 + 1e-6, worst
    assert worst > 0.9  # the check sees the binding contact (the scan of directions is not far from the worst)
    t, q, qd, qdd = res.trajectory.sample(1000.0)
    assert np.all(np.abs(qd) <= robot.velocity_limit * (1 + 1e-6))


def test_panda_joint_path_continuous(panda_case):
    robot, path, spec, res = panda_case
    steps = np.abs(np.diff(res.waypoints, axis=0)).max()
    assert steps < 3 * np.abs(np.diff(path.q, axis=0)).max() + 0.01
    t, q, qd, qdd = res.trajectory.sample(1000.0)
    jumps = np.abs(np.diff(q, axis=0))
    assert np.all(jumps <= robot.velocity_limit * 1e-3 * 1.001 + 1e-12)  # within the speed limit tick to tick
    assert np.all(np.abs(qdd) <= robot.acceleration_limit * (1 + 1e-6))


def test_six_joint_arm_without_free_axis_returns_plain_retime():
    robot = robots.ur5()
    path = robots.cartesian_line(robot, UR5_Q0, UR5_Q1, n=60)
    spec = planner.SafetySpec(sites=["C"], body_region="chest", contact="transient")
    res = planner.optimize_posture(robot, path.q, spec, gridpoints=60)
    assert not res.optimized and res.free == ()
    assert "no free direction" in res.note
    assert res.result is res.baseline and res.waypoints is not None


def test_ur5_free_axis_keeps_position_and_axis():
    robot = robots.ur5()
    path = robots.cartesian_line(robot, UR5_Q0, UR5_Q1, n=120)
    spec = planner.SafetySpec(sites=["A", "B", "C"], body_region="forehead", contact="transient",
                              limit_set="quasi-static")
    res = planner.optimize_posture(robot, path.q, spec, free_axis="z", knots=2, max_evaluations=10,
                                   surrogate_points=30, min_points=120, gridpoints=60)
    assert res.duration <= res.baseline.duration and res.certificate.passed
    assert res.free and "tool rotation" in res.free[0]
    if res.optimized:
        dp, dr = _pose_gap(robot, res.trajectory, path.q, axis=np.array([0.0, 0.0, 1.0]))
        assert dp < 1e-5 and dr < 1e-4


def test_bad_input():
    robot = robots.ur5()
    path = robots.cartesian_line(robot, UR5_Q0, UR5_Q1, n=20)
    spec = planner.SafetySpec(sites=["C"], body_region="chest", contact="transient")
    with pytest.raises(ValueError, match="path_tolerance"):
        planner.optimize_posture(robot, path.q, spec, path_tolerance=0.01)
    with pytest.raises(ValueError, match="free_axis"):
        planner.optimize_posture(robot, path.q, spec, free_axis="w")
    with pytest.raises(ValueError, match="knots"):
        planner.optimize_posture(robot, path.q, spec, knots=1)


def test_sparse_waypoints_and_two_free_directions():
    """40 waypoints are refined to >= 200 path points; a 7-joint arm with a free tool axis has two free directions,
    and the trajectory keeps the tool position and the axis direction of the input's spline at every 1 kHz sample."""
    robot = robots.panda()
    R = robots.frame_pose(robot, PANDA_HOME).rotation
    q0 = robots.solve_ik(robot, pin.SE3(R, np.array([0.45, 0.15, 0.25])), PANDA_HOME)
    path = robots.cartesian_line(robot, q0, pin.SE3(R, np.array([0.45, -0.15, 0.25])), n=40)
    spec = planner.SafetySpec(sites=PANDA_SITES, body_region="hand", contact="quasi-static")
    res = planner.optimize_posture(robot, path.q, spec, free_axis="z", knots=3, max_evaluations=40,
                                   surrogate_points=50, gridpoints=100)
    assert len(res.free) == 2 and "tool rotation" in res.free[1]
    assert res.duration <= res.baseline.duration and res.certificate.passed
    assert res.optimized and len(res.waypoints) >= 200 and res.times.shape == (len(res.waypoints),)
    dp, dr = _pose_gap(robot, res.trajectory, path.q, axis=np.array([0.0, 0.0, 1.0]))
    assert dp < 1e-5 and dr < 1e-4, (dp, dr)
    again = planner.retime(robot, res.waypoints, spec, times=res.times, gridpoints=100)  # as the README says
    assert again.duration == pytest.approx(res.duration, rel=1e-12)
