"""The online override a controller can follow: ramped within the joint limits, and the separation condition
held at every replayed tick, checked here independently (finite differences of the replayed positions, site
kinematics from pinocchio frames, clause 5.5.4 written out)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.interpolate import BPoly

import planner
import robots
from planner import ssm
from vsensor_cli import main as cli

Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
Q1 = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])
SPEC = planner.SafetySpec(sites=["A", "B", "C"], body_region="forehead", contact="transient",
                          limit_set="quasi-static")
FAST_SENSOR = ssm.SeparationModel(reaction_time=0.08, intrusion_distance=0.85)
RATE = 1000.0


@pytest.fixture(scope="module")
def robot():
    return robots.ur5()


@pytest.fixture(scope="module")
def samples(robot):
    """The joint-limits-only motion of the paper path (the fastest the robot may go), sampled at 100 Hz so
    that its quintic interpolation keeps the joint limits."""
    path = robots.cartesian_line(robot, Q0, Q1, n=50).q
    fast = planner.retime(robot, path, SPEC, gridpoints=400).kinematic_trajectory
    out = planner.sample_output(robot, fast, [planner.JointLimitConstraint(robot)], 100.0)
    assert out.certificate.passed
    return out


def _track(gaps, fps=20.0, duration=5.0):
    """Head and hand of a person beside the path (y = -0.69 m is the sites' reach), ``gaps(t)`` [m] away, for
    ``duration`` [s] (then held there)."""
    t = np.arange(0.0, duration, 1.0 / fps)
    y = -0.69 - gaps(t)
    head = np.stack([np.full_like(y, -0.3), y, np.full_like(y, 1.6)], axis=1)
    hand = np.stack([np.full_like(y, -0.3), y + 0.3, np.full_like(y, 1.0)], axis=1)
    return t, np.stack([head, hand], axis=1)


VH = ssm.HUMAN_SPEED
EXAMPLE = _track(lambda t: np.where(t < 2 * 2.0 / VH, 0.5 + np.abs(2.0 - VH * t), 2.5))  # to 0.5 m and back
WALK_UP = _track(lambda t: np.maximum(3.0 - VH * t, 0.4), duration=2.0)                 # up to 0.4 m, stays


def _replayed_positions(samples, tau):
    spline = BPoly.from_derivatives(samples.t, np.stack([samples.q, samples.qd, samples.qdd], axis=1))
    return spline, spline(tau)


def _check_joint_limits(robot, samples, run):
    """Finite differences of the replayed positions at the tick rate, not the replay's own numbers."""
    _, q = _replayed_positions(samples, run.tau)
    dt = 1.0 / RATE
    vel = (q[2:] - q[:-2]) / (2.0 * dt)
    acc = (q[2:] - 2.0 * q[1:-1] + q[:-2]) / dt**2
    assert np.all(np.abs(vel) <= robot.velocity_limit * (1.0 + 1e-6))
    assert np.all(np.abs(acc) <= robot.acceleration_limit * (1.0 + 1e-3))
    return acc


def _check_separation(robot, samples, run, points, times, model, reach=0.0):
    """SSM only: at every tick, every site closing in on a point keeps clause 5.5.4,
    (v + v_h) T_r + v^2/(2a) + v_h v/a <= d - r - (C + Z_d + Z_r), for the latest frame; with ``reach`` > 0
    for the points of the frame and those ``reach`` away along the axes, ``reach`` more uncertainty.
    Returns the largest excess [m] (<= 0)."""
    spline, q = _replayed_positions(samples, run.tau)
    v_joint = run.override[:, None] * spline.derivative()(run.tau)
    model_, data = robot.model, robot.model.createData()
    a, vh, tr = model.deceleration, model.human_speed, model.reaction_time
    margin = model.intrusion_distance + model.sensor_uncertainty + model.robot_uncertainty + reach
    offsets = np.concatenate([np.zeros((1, 3)), reach * np.eye(3), -reach * np.eye(3)]) if reach else np.zeros((1, 3))
    # braking towards the aim: the condition on the latest frame is checked without reach
    ticks = np.flatnonzero(~(run.override > run.target)) if reach else np.arange(run.t.size)
    frames = np.maximum(np.searchsorted(times, run.t[ticks], side="right") - 1, 0)
    pts = (points[frames][:, :, None, :] + offsets).reshape(ticks.size, -1, 3)  # (ticks, points, 3)
    sites = [robot.sites[name] for name in SPEC.sites]
    fids = [model_.getFrameId(site.frame) for site in sites]
    x, v = np.empty((len(sites), ticks.size, 3)), np.empty((len(sites), ticks.size, 3))
    for i, n in enumerate(ticks):  # site positions and velocities from pinocchio's frames, tick by tick
        pin.forwardKinematics(model_, data, q[n], v_joint[n])
        pin.updateFramePlacements(model_, data)
        for j, fid in enumerate(fids):
            x[j, i] = data.oMf[fid].translation
            v[j, i] = pin.getFrameVelocity(model_, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
    worst = -math.inf
    for j, site in enumerate(sites):
        diff = pts - x[j][:, None, :]
        dist = np.linalg.norm(diff, axis=2)
        closing = np.einsum("tk,tpk->tp", v[j], diff) / dist
        gap = np.maximum(dist - site.impactor.radius - margin, 0.0)
        need = (closing + vh) * tr + closing**2 / (2 * a) + vh * closing / a
        excess = (need - gap)[closing > 0.0]
        if excess.size:
            worst = max(worst, float(excess.max()))
    assert worst <= 1e-9
    return worst


def test_ramp_override_closed_forms():
    """One joint, no path curvature: a step of the override changes the joint speed by q' dk, so the step is
    at most a_max dt / |q'| (acceleration), and the override at most v_max / |q'| (velocity)."""
    dt, qp = 2e-3, np.array([2.0])
    vmax, amax = np.array([3.0]), np.array([4.0])
    k, limited, within = ssm.ramp_override(0.2, 1.0, qp, [0.0], dt, vmax, amax)
    assert limited and within and k == pytest.approx(0.2 + 4.0 * dt / 2.0, rel=1e-12)
    k, limited, _ = ssm.ramp_override(0.9, 0.1, qp, [0.0], dt, vmax, amax)  # braking: the same bound, down
    assert limited and k == pytest.approx(0.9 - 4.0 * dt / 2.0, rel=1e-12)
    k, limited, _ = ssm.ramp_override(0.0, 1.0, qp, [0.0], dt, [1.0], [1e9])      # velocity-bound: v_max / q'
    assert limited and k == pytest.approx(0.5, rel=1e-12)
    # at rest (q' = 0) any target is reached at once: no joint moves
    assert ssm.ramp_override(1.0, 0.0, [0.0], [0.0], dt, vmax, amax) == (0.0, False, True)
    # a small step is the target itself
    assert ssm.ramp_override(0.5, 0.5005, qp, [0.0], dt, vmax, amax) == (0.5005, False, True)
    # curvature: q'' k^2 takes part of the budget; at q'' = a_max and k = 1 the override may not rise
    k, limited, within = ssm.ramp_override(1.0, 1.0, qp, [5.0], dt, vmax, amax)
    assert (k, limited, within) == (1.0, True, False)  # the nominal itself is beyond the limit there
    with pytest.raises(ValueError, match="overrides must lie in"):
        ssm.ramp_override(1.2, 1.0, qp, [0.0], dt, vmax, amax)
    with pytest.raises(ValueError, match="dt must be"):
        ssm.ramp_override(0.5, 1.0, qp, [0.0], 0.0, vmax, amax)


@pytest.mark.parametrize("track,finishes", [(EXAMPLE, True), (WALK_UP, False)], ids=["example", "walk-up"])
def test_replay_ssm_only_keeps_joint_limits_and_separation(robot, samples, track, finishes):
    times, points = track
    run = ssm.replay(robot, samples.t, samples.q, times, points, SPEC, FAST_SENSOR, qd=samples.qd, qdd=samples.qdd,
                     rate=RATE, pfl=False)
    assert run.finished is finishes and run.passed is finishes
    assert run.separation_held.all() and run.within_limits.all()
    assert run.override.min() == 0.0 and run.limited.any()  # it stopped for the person, ramping
    acc = _check_joint_limits(robot, samples, run)
    assert np.max(np.abs(acc) / robot.acceleration_limit) > 0.9  # the ramps do use the joint limits
    worst = _check_separation(robot, samples, run, points, times, FAST_SENSOR)
    # the override aims at the person anywhere within v_h (frame interval + tick) of the frame, and no further:
    # written out here, that condition binds (the override is not slower than it has to be)
    reach = FAST_SENSOR.human_speed * (np.max(np.diff(times)) + 1.0 / RATE)
    assert -reach - 0.01 < worst
    assert -1e-6 < _check_separation(robot, samples, run, points, times, FAST_SENSOR, reach=reach)
    # no step: the override never changes by more than the joint limits allow in one tick (here < 1 %)
    assert np.max(np.abs(np.diff(run.override))) < 0.01


@pytest.mark.parametrize("track", [EXAMPLE, WALK_UP], ids=["example", "walk-up"])
def test_replay_with_pfl_keeps_joint_limits_and_separation(robot, samples, track):
    times, points = track
    run = ssm.replay(robot, samples.t, samples.q, times, points, SPEC, FAST_SENSOR, qd=samples.qd, qdd=samples.qdd,
                     rate=RATE)
    assert run.passed and 0.0 < run.override.min() < 0.6  # slowed down, never stopped: contact at v_PFL is safe
    _check_joint_limits(robot, samples, run)
    assert np.all(run.override <= run.allowed * (1 + 1e-9))
    # the bound is the library's override at the tick's state and the latest frame (spot checks)
    spline, q = _replayed_positions(samples, run.tau)
    for n in range(0, run.t.size, 211):
        frame = max(int(np.searchsorted(times, run.t[n], side="right")) - 1, 0)
        expect = ssm.speed_override(robot, q[n], spline.derivative()(run.tau[n]), points[frame], SPEC, FAST_SENSOR)
        assert run.allowed[n] == pytest.approx(expect, rel=1e-9)
        assert run.target[n] <= run.allowed[n] * (1 + 1e-12)


def test_replay_flags_a_person_faster_than_the_model(robot, samples):
    """Walking up at 2.5 m/s (above the model's 1.6 m/s) the ramp cannot follow the bound down everywhere:
    those ticks are flagged and the replay does not pass."""
    times, points = _track(lambda t: np.where(t < 1.6, 0.5 + np.abs(2.0 - 2.5 * t), 2.5))
    run = ssm.replay(robot, samples.t, samples.q, times, points, SPEC, FAST_SENSOR, qd=samples.qd, qdd=samples.qdd,
                     rate=RATE)
    assert run.finished and not run.separation_held.all() and not run.passed
    assert run.within_limits.all()  # the joint limits are never given up for it


def test_cli_replay_reports_and_exits_1_when_the_separation_is_not_held(robot, samples, tmp_path, capsys):
    traj = tmp_path / "traj.csv"
    names = list(robot.joint_names)
    with open(traj, "w") as fh:
        fh.write(",".join(["t"] + names + [f"qd_{n}" for n in names] + [f"qdd_{n}" for n in names]) + "\n")
        for k in range(samples.t.size):
            fh.write(",".join(repr(float(v)) for v in np.r_[samples.t[k], samples.q[k], samples.qd[k],
                                                             samples.qdd[k]]) + "\n")
    common = ["--sites", "A,B,C", "--contact", "transient", "--limits", "quasi-static", "--reaction-time", "0.08",
              "--intrusion-distance", "0.85", "--rate", "1000"]
    for name, track, code in (("ok", EXAMPLE, 0), ("fast", _track(lambda t: np.where(t < 1.6, 0.5 + np.abs(
            2.0 - 2.5 * t), 2.5)), 1)):
        human = tmp_path / f"{name}.csv"
        with open(human, "w") as fh:
            fh.write("t,x0,y0,z0,x1,y1,z1\n")
            for ti, pts in zip(*track):
                fh.write(",".join(repr(float(v)) for v in np.r_[ti, pts.ravel()]) + "\n")
        assert cli.main(["replay", str(traj), str(human), *common, "--out-dir", str(tmp_path / name)]) == code
        out = capsys.readouterr().out
        assert ("separation condition held at every tick" in out) is (code == 0)
        assert "joint velocity and acceleration limits held at every tick" in out
        data = np.loadtxt(tmp_path / name / "override.csv", delimiter=",", skiprows=1)
        assert data.shape[1] == 5 and np.all(data[:, 3] <= data[:, 4] * (1 + 1e-12))  # target <= allowed
