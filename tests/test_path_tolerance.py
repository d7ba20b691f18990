"""Path tolerance: blended polylines, their distance to the waypoints' polyline, and the retime that keeps to it."""

import math
import pickle
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import planner
import robots
from planner.blend import (BLEND_SHARE, PathWarning, blended_path, polyline_deviation, segment_distance, simplify,
                           spline_warnings)

SPEC = planner.SafetySpec(sites=["A", "B", "C"], body_region="forehead", contact="transient", limit_set="quasi-static")
Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
Q1 = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])
# a planner-like path: sparse, with sharp corners (one of 90 degrees in joints 0/1, one turning back by ~150 degrees)
CORNERS = np.array([Q0, Q0 + [0.6, 0.0, 0, 0, 0, 0], Q0 + [0.6, 0.6, 0, 0, 0, 0], Q0 + [0.1, 0.3, 0.05, 0, 0, 0],
                    Q1])


@pytest.fixture(scope="module")
def ur5():
    return robots.ur5()


def brute_distance(q, w):
    """Exact distance of each configuration to the polyline: segment_distance to every segment, the minimum."""
    q = np.atleast_2d(q)
    n, m = q.shape[0], w.shape[0] - 1
    d = segment_distance(np.repeat(q, m, axis=0), np.tile(w[:-1], (n, 1)), np.tile(w[1:], (n, 1)))
    return d.reshape(n, m).min(axis=1)


# ------------------------------------------------------------------------------------------------ distances

def test_segment_distance_against_a_dense_search():
    rng = np.random.default_rng(3)
    x, a, b = (rng.normal(size=(40, 7)) for _ in range(3))
    t = np.linspace(0.0, 1.0, 100_001)
    dense = np.array([np.min(np.max(np.abs(x[i] - a[i] - t[:, None] * (b[i] - a[i])), axis=1)) for i in range(40)])
    exact = segment_distance(x, a, b)
    step = np.max(np.abs(b - a), axis=1) * (t[1] - t[0])
    assert np.all(exact <= dense + 1e-12)
    assert np.all(dense <= exact + step)


def test_segment_distance_closed_forms():
    # a point beside the middle of the segment from 0 to (2, 0): its y offset; beyond the end: to the end point
    assert segment_distance([[1.0, 0.3]], [[0.0, 0.0]], [[2.0, 0.0]])[0] == pytest.approx(0.3)
    assert segment_distance([[3.0, 0.5]], [[0.0, 0.0]], [[2.0, 0.0]])[0] == pytest.approx(1.0)
    # diagonal segment: from (1, 0) the best t balances |1 - t| and |t|: 0.5
    assert segment_distance([[1.0, 0.0]], [[0.0, 0.0]], [[1.0, 1.0]])[0] == pytest.approx(0.5)
    # degenerate segment (a point): the infinity-norm distance to it
    assert segment_distance([[1.0, -2.0]], [[0.0, 0.0]], [[0.0, 0.0]])[0] == pytest.approx(2.0)


def test_polyline_deviation_is_an_upper_bound_within_resolution():
    rng = np.random.default_rng(5)
    w = np.cumsum(rng.normal(size=(30, 6)) * 0.2, axis=0)
    q = w[rng.integers(0, 29, 500)] + rng.normal(size=(500, 6)) * 0.05
    exact = brute_distance(q, w)
    for res in (1e-4, 1e-2):
        d = polyline_deviation(q, w, resolution=res)
        assert np.all(d >= exact - 1e-12)
        assert np.all(d <= exact + res / 2 + 1e-12)
    on = w[:-1] + 0.37 * np.diff(w, axis=0)
    assert np.max(polyline_deviation(on, w)) < 1e-12


def test_simplify_keeps_corners_and_drops_noise():
    rng = np.random.default_rng(2)
    line = np.linspace(0.0, 1.0, 400)[:, None] * np.array([1.0, -0.5, 0.8])
    corner = np.vstack([line, line[-1] + line[1:] @ np.diag([-1.0, 1.0, 1.0])[:, [1, 0, 2]]])
    noisy = corner + rng.normal(scale=1e-4, size=corner.shape)
    kept = simplify(noisy, 2e-3)
    assert kept[0] == 0 and kept[-1] == noisy.shape[0] - 1
    assert kept.size <= 6  # ends, the corner (and a point or two by it)
    assert np.min(np.abs(kept - 399)) <= 2
    # every dropped waypoint is within epsilon of the kept polyline
    assert np.max(brute_distance(noisy, noisy[kept])) <= 2e-3


