"""A real motion planner as the retime's client (examples/ompl_planning.py): OMPL's RRTConnect plans around a
sphere in joint space, ``planner.retime(..., path_tolerance=TOL)`` times the planner's polyline, and the timed
motion is re-checked here independently at 1 kHz: within TOL of the polyline (``planner.polyline_deviation``)
and clear of the sphere. On the UR5 and the 7-axis Panda."""

import contextlib
import importlib
import io
import os
import re
import sys

import numpy as np
import pinocchio as pin
import pytest
from ompl import util as ou

import planner

EXAMPLES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "examples")
GRIDPOINTS = 250
ROBOTS = ("ur5", "panda")


def _example():
    sys.path.insert(0, EXAMPLES)
    try:
        return importlib.import_module("ompl_planning")
    finally:
        sys.path.remove(EXAMPLES)


op = _example()
ou.setLogLevel(ou.LOG_WARN)


@pytest.fixture(scope="module")
def runs():
    """The example's ``main`` once per robot: its printed text and its :class:`Outcome`."""
    done = {}

    def get(name):
        if name not in done:
            text = io.StringIO()
            with contextlib.redirect_stdout(text):
                outcome = op.main(["--robot", name, "--gridpoints", str(GRIDPOINTS)])
            done[name] = (text.getvalue(), outcome)
        return done[name]

    return get


@pytest.mark.parametrize("name", ROBOTS)
def test_planned_path_retimed_within_the_corridor_and_clear_of_the_sphere(runs, name):
    out, o = runs(name)
    robot, result, tol = o.robot, o.result, o.tolerance
    assert robot.nq == (6 if name == "ur5" else 7)
    # the planner had work to do: the straight joint move hits the sphere, the planned one keeps the clearance
    home, goal = o.plan.waypoints[0], o.plan.waypoints[-1]
    free = op.SphereChecker(robot, o.sphere, clearance=0.0)
    assert op.check_polyline(free, [home, goal], o.plan.step) < 0
    assert len(o.plan.waypoints) >= 3 and o.plan.polyline_margin > o.clearance
    assert tol == pytest.approx(o.clearance / (2 * op.lipschitz_bound(robot)))

    assert result.success and result.certificate.passed
    entries = result.certificate.of("path")
    assert len(entries) == 1
    (corridor,) = entries
    assert corridor.passed and corridor.tolerance == pytest.approx(tol)
    assert 0 < corridor.max_deviation <= tol and corridor.ratio <= 1.0
    assert result.duration >= result.kinematic_duration > 0

    # independent re-check of every 1 kHz sample: in the corridor, and clear of the sphere (clearance 0)
    t, q, qd, qdd = result.trajectory.sample(1000.0)
    assert len(t) == pytest.approx(result.duration * 1000 + 1, abs=1.5)
    np.testing.assert_allclose(q[[0, -1]], [home, goal], atol=1e-9)
    deviation = planner.polyline_deviation(q, o.plan.waypoints)
    assert deviation.shape == (len(t),) and np.all(deviation <= tol)
    margins = free.margins(q)
    assert np.all(margins > 0.0)
    np.testing.assert_array_equal(margins, o.margins)
    # the guarantee: every sample keeps at least the margin the Lipschitz bound promises (> 0)
    assert margins.min() >= o.plan.polyline_margin - o.lipschitz * (o.plan.step / 2 + deviation.max()) - 1e-9

    # what the example prints
    assert "certified: True" in out and "every sample clear of the sphere: True" in out
    printed = float(re.search(r"min margin to the sphere (-?[\d.]+) mm", out).group(1))
    assert printed == pytest.approx(margins.min() * 1e3, abs=0.006)
    dur, kin = (float(x) for x in re.search(r"duration ([\d.]+) s, kinematic-only ([\d.]+) s", out).groups())
    assert dur == pytest.approx(result.duration, abs=6e-4) and kin == pytest.approx(result.kinematic_duration, abs=6e-4)
    assert "passed: True" in out


