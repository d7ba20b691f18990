"""The retime engine: power and force limiting and speed and separation monitoring combined in one retime,
certified by an independent evaluation; failures that keep their evidence; the library and the command line
certifying the same samples identically; and the structure (no private names imported across modules)."""

from __future__ import annotations

import ast
import json
import pathlib

import numpy as np
import pytest

import planner
import robots
import vsensor as vs
from planner import ssm
from test_planner import HUMAN_MASS, site_quantities, worst_direction_scan
from test_ssm import FAST, SPEC, independent_allowed, operator, site_state
from vsensor_cli import main as cli

# the paths here are via points a spline is meant to pass through, not a planner's polyline: the warning that
# the spline leaves their polyline is expected (tests/test_path_tolerance.py checks it)
pytestmark = pytest.mark.filterwarnings("ignore:the spline through the")

Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
Q1 = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])
GRID = 200
ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def robot():
    return robots.ur5()


@pytest.fixture(scope="module")
def waypoints(robot):
    return robots.cartesian_line(robot, Q0, Q1, n=50).q


@pytest.fixture(scope="module")
def combined(robot, waypoints):
    """PFL everywhere (any contact within the limits) and SSM against an operator 0.5 m from the path (fast
    sensor, no contact allowed with the operator: stop before reaching them), in one retime, and each alone
    on the same path and grid."""
    zone = operator(0.5)
    zones = ssm.ZoneConstraint(robot, SPEC, [zone], FAST, pfl=False)
    both = planner.retime(robot, waypoints, [SPEC, zones], gridpoints=GRID)
    pfl = planner.retime(robot, waypoints, SPEC, gridpoints=GRID)
    ssm_only = ssm.retime(robot, waypoints, SPEC, [zone], separation=FAST, pfl=False, gridpoints=GRID)
    return zone, both, pfl, ssm_only


def _dense(traj, per_interval=20, rate=2000.0):
    t_grid = traj.times
    frac = np.arange(per_interval) / per_interval
    return np.unique(np.r_[(t_grid[:-1, None] + np.diff(t_grid)[:, None] * frac).ravel(),
                           np.arange(0.0, traj.duration, 1.0 / rate), traj.duration])


def test_combined_retime_certified_by_an_independent_evaluation(robot, combined):
    zone, both, pfl, ssm_only = combined
    cert = both.certificate
    assert both.success and both.status == 0 and cert.passed
    assert {h.site for h in cert.hazards} == {"A", "B", "C"} and {z.site for z in cert.zones} == {"A", "B", "C"}
    assert set(cert.settings) >= {"pfl", "ssm", "robot", "armature_kg_m2", "interpolation"}
    traj = both.trajectory
    t = _dense(traj)
    q, qd = traj(t), traj.velocity(t)
    lim = vs.iso.limits("forehead")
    worst_pfl = worst_ssm = 0.0
    for site in SPEC.sites:
        # PFL: brute-force worst direction (pinocchio crba + frame Jacobian), exact peak
        axis, lam_inv, vel = site_quantities(robot, q, qd, site)
        m, speed, _ = worst_direction_scan(axis, lam_inv, vel, HUMAN_MASS)
        r = vs.peak(vs.regions.FOREHEAD.contact(robot.sites[site].impactor), m, HUMAN_MASS, speed)
        ratio = np.maximum(np.asarray(r.force) / lim.force, np.asarray(r.pressure) / lim.pressure)
        assert ratio.max() <= 1.0 + 1e-3, site
        worst_pfl = max(worst_pfl, ratio.max())
        # SSM: closing speed towards the nearest zone point against v_allow(d), solved as a quadratic
        pos, vel, lam, ax = site_state(robot, q, qd, site)
        diff = zone.nearest(pos) - pos
        dist = np.linalg.norm(diff, axis=1)
        n = diff / dist[:, None]
        closing = np.sum(n * vel, axis=1)
        va = independent_allowed(np.maximum(dist - robot.sites[site].impactor.radius, 0.0), 0.0 * dist, FAST)
        s_ratio = np.where(closing > 0, closing / va, 0.0)
        assert s_ratio.max() <= 1.0 + 1e-6, site
        worst_ssm = max(worst_ssm, s_ratio.max())
    # both constraints bind somewhere (each check could fail)
    assert worst_pfl > 0.99 and worst_ssm > 0.99