# ------------------------------------------------------------------------------------------------ blended paths

def test_right_angle_corner_closed_form():
    # corner (1, 0) between (0, 0)->(1, 0) and (1, 0)->(1, 1): the arc's farthest point from both segments is its
    # midpoint, at r (1 - 1/sqrt 2) from each (infinity norm), so r = 0.9 tol / (1 - 1/sqrt 2); L = r
    w = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    tol = 0.01
    p = blended_path(w, tol)
    r = BLEND_SHARE * tol / (1 - 1 / math.sqrt(2))
    assert p.path_interval[1] == pytest.approx(2 * (1 - r) + r * math.pi / 2, rel=1e-3)
    s_mid = 1 - r + r * math.pi / 4
    assert np.linalg.norm(p(s_mid, 2)) == pytest.approx(1 / r, rel=1e-3)
    assert p(s_mid) == pytest.approx([1 - r + r / math.sqrt(2), r - r / math.sqrt(2)], rel=1e-3)
    assert np.max(polyline_deviation(p(np.linspace(0, p.path_interval[1], 20001)), w)) == pytest.approx(0.9 * tol,
                                                                                                       rel=5e-3)


def test_collinear_waypoints_give_the_straight_line():
    w = np.array([[0.0, 0.0, 0.0], [0.5, 1.0, -0.5], [1.0, 2.0, -1.0]])
    p = blended_path(w, 0.01)
    assert p.path_interval[1] == pytest.approx(np.linalg.norm(w[-1] - w[0]))
    s = np.linspace(0, p.path_interval[1], 101)
    assert np.allclose(p(s, 2), 0.0)
    assert np.allclose(p(s), w[0] + s[:, None] * (w[-1] - w[0]) / np.linalg.norm(w[-1] - w[0]))


polylines = st.integers(2, 7).flatmap(lambda dof: st.lists(
    st.lists(st.floats(-1.0, 1.0), min_size=dof, max_size=dof), min_size=2, max_size=5))


@settings(max_examples=30, deadline=None)
@given(polylines, st.floats(5e-3, 0.2))
def test_blended_path_keeps_the_corridor_and_is_smooth(points, tol):
    w = np.array(points)
    steps = np.max(np.abs(np.diff(w, axis=0)), axis=1)
    if np.any(steps < 1e-3):
        return  # duplicates are dropped; tested apart
    d = np.diff(w, axis=0)
    u = d / np.linalg.norm(d, axis=1)[:, None]
    if np.any(np.sum(u[1:] * u[:-1], axis=1) < -1 + 1e-6):
        return  # reversals raise (tested apart)
    p = blended_path(w, tol)
    S = p.path_interval[1]
    s = np.linspace(0.0, S, int(np.ceil(S / (tol / 10))) + 2)
    q, dq, ddq = p(s), p(s, 1), p(s, 2)
    assert np.abs(q[0] - w[0]).max() < 1e-12 and np.abs(q[-1] - w[-1]).max() < 1e-9
    assert np.allclose(np.linalg.norm(dq, axis=1), 1.0)
    # the corridor at the samples (exact distance) and between them (unit speed: at most half a spacing more)
    assert np.max(brute_distance(q, w)) + (s[1] - s[0]) / 2 <= tol
    assert p.max_deviation <= tol
    # C1: the tangent is the derivative of q (central differences, away from the step of d2q/ds2 at junctions)
    h = 1e-6
    mid = s[1:-1]
    fd = (p(mid + h) - p(mid - h)) / (2 * h)
    assert np.max(np.abs(fd - p(mid, 1))) < 1e-4 + 2 * h * np.max(np.linalg.norm(ddq, axis=1))
    assert np.max(np.abs(np.diff(q, axis=0))) <= (s[1] - s[0]) * (1 + 1e-9)  # no jump in q