def test_a_plain_spline_through_the_sparse_waypoints_leaves_the_corridor(runs):
    """Without ``path_tolerance`` the retime's cubic spline through the planner's few vertices swings past the
    corners, far outside TOL: the reason for the option."""
    _, o = runs("ur5")
    assert len(o.plan.waypoints) <= 6  # sparse: a corner path, not a dense sampling
    spec = planner.SafetySpec(sites=["A", "B", "C"], body_region="forehead", contact="transient",
                              limit_set="quasi-static")
    with pytest.warns(planner.PathWarning, match="leaves their polyline"):
        plain = planner.retime(o.robot, o.plan.waypoints, spec, gridpoints=GRIDPOINTS)
    assert plain.success and plain.certificate.passed and not plain.certificate.of("path")  # certified, no corridor
    _, q, _, _ = plain.trajectory.sample(1000.0)
    deviation = planner.polyline_deviation(q, o.plan.waypoints)
    assert deviation.max() > 5 * o.tolerance
    assert np.all(planner.polyline_deviation(o.plan.waypoints, o.plan.waypoints) <= 1e-12)  # the vertices are on it


@pytest.mark.parametrize("name", ("ur5", "panda", "iiwa14"))
def test_lipschitz_bound_holds(name):
    """No link point moves more than L ||dq||_inf, for small and large joint moves, and the sphere margin changes
    no faster; L as the example's docstring quotes it."""
    import scenarios  # importable: the example module put examples/ on the import path once

    robot, sc = scenarios.load(name)
    L = op.lipschitz_bound(robot)
    assert L == pytest.approx({"ur5": 3.52, "panda": 3.85, "iiwa14": 3.87}[name], abs=0.006)
    checker = op.SphereChecker(robot, op.Sphere(np.array([0.4, -0.3, 0.3]), 0.1))
    rng = np.random.default_rng(7)
    lo, hi = robot.position_limits.T
    worst = 0.0
    for scale in (1e-3, 0.1, 1.0):
        for _ in range(100):
            q0 = rng.uniform(lo, hi)
            q1 = np.clip(q0 + scale * rng.uniform(-1, 1, robot.nq), lo, hi)
            dq = np.max(np.abs(q1 - q0))
            (a0, b0), (a1, b1) = checker.segments(q0), checker.segments(q1)
            moved = max(np.linalg.norm(a1 - a0, axis=1).max(), np.linalg.norm(b1 - b0, axis=1).max())
            worst = max(worst, moved / (L * dq))
            assert abs(checker.margin(q1) - checker.margin(q0)) <= L * dq + 1e-12
    assert 0.05 < worst <= 1.0


def test_segment_distance_is_exact():
    """The checker's capsule distance against pinocchio placements and a fine sampling of each link segment."""
    import scenarios

    robot, sc = scenarios.load("panda")
    sphere = op.Sphere(np.array([0.3, -0.2, 0.5]), 0.05)
    checker = op.SphereChecker(robot, sphere)
    q = np.array(sc.home)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    s = np.linspace(0, 1, 20001)[:, None]
    expected = []
    for seg in robot.links:
        M = data.oMf[robot.model.getFrameId(seg.frame)]
        pts = np.array([M.act(p) for p in seg.start + s * (seg.end - seg.start)])
        expected.append(np.linalg.norm(pts - sphere.centre, axis=1).min() - sphere.radius - seg.radius)
    np.testing.assert_allclose(checker.link_margins(q), expected, atol=1e-6)


def test_same_seed_same_plan(runs):
    """OMPL's seed makes the plan reproducible within one process: planning again with the example's seed, after
    other plans drew random numbers, gives the example's path again (a second seeding resets OMPL's seed
    generator)."""
    import scenarios

    _, o = runs("ur5")
    sc = scenarios.SCENARIOS["ur5"]
    checker = op.SphereChecker(o.robot, o.sphere, clearance=o.clearance)
    again = op.plan(o.robot, np.array(sc.home), np.array(sc.goal), checker, step=o.plan.step, seed=1)
    np.testing.assert_array_equal(again.waypoints, o.plan.waypoints)
    assert again.raw_vertices == o.plan.raw_vertices and again.simplified == o.plan.simplified