def test_combined_is_slower_than_each_alone(combined):
    _, both, pfl, ssm_only = combined
    assert both.duration >= max(pfl.duration, ssm_only.duration) * (1 - 1e-6)
    assert ssm_only.duration < both.duration  # PFL binds away from the operator, where SSM alone lets it run
    assert both.kinematic_duration == pytest.approx(pfl.kinematic_duration, rel=1e-12)


def test_certify_of_the_combined_constraints_equals_the_retimes(robot, combined):
    _, both, _, _ = combined
    again = planner.certify(robot, both.trajectory, both.constraints)
    assert again == both.certificate


def test_kinematic_duration_is_computed_when_asked(robot, waypoints):
    res = planner.retime(robot, waypoints, SPEC, gridpoints=GRID)
    assert "kinematic_trajectory" not in res.__dict__
    ref = planner.time_optimal(robot, waypoints, gridpoints=GRID)
    assert res.kinematic_duration == pytest.approx(ref.duration, rel=1e-12)
    assert res.kinematic_trajectory is res.kinematic_trajectory  # computed once


def test_failed_certification_carries_the_evidence(robot, waypoints):
    """After max_iterations the error holds the last trajectory, its (failed) certificate and the bound."""
    wp = Q0 + np.random.default_rng(1).uniform(-1.0, 1.0, (5, 6))
    full = planner.retime(robot, wp, SPEC, gridpoints=400)
    assert full.iterations >= 2, "expected a path that needs a tightening round"
    with pytest.raises(planner.CertificationError) as info:
        planner.retime(robot, wp, SPEC, gridpoints=400, max_iterations=1)
    res = info.value.result
    assert isinstance(info.value, ValueError) and not res.success and res.status == 1
    assert res.trajectory is not None and res.certificate is not None and not res.certificate.passed
    assert res.x_upper.shape == (400,) and res.iterations == 1
    bad = [h for h in res.certificate.hazards if not h.passed]
    worst = max(bad, key=lambda h: h.ratio)
    assert worst.ratio > 1.0
    # the message says where and why: site, region, ratio, gamma and t
    for text in (repr(worst.site), "forehead", f"{worst.ratio:.4f}", f"gamma = {worst.worst_gamma:.3f}",
                 f"t = {worst.worst_time:.3f} s"):
        assert text in res.message and text in str(info.value)
    # the evidence is the real thing: the certificate is that of the trajectory
    assert planner.certify(robot, res.trajectory, res.constraints) == res.certificate


def test_infeasible_bound_carries_where(robot, waypoints):
    """SSM only with the operator inside the protective distance: no timing moves; the error says where."""
    with pytest.raises(planner.CertificationError, match="cannot certify.*operator") as info:
        ssm.retime(robot, waypoints, SPEC, [operator(0.3)], pfl=False, gridpoints=GRID)
    res = info.value.result
    assert not res.success and res.status in (2, 4) and res.x_upper.min() == 0.0
    assert "gamma = " in res.message and "SSM only" in res.message


def test_constraint_for_another_robot_is_refused(robot, waypoints):
    other = robots.ur5()  # an equal robot, but another object: its model may differ (payload, armature)
    with pytest.raises(ValueError, match="built for another robot object"):
        planner.retime(robot, waypoints, planner.PFLConstraint(other, SPEC))
    with pytest.raises(ValueError, match="SafetySpec or a safety constraint"):
        planner.retime(robot, waypoints, [SPEC, "forehead"])


def test_cli_and_library_certify_the_same_samples_identically(robot, waypoints, tmp_path, capsys):
    """vsensor check on a trajectory file and planner.certify_samples on the same samples: same certificate."""
    res = planner.retime(robot, waypoints, SPEC, gridpoints=GRID)
    out = planner.sample_output(robot, res.trajectory, res.constraints, 250.0)
    assert out.certificate.passed and out.time_scale >= 1.0
    path = tmp_path / "traj.csv"
    names = robot.joint_names
    with open(path, "w") as fh:
        fh.write(",".join(["t"] + [f"q_{n}" for n in names] + [f"qd_{n}" for n in names]
                          + [f"qdd_{n}" for n in names]) + "\n")
        for row in np.column_stack([out.t, out.q, out.qd, out.qdd]):
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    cert_path = tmp_path / "cert.json"
    code = cli.main(["check", str(path), "--robot", "ur5", "--sites", "A,B,C", "--contact", "transient",
                     "--limits", "quasi-static", "--certificate", str(cert_path)])
    capsys.readouterr()
    assert code == 0
    from_cli = json.loads(cert_path.read_text())
    lib = planner.certify_samples(robot, out.t, out.q, SPEC, qd=out.qd, qdd=out.qdd)
    assert from_cli["passed"] is lib.passed is True and from_cli["samples"] == lib.samples
    from dataclasses import asdict

    assert from_cli["hazards"] == [asdict(h) for h in lib.hazards]  # the CSV holds the samples exactly (repr)
    assert from_cli["settings"]["interpolation"] == lib.settings["interpolation"]
    assert "quintic" in lib.settings["interpolation"]