def test_reversal_and_bad_tolerances_raise():
    w = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]])
    with pytest.raises(ValueError, match="reverses at waypoint 1"):
        blended_path(w, 0.01)
    for bad in (0, -0.1, float("nan"), float("inf"), "0.1", True, None):
        with pytest.raises(ValueError, match="path_tolerance"):
            blended_path(np.array([[0.0, 0.0], [1.0, 1.0]]), bad)
    with pytest.raises(ValueError, match="at least 2 distinct"):
        blended_path(np.zeros((4, 3)), 0.01)


def test_blended_path_pickles():
    p = blended_path(CORNERS, 0.01)
    p2 = pickle.loads(pickle.dumps(p))
    s = np.linspace(*p.path_interval, 77)
    for order in (0, 1, 2):
        assert np.array_equal(p(s, order), p2(s, order))


# ------------------------------------------------------------------------------------------------ retime

@pytest.fixture(scope="module")
def corner_results(ur5):
    return {tol: planner.retime(ur5, CORNERS, SPEC, path_tolerance=tol, gridpoints=200) for tol in (0.002, 0.05)}


@pytest.mark.parametrize("tol", [0.002, 0.05])
def test_retime_keeps_the_corridor_at_every_ms(ur5, corner_results, tol):
    res = corner_results[tol]
    assert res.success and res.certificate.passed
    (entry,) = res.certificate.of("path")
    assert entry.passed and entry.tolerance == tol and entry.max_deviation <= tol
    assert entry.samples == res.certificate.samples
    t = np.r_[np.arange(0.0, res.duration, 1e-3), res.duration]
    d = brute_distance(res.trajectory(t), CORNERS)
    assert np.max(d) <= tol
    assert np.max(d) > 0.5 * tol  # the corners use the tolerance (a real blend, not a stop at each corner)
    settings_ = res.certificate.settings["path"]
    assert settings_["tolerance_rad"] == tol and np.array_equal(settings_["waypoints"], CORNERS)
    assert settings_["path"]["corners_kept"] == 3


def test_a_larger_tolerance_is_not_slower(corner_results):
    assert corner_results[0.05].duration <= corner_results[0.002].duration * 1.001
    assert corner_results[0.05].kinematic_duration < corner_results[0.002].kinematic_duration


def test_written_samples_keep_the_corridor(ur5, corner_results):
    res = corner_results[0.002]
    out = planner.sample_output(ur5, res.trajectory, res.constraints, 1000.0)
    (entry,) = out.certificate.of("path")
    assert out.certificate.passed and entry.passed
    assert np.max(brute_distance(out.q, CORNERS)) <= 0.002


def test_certify_fails_a_trajectory_outside_the_corridor(ur5, corner_results):
    # the same corridor checked on the spline through the same waypoints: it cuts the corners
    spline = planner.time_optimal(ur5, CORNERS, gridpoints=200)
    corridor = [c for c in corner_results[0.002].constraints if c.kind == "path"]
    cert = planner.certify(ur5, spline, corridor)
    (entry,) = cert.of("path")
    assert not cert.passed and not entry.passed
    t = np.r_[np.arange(0.0, spline.duration, 1e-3), spline.duration]
    assert entry.max_deviation == pytest.approx(np.max(brute_distance(spline(t), CORNERS)), rel=1e-3)
    assert "corridor" in entry.summary()


def test_ssm_retime_takes_the_tolerance(ur5):
    zone = planner.ssm.PointZone([0.3, -0.6, 0.3])
    res = planner.ssm.retime(ur5, CORNERS, SPEC, zone, path_tolerance=0.01, gridpoints=150)
    assert res.success
    (entry,) = res.certificate.of("path")
    assert entry.passed and entry.max_deviation <= 0.01


def test_tolerance_needs_waypoints(ur5):
    with pytest.raises(ValueError, match="needs waypoints"):
        planner.retime(ur5, lambda s: Q0 + s[:, None] * (Q1 - Q0), SPEC, path_tolerance=0.01, gridpoints=50)
    with pytest.raises(ValueError, match="path_tolerance"):
        planner.retime(ur5, CORNERS, SPEC, path_tolerance=-1.0, gridpoints=50)


