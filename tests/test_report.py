"""Report figures (vsensor_cli.report): profiles along a retimed UR5 path and the written PNGs."""

import os

import matplotlib

matplotlib.use("Agg")

import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import planner  # noqa: E402
import robots  # noqa: E402
import vsensor  # noqa: E402
from vsensor_cli import report  # noqa: E402

Q0 = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]
Q1 = [1.2, -0.9, 1.1, -1.8, -1.57, 0.3]


@pytest.fixture(scope="module")
def case():
    robot = robots.ur5()
    spec = planner.SafetySpec(sites=["A", "B", "C"], body_region="forehead", contact="transient",
                              limit_set="quasi-static")
    result = planner.retime(robot, robots.cartesian_line(robot, Q0, Q1, n=20).q, spec, gridpoints=200)
    return robot, spec, result


@pytest.fixture(scope="module")
def before_after(case):
    robot, spec, result = case
    before = report.profiles(robot, result.kinematic_trajectory, result.hazards, spec.mode, spec.human_position)
    after = report.profiles(robot, result.trajectory, result.hazards, spec.mode, spec.human_position)
    return before, after


def test_profiles_shapes_and_labels(case, before_after):
    _, _, result = case
    for p in before_after:
        n, H = p.force.shape
        assert n == 600 and H == len(result.hazards) == 3
        for arr in (p.effective_mass, p.normal_speed, p.pressure):
            assert arr.shape == (n, H)
        assert p.labels == ("A/forehead", "B/forehead", "C/forehead")
        np.testing.assert_allclose(p.force_limit, [h.force_limit for h in result.hazards])
        np.testing.assert_allclose(p.pressure_limit, [h.pressure_limit for h in result.hazards])
        assert np.all(np.isfinite(p.effective_mass)) and np.all(p.effective_mass > 0)
        assert np.all(p.normal_speed >= 0)


def test_gamma_runs_from_0_to_1_monotonically(case, before_after):
    _, _, result = case
    for p, traj in zip(before_after, (result.kinematic_trajectory, result.trajectory)):
        assert p.gamma[0] == pytest.approx(0.0, abs=1e-12)
        assert p.gamma[-1] == pytest.approx(1.0, abs=1e-9)
        assert np.all(np.diff(p.gamma) >= 0)
        assert np.all(np.diff(p.time) > 0)
        assert p.time[0] == 0.0 and p.time[-1] == pytest.approx(traj.duration)


def test_after_retiming_keeps_limits_before_does_not(before_after):
    before, after = before_after
    assert np.max(after.force / after.force_limit) <= 1.0 + 1e-6
    assert np.max(after.pressure / after.pressure_limit) <= 1.0 + 1e-6
    worst_before = max(np.max(before.force / before.force_limit), np.max(before.pressure / before.pressure_limit))
    assert worst_before > 1.0


def test_profile_values_match_independent_peak(case, before_after):
    _, _, result = case
    for p in before_after:
        for i in (1, 150, 299, 450, 598):
            for k, h in enumerate(result.hazards):
                r = vsensor.peak(h.contact, float(p.effective_mass[i, k]), h.human_mass, float(p.normal_speed[i, k]))
                assert p.force[i, k] == pytest.approx(float(r.force), rel=1e-9)
                assert p.pressure[i, k] == pytest.approx(float(r.pressure), rel=1e-9)


def test_profile_speed_and_mass_match_hazard_energy(case, before_after):
    """Interior samples: the speed and mass are hazard_energy's at q(s), path'(s) sdot."""
    import importlib

    robot, spec, result = case
    after = before_after[1]
    t = after.time[[100, 300, 500]]
    s, sd, _ = result.trajectory.path_state(t)
    q, qd = result.trajectory.path(s), result.trajectory.path(s, 1) * sd[:, None]
    _, speed, mass = importlib.import_module("planner.pfl").hazard_energy(robot, result.hazards, q, qd, spec.mode)
    np.testing.assert_allclose(after.normal_speed[[100, 300, 500]], speed, rtol=1e-12)
    np.testing.assert_allclose(after.effective_mass[[100, 300, 500]], mass, rtol=1e-12)


def test_rest_samples_have_zero_speed_and_force(before_after):
    for p in before_after:
        for i in (0, -1):
            np.testing.assert_allclose(p.normal_speed[i], 0.0, atol=1e-12)
            np.testing.assert_allclose(p.force[i], 0.0, atol=1e-9)
        # the rest mass continues the moving one (the direction of the path tangent)
        np.testing.assert_allclose(p.effective_mass[0], p.effective_mass[1], rtol=0.05)
        np.testing.assert_allclose(p.effective_mass[-1], p.effective_mass[-2], rtol=0.05)


def test_profiles_rejects_bad_samples(case):
    robot, _, result = case
    with pytest.raises(ValueError, match="samples"):
        report.profiles(robot, result.trajectory, result.hazards, samples=1)
    with pytest.raises(ValueError, match="hazards"):
        report.profiles(robot, result.trajectory, ())


def _check_png(path):
    assert os.path.isfile(path)
    assert os.path.getsize(path) > 20_000
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 300
    assert float(np.std(img[..., :3])) > 0.05


def test_write_report_writes_two_nonblank_pngs(case, tmp_path):
    robot, spec, result = case
    out = tmp_path / "report" / "nested"
    paths = report.write_report(robot, result, spec, out)
    assert [os.path.basename(p) for p in paths] == ["profiles.png", "postures.png"]
    for p in paths:
        assert os.path.dirname(p) == str(out)
        _check_png(p)
    # nothing but the two figures is left behind (no temporary files)
    assert sorted(os.listdir(out)) == ["postures.png", "profiles.png"]


def test_figure_postures_custom_gammas(case, tmp_path):
    robot, _, result = case
    path = report.figure_postures(robot, result.trajectory, tmp_path / "p.png", gammas=(0.25, 0.75))
    _check_png(path)
    with pytest.raises(ValueError, match="gammas"):
        report.figure_postures(robot, result.trajectory, tmp_path / "q.png", gammas=(1.5,))
    assert not (tmp_path / "q.png").exists()


def test_failed_write_leaves_no_file(before_after, tmp_path, monkeypatch):
    before, after = before_after
    target = tmp_path / "profiles.png"
    target.write_bytes(b"old")

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        report.figure_profiles(before, after, target)
    assert target.read_bytes() == b"old"  # the old file is untouched
    assert os.listdir(tmp_path) == ["profiles.png"]  # and no temporary file is left


def test_figure_profiles_rejects_mismatched_columns(before_after, tmp_path):
    import dataclasses

    before, after = before_after
    other = dataclasses.replace(after, labels=("X/hand",) * len(after.labels))
    with pytest.raises(ValueError, match="hazard columns"):
        report.figure_profiles(before, other, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()