def test_certify_samples_flags_what_the_interpolation_does(robot, waypoints):
    """The kinematic-only motion, sampled, fails; its certificate says how the samples were interpolated."""
    res = planner.retime(robot, waypoints, SPEC, gridpoints=GRID)
    t, q, qd, _ = res.kinematic_trajectory.sample(250.0)
    cert = planner.certify_samples(robot, t, q, SPEC, qd=qd)
    assert not cert.passed and "CubicHermiteSpline" in cert.settings["interpolation"]
    with pytest.raises(ValueError, match="accelerations need velocities"):
        planner.certify_samples(robot, t, q, SPEC, qdd=qd)
    with pytest.raises(ValueError, match="strictly increasing"):
        planner.certify_samples(robot, t[::-1], q, SPEC)


def _private_imports(path: pathlib.Path):
    """(line, name) of every private name a module imports from another module (private submodules of its own
    package, e.g. ``from . import _checks``, are modules, not names, and are allowed)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module != "__future__":
            base = path.parent
            for _ in range(max(node.level - 1, 0)):
                base = base.parent
            target = base.joinpath(*(node.module or "").split(".")) if node.level else None
            for alias in node.names:
                if alias.name.startswith("_"):
                    is_module = target is not None and ((target / f"{alias.name}.py").exists()
                                                        or (target / alias.name).is_dir())
                    if not is_module:
                        out.append((node.lineno, f"{node.module}.{alias.name}"))
    return out


def test_no_module_imports_a_private_name_from_another():
    bad = []
    for pkg in ("vsensor", "robots", "planner", "vsensor_cli"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            bad += [f"{path.relative_to(ROOT)}:{line}: {name}" for line, name in _private_imports(path)]
    assert not bad, "private names imported across modules:\n" + "\n".join(bad)


def test_margin_certifies_against_the_reduced_limits(robot, waypoints):
    """margin=0.1: an independent check (brute-force worst direction, exact peak) finds every hazard at or below
    0.9 x its ISO/TS 15066 limits, and some site at that reduced limit; slower than without a margin."""
    spec = planner.SafetySpec(sites=SPEC.sites, body_region="forehead", contact="transient",
                              limit_set="quasi-static", margin=0.1)
    res = planner.retime(robot, waypoints, spec, gridpoints=GRID)
    plain = planner.retime(robot, waypoints, SPEC, gridpoints=GRID)
    assert res.certificate.passed and res.duration > plain.duration
    assert res.certificate.settings["pfl"]["margin"] == 0.1
    iso = vs.iso.limits("forehead")
    for h in res.certificate.hazards:
        assert h.margin == 0.1 and h.force_limit == pytest.approx(0.9 * iso.force, rel=1e-12)
    traj = res.trajectory
    t = _dense(traj)
    q, qd = traj(t), traj.velocity(t)
    worst = 0.0
    for site in SPEC.sites:
        axis, lam_inv, vel = site_quantities(robot, q, qd, site)
        m, speed, _ = worst_direction_scan(axis, lam_inv, vel, HUMAN_MASS)
        r = vs.peak(vs.regions.FOREHEAD.contact(robot.sites[site].impactor), m, HUMAN_MASS, speed)
        ratio = np.maximum(np.asarray(r.force) / iso.force, np.asarray(r.pressure) / iso.pressure)
        worst = max(worst, float(ratio.max()))
    assert 0.89 < worst <= 0.9 * (1 + 1e-3)
    for bad in (-0.1, 1.0, float("nan"), "a"):
        with pytest.raises(ValueError, match="margin must"):
            planner.SafetySpec(margin=bad)


def test_cli_margin(robot, waypoints, tmp_path, capsys):
    path = tmp_path / "path.csv"
    np.savetxt(path, waypoints, delimiter=",")
    cert_path = tmp_path / "t.csv.certificate.json"
    code = cli.main(["retime", str(path), "--sites", "A,B,C", "--contact", "transient", "--limits", "quasi-static",
                     "--margin", "0.2", "--gridpoints", "100", "--out", str(tmp_path / "t.csv")])
    out = capsys.readouterr().out
    assert code == 0 and "margin: 20 %" in out
    cert = json.loads(cert_path.read_text())
    assert cert["settings"]["spec"]["margin"] == 0.2
    assert all(h["margin"] == 0.2 and h["force_limit"] == pytest.approx(104.0) for h in cert["hazards"])
    assert cli.main(["retime", str(path), "--margin", "1", "--out", str(tmp_path / "u.csv")]) == 2
    assert "must be in [0, 1)" in capsys.readouterr().err and not (tmp_path / "u.csv").exists()


def _pick_and_place(robot):
    """The UR5 pick and place of ``examples/planner_call.py``: tool poses above the pick, down, up, across and
    down at the place (offsets in m from the home tool position), joined by IK from the paper's q0."""
    import pinocchio as pin

    home = np.asarray(Q0, float)
    start = robots.frame_pose(robot, home)
    pick, place, lift = (0.10, -0.15), (-0.15, 0.20), 0.10
    poses = [pin.SE3(start.rotation, start.translation + np.array([dx, dy, dz]))
             for (dx, dy), dz in ((pick, 0.0), (pick, -lift), (pick, 0.0), (place, 0.0), (place, -lift))]
    return robots.cartesian_path(robot, home, poses, n=150).q