# ------------------------------------------------------------------------------------------------ noisy input

def _noisy_line(n=2000, sigma=1e-4, seed=1):
    base = Q0 + np.linspace(0.0, 1.0, n)[:, None] * (Q1 - Q0)
    return base, base + np.random.default_rng(seed).normal(scale=sigma, size=base.shape)


def test_noisy_dense_input_is_smoothed_within_the_tolerance(ur5):
    base, noisy = _noisy_line()
    clean = planner.time_optimal(ur5, base[[0, -1]], gridpoints=200).duration
    smooth = planner.retime(ur5, noisy, SPEC, path_tolerance=1e-3, gridpoints=200)
    assert smooth.success and smooth.certificate.of("path")[0].passed
    # the straight line's own kinematic duration, within the little the 0.45 mrad corridor leaves of the noise
    assert smooth.kinematic_duration < clean * 1.05
    assert smooth.trajectory.path.kept.size < 20


def test_spline_warnings():
    base, noisy = _noisy_line()
    msgs = spline_warnings(noisy, planner.as_path(noisy, 6))
    assert len(msgs) == 1 and "zig-zag" in msgs[0] and "path_tolerance (e.g. 0.0005 rad)" in msgs[0]
    assert "noise of about 0.0001 rad" in msgs[0]
    assert spline_warnings(base, planner.as_path(base, 6)) == []
    # a smooth dense curve (no noise): no warning
    s = np.linspace(0.0, 1.0, 500)[:, None]
    curve = Q0 + np.hstack([np.sin(2 * s), np.cos(3 * s), s ** 2, s, -s, 0 * s])
    assert spline_warnings(curve, planner.as_path(curve, 6)) == []
    msgs = spline_warnings(CORNERS, planner.as_path(CORNERS, 6))
    assert len(msgs) == 1 and "leaves their polyline by up to" in msgs[0]
    d = float(msgs[0].split("up to ")[1].split(" rad")[0])
    spline = planner.as_path(CORNERS, 6)
    s = np.linspace(*spline.path_interval, 20001)
    assert d == pytest.approx(np.max(brute_distance(spline(s), CORNERS)), rel=0.05)


def test_retime_warns_once_per_problem_and_not_with_a_tolerance(ur5):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        planner.retime(ur5, CORNERS, SPEC, gridpoints=100)
    assert [w.category for w in caught] == [PathWarning]
    with warnings.catch_warnings():
        warnings.simplefilter("error", PathWarning)
        planner.retime(ur5, CORNERS, SPEC, path_tolerance=0.01, gridpoints=100)


def test_polyline_pickles_without_its_tree():
    from planner.blend import Polyline

    line = Polyline(CORNERS, resolution=1e-4)
    q = CORNERS[:-1] + 0.3 * np.diff(CORNERS, axis=0) + 0.01
    before = line.deviation(q)
    blob = pickle.dumps(line)
    assert len(blob) < 10_000  # the sampled points (tens of thousands) are not shipped
    assert np.array_equal(pickle.loads(blob).deviation(q), before)


def test_grid_holds_every_blend(corner_results):
    from planner.blend import grid_of

    for res in corner_results.values():
        grid = res.trajectory.gridpoints
        arcs = res.trajectory.path.arcs
        assert arcs.shape[0] == 3 and grid.size <= 200
        for a, b in arcs:  # start, middle and end of each arc are grid points
            assert np.min(np.abs(grid - a)) < 1e-12 and np.min(np.abs(grid - b)) < 1e-12
            assert np.min(np.abs(grid - (a + b) / 2)) < 1e-12
    # a spline, or too many arcs for the grid: uniform
    spline = planner.as_path(CORNERS, 6)
    assert np.array_equal(grid_of(spline, 50), np.linspace(*spline.path_interval, 50))
    assert np.array_equal(grid_of(corner_results[0.05].trajectory.path, 12),
                          np.linspace(*corner_results[0.05].trajectory.path.path_interval, 12))