@pytest.mark.parametrize("case", ["paper", "pick-and-place", "random0", "random1", "random2"])
def test_joint_limits_hold_at_every_millisecond(robot, waypoints, case):
    """Finite differences of q(t) at 1 kHz (not the trajectory's own derivatives) find every joint velocity
    within its limit (1e-6 relative) and every acceleration within 1e-3 of it; the certificate says so."""
    wp = {"paper": waypoints, "pick-and-place": None}.get(case)
    if case == "pick-and-place":
        wp = _pick_and_place(robot)
    elif wp is None:
        wp = Q0 + np.random.default_rng(int(case[-1])).uniform(-1.0, 1.0, (5, 6))
    res = planner.retime(robot, wp, SPEC, gridpoints=400)
    assert res.certificate.passed and {e.limit for e in res.certificate.joint_limits} == {"velocity", "acceleration"}
    h = 1e-3
    t = np.arange(0.0, res.duration, h)
    q = res.trajectory(t)
    v = (q[2:] - q[:-2]) / (2 * h)
    a = (q[2:] - 2 * q[1:-1] + q[:-2]) / h**2
    assert np.max(np.abs(v) / robot.velocity_limit) <= 1 + 1e-6
    assert np.max(np.abs(a) / robot.acceleration_limit) <= 1 + 1e-3
    worst_a = max(e.worst_ratio for e in res.certificate.joint_limits if e.limit == "acceleration")
    assert worst_a <= 1 + 1e-6
    if case in ("paper", "pick-and-place"):  # there the acceleration limit is reached (the check can fail)
        assert worst_a > 0.99


def test_certify_flags_joint_limits_between_grid_points(robot):
    """TOPP-RA alone (joint limits at its grid points only) overshoots the acceleration limit between them on the
    pick-and-place path; the dense check finds it, and the retime removes it."""
    wp = _pick_and_place(robot)
    fast = planner.time_optimal(robot, wp, gridpoints=400)
    cert = planner.certify(robot, fast, planner.JointLimitConstraint(robot))
    (acc,) = [e for e in cert.joint_limits if e.limit == "acceleration"]
    assert not cert.passed and not acc.passed and acc.worst_ratio > 1.01
    # an independent look at the same overshoot: finite differences of that trajectory at 1 kHz
    h = 1e-4
    t = np.arange(0.0, fast.duration, h)
    q = fast(t)
    a = (q[2:] - 2 * q[1:-1] + q[:-2]) / h**2
    assert np.max(np.abs(a) / robot.acceleration_limit) == pytest.approx(acc.worst_ratio, rel=2e-2)
