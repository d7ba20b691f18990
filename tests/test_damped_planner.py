"""Tests of damped (Hunt-Crossley) tissue in the planner: ``SafetySpec(damping=d)`` and ``PFLConstraint(surrogate=)``.

The damped retime plans with a conservative osqp surrogate of the largest safe speed ``v_max(mu)``
(:mod:`planner.surrogate`) and certifies with the exact damped ``v_max(mu)`` (:mod:`planner.pfl`). Here a certified
damped trajectory is re-checked independently of both:

* kinematics from pinocchio directly (``crba``, ``computeFrameJacobian``), the worst collision direction in closed
  form (the direction maximising ``1/2 mu(u) (u . v)^2``, as ``mode="worst"`` defines it), reduced mass with the
  forehead's Table A.3 mass; cross-checked against ``robots.site_kinematics``;
* the samples at risk picked without the library's damped check: per site the 40 samples of largest undamped
  energy and the 40 of largest normal speed of a 1 kHz sampling of the trajectory;
* the collision ``mu x'' = -F(x) (1 + d x')`` integrated with ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-10,
  all samples in one vectorised system) on the contact's tabulated force ``table.force_at``; peak force
  ``max F(x) (1 + d x')`` and peak pressure ``max lambda P(x / h) (1 + d x')`` over the collision. Both must be
  within the limits (1e-6) and the worst close to its limit; 1 % faster, the same collisions break it.

Contacts on the forehead (ISO/TS 15066 quasi-static limits 130 N, 130 N/cm^2, free head of 4.4 kg): the paper's
sites A, B, C (37.5 mm link cylinders), force-bound, and a 20 mm tool sphere, pressure-bound.
"""

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import planner
import robots
import vsensor as vs
from planner.pfl import SOLVER, SOLVER_DAMPED

Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
Q1 = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])
FOREHEAD = vs.regions.body_region("forehead")
HUMAN_MASS = FOREHEAD.human_mass  # 4.4 kg, ISO/TS 15066 Table A.3
LIMITS = FOREHEAD.limits("quasi-static")  # 130 N, 1.3e6 Pa
TOOL = vs.Sphere(0.02)
#: The two kinds of hazard: the sites protected and the limit that binds on the forehead.
CASES = {"pressure": ("tool",), "force": ("A", "B", "C")}
DAMPINGS = (1.0, 3.0)
GRIDPOINTS = 250
RATE = 1000.0  # [Hz] the independent re-check's sampling
AT_RISK = 40  # samples per site and criterion (undamped energy, normal speed)
TAU_END, TAU_POINTS = 3.0, 4001  # dimensionless integration time (undamped peak at ~1.5) and dense-output points
#: Durations [s] of the retimes at GRIDPOINTS, as measured: undamped (the energy budget route), d = 1 and d = 3 s/m
#: (with the damped bound between the checked instants; judged at the checked instants only the pressure case at
#: d = 1 took 3.3641 s, the others the same).
DURATIONS = {"pressure": (3.525768200065122, 3.3758, 3.3543), "force": (3.6931472356617974, 3.5249, 3.3596)}
#: Paper scenario, gridpoints=1000, energy-budget route, before damping was added (commit 6cc71e9).
PAPER_DURATION_BEFORE = 3.6926523628296617


def spec(sites, damping=None):
    return planner.SafetySpec(sites=list(sites), body_region="forehead", contact="transient",
                              limit_set="quasi-static", damping=damping)


# ----------------------------------------------------------------------------------------- helpers

def site_states(robot, q, qd, names):
    """Per site: world axis (zeros for a sphere), J M^-1 J^T (3x3) and velocity J qd, from pinocchio directly."""
    model = robot.model
    data = model.createData()
    n = q.shape[0]
    sites = [robot.sites[name] for name in names]
    fids = [model.getFrameId(site.frame) for site in sites]
    M = np.empty((n, model.nv, model.nv))
    J, R = np.empty((len(names), n, 3, model.nv)), np.empty((len(names), n, 3, 3))
    for k in range(n):  # pinocchio per sample; the linear algebra below is batched over the samples
        M[k] = pin.crba(model, data, q[k])
        for i, fid in enumerate(fids):
            J[i, k] = pin.computeFrameJacobian(model, data, q[k], fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            R[i, k] = pin.updateFramePlacement(model, data, fid).rotation
    M = np.triu(M) + np.swapaxes(np.triu(M, 1), 1, 2)  # upper triangle only; armature on the diagonal
    qd = np.asarray(qd, float)
    out = {}
    for i, (name, site) in enumerate(zip(names, sites)):
        axis = np.zeros((n, 3))
        if site.axis is not None:
            a = R[i] @ site.axis
            axis = a / np.linalg.norm(a, axis=1, keepdims=True)
        out[name] = (axis, J[i] @ np.linalg.solve(M, np.swapaxes(J[i], 1, 2)), np.einsum("nij,nj->ni", J[i], qd))
    return out


def worst_collision(axis, lam_inv, vel, human_mass):
    """The direction of largest transferable energy, in closed form: u ~ C^-1 v (sphere) or P C_P^-1 P^T v in the
    plane across the link axis (cylinder), C = J M^-1 J^T + I / M_h. Returns the normal speed u . v [m/s], the
    robot's effective mass 1 / (u^T J M^-1 J^T u) [kg] and the reduced mass [kg]."""
    n = vel.shape[0]
    if np.any(axis):
        ref = np.eye(3)[np.argmin(np.abs(axis), axis=1)]
        e1 = ref - np.sum(ref * axis, axis=1, keepdims=True) * axis
        e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
        basis = np.stack([e1, np.cross(axis, e1)], axis=2)  # (n, 3, 2)
    else:
        basis = np.broadcast_to(np.eye(3), (n, 3, 3))
    c = lam_inv + np.eye(3) / human_mass
    bt = np.swapaxes(basis, 1, 2)
    b = (bt @ vel[..., None])[..., 0]
    moving = np.linalg.norm(b, axis=1) > 1e-12
    speed, mass = np.zeros(n), np.full(n, np.inf)
    w = np.linalg.solve((bt @ c @ basis)[moving], b[moving][..., None])[..., 0]
    u = (basis[moving] @ w[..., None])[..., 0]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    speed[moving] = np.sum(u * vel[moving], axis=1)
    mass[moving] = 1.0 / np.einsum("ni,nij,nj->n", u, lam_inv[moving], u)
    reduced = np.full(n, float(human_mass))
    reduced[moving] = mass[moving] * human_mass / (mass[moving] + human_mass)
    return speed, mass, reduced


def _smooth_max(f):
    """Largest value per row of a finely sampled smooth function (a parabola through the top three samples)."""
    j = np.argmax(f, axis=1)
    assert np.all((j > 0) & (j < f.shape[1] - 1)), "the peak must lie inside the integration window"
    rows = np.arange(f.shape[0])
    a, b, c = f[rows, j - 1], f[rows, j], f[rows, j + 1]
    den = a - 2.0 * b + c
    with np.errstate(divide="ignore", invalid="ignore"):
        top = np.where(den < 0, b - (a - c) ** 2 / (8.0 * den), b)
    return np.maximum(top, b)


def hunt_crossley_peaks(contact, damping, reduced_mass, speed):
    """Peak force [N] and pressure [Pa] of ``mu x'' = -F(x) (1 + d x')``, ``x(0) = 0``, ``x'(0) = v0``, by solve_ivp.

    All collisions in one system, each in its own dimensionless time ``tau = t v0 / x_s`` and penetration
    ``X = x / x_s`` (``x_s`` the undamped peak penetration, a scale only): ``X' = V``,
    ``V' = -x_s F(x_s X) (1 + d v0 V) / (mu v0^2)``. Returns also the final ``V`` (< 0: past the peak)."""
    tab = contact.table
    mu, v0 = np.asarray(reduced_mass, float), np.asarray(speed, float)
    n = mu.size
    x_s = tab.penetration_at(0.5 * mu * v0 * v0)
    assert np.all(np.isfinite(x_s) & (x_s > 0))
    k = x_s / (mu * v0 * v0)

    def force(x):
        return np.where(x > 0, tab.force_at(np.maximum(x, 0.0)), 0.0)

    def rhs(_, y):
        X, V = y[:n], y[n:]
        return np.concatenate([V, -k * force(x_s * X) * (1.0 + damping * v0 * V)])

    sol = solve_ivp(rhs, (0.0, TAU_END), np.r_[np.zeros(n), np.ones(n)], method="DOP853", rtol=1e-10,
                    atol=1e-12, dense_output=True)
    assert sol.success, sol.message
    y = sol.sol(np.linspace(0.0, TAU_END, TAU_POINTS))
    x, v = x_s[:, None] * y[:n], v0[:, None] * y[n:]
    scale = 1.0 + damping * v
    f = force(x) * scale
    p = np.where(x > 0, contact.shape_factor * contact.tissue.law.pressure(np.maximum(x, 0.0) / contact.thickness),
                 0.0) * scale
    return _smooth_max(f), _smooth_max(p), y[n:, -1]


# ---------------------------------------------------------------------------------------- fixtures

@pytest.fixture(scope="module")
def robot():
    """The UR5 with the paper's sites A, B, C and a 20 mm tool sphere 5 cm beyond the flange."""
    return robots.add_site(robots.ur5(), "tool", "tool0", [0.0, 0.0, 0.05], TOOL)


@pytest.fixture(scope="module")
def path(robot):
    return robots.cartesian_line(robot, Q0, Q1, n=50).q


_RETIMES = {}


def retimed(robot, path, kind, damping):
    key = (kind, damping)
    if key not in _RETIMES:
        _RETIMES[key] = planner.retime(robot, path, spec(CASES[kind], damping), gridpoints=GRIDPOINTS)
    return _RETIMES[key]


@pytest.fixture(scope="module", params=[(k, d) for k in CASES for d in DAMPINGS], ids=lambda p: f"{p[0]}-d{p[1]:g}")
def damped_case(request, robot, path):
    kind, d = request.param
    return kind, d, retimed(robot, path, kind, d)


@pytest.fixture(scope="module")
def independent(damped_case, robot):
    """The independent re-check of a damped case (module docstring): per site the selected samples, their normal
    speed and reduced mass, and the integrated peak force and pressure ratios."""
    kind, d, result = damped_case
    traj = result.trajectory
    t = np.r_[np.arange(0.0, traj.duration, 1.0 / RATE), traj.duration]
    q, qd = traj(t), traj.velocity(t)
    states = site_states(robot, q, qd, CASES[kind])
    out = {}
    for name, (axis, lam_inv, vel) in states.items():
        speed, mass, mu = worst_collision(axis, lam_inv, vel, HUMAN_MASS)
        # the library's kinematics agree (same definition of the worst direction)
        kin = robots.site_kinematics(robot, q, qd, sites=[name], mode="worst", human_mass=HUMAN_MASS)
        moving = speed > 1e-6
        np.testing.assert_allclose(kin.normal_speed[moving, 0], speed[moving], rtol=1e-8)
        np.testing.assert_allclose(kin.effective_mass[moving, 0], mass[moving], rtol=1e-8)
        energy = np.where(moving, 0.5 * mu * speed * speed, 0.0)
        pick = np.union1d(np.argsort(-energy)[:AT_RISK], np.argsort(-speed)[:AT_RISK])
        pick = pick[moving[pick]]
        out[name] = {"t": t[pick], "speed": speed[pick], "mu": mu[pick], "energy": energy[pick],
                     "contact": FOREHEAD.contact(robot.sites[name].impactor)}
    by_contact = {}  # sites with the same contact on the forehead are integrated together
    for name in out:
        by_contact.setdefault(out[name]["contact"], []).append(name)
    for contact, names in by_contact.items():
        mu = np.concatenate([out[nm]["mu"] for nm in names])
        v0 = np.concatenate([out[nm]["speed"] for nm in names])
        force, pressure, v_end = hunt_crossley_peaks(contact, d, mu, v0)
        assert np.all(v_end < 0), "every integrated collision is past its peak"
        split = np.cumsum([out[nm]["mu"].size for nm in names])[:-1]
        for nm, f, p in zip(names, np.split(force, split), np.split(pressure, split)):
            out[nm]["force_ratio"] = f / LIMITS.force
            out[nm]["pressure_ratio"] = p / LIMITS.pressure
    return out


# ------------------------------------------------------------------ 0. the contacts bind as named

@pytest.mark.parametrize("kind", CASES)
def test_binding_limit_of_each_contact(robot, kind):
    for name in CASES[kind]:
        contact = FOREHEAD.contact(robot.sites[name].impactor)
        assert vs.energy_budget(contact, LIMITS.force, LIMITS.pressure).binding == kind
        for d in DAMPINGS:
            assert vs.damped_limit(contact, LIMITS.force, LIMITS.pressure, d).binding == kind


# ------------------------------------------------- 1. damped retime: certified, and independently safe

def test_damped_retime_certified(damped_case):
    kind, d, result = damped_case
    assert result.success and result.certificate.passed
    hazards = result.certificate.hazards
    assert [h.site for h in hazards] == list(CASES[kind])
    assert all(h.contact.tissue.damping == d for h in result.hazards)
    for h in hazards:
        assert h.passed and h.damping == d and h.body_region == "forehead" and h.human_mass == HUMAN_MASS
        assert 0.0 < h.speed_ratio <= 1.0
        assert h.ratio <= 1.0
    worst = max(hazards, key=lambda h: h.speed_ratio)
    # the surrogate gives away ~0.2 %, the TOPP-RA margin 5e-5, the bound between the checked instants up to 0.4 %
    # here (test_damped_retime_not_needlessly_slow)
    assert worst.speed_ratio > 0.99
    assert (worst.pressure_ratio if kind == "pressure" else worst.force_ratio) > 0.99
    assert all(h.scope == "every instant" and h.speed_ratio <= h.bound_ratio <= 1.0 for h in hazards)


def test_damped_retime_independent_peaks_within_limits(damped_case, independent):
    kind, d, result = damped_case
    for name, s in independent.items():
        assert s["t"].size >= AT_RISK
        f, p = s["force_ratio"], s["pressure_ratio"]
        i, j = int(np.argmax(f)), int(np.argmax(p))
        assert f[i] <= 1.0 + 1e-6, (f"{kind} d={d} site {name}: peak force {f[i]:.8f} x the limit at t = "
                                    f"{s['t'][i]:.3f} s (v = {s['speed'][i]:.5f} m/s, mu = {s['mu'][i]:.4f} kg)")
        assert p[j] <= 1.0 + 1e-6, (f"{kind} d={d} site {name}: peak pressure {p[j]:.8f} x the limit at t = "
                                    f"{s['t'][j]:.3f} s (v = {s['speed'][j]:.5f} m/s, mu = {s['mu'][j]:.4f} kg)")


def test_damped_retime_not_needlessly_slow(damped_case, independent):
    """The worst selected sample is close to the binding limit, and agrees with the certificate's worst ratio. (The
    bound between the checked instants knows the energy and the speed of the collisions there, not which mass goes
    with which speed, and may slow the motion where the largest safe energy ``1/2 mu v_max(mu)^2`` varies with the
    mass: by 0.4 % of the speed at most on these cases, measured.)"""
    kind, d, result = damped_case
    mine = max(float(np.max(s[f"{kind}_ratio"])) for s in independent.values())
    assert mine >= 0.99
    cert = max(getattr(h, f"{kind}_ratio") for h in result.certificate.hazards)
    assert mine == pytest.approx(cert, rel=2e-3)
    other = "force" if kind == "pressure" else "pressure"
    assert max(float(np.max(s[f"{other}_ratio"])) for s in independent.values()) < 0.9  # the other limit is slack


def test_independent_check_is_sharp(damped_case, independent):
    """The same collisions 1 % faster (what a planner ignoring the damped model's exact v_max could allow) break the
    binding limit in the integration: the re-check is not vacuous."""
    kind, d, result = damped_case
    worst = max(independent, key=lambda nm: np.max(independent[nm][f"{kind}_ratio"]))
    s = independent[worst]
    force, pressure, _ = hunt_crossley_peaks(s["contact"], d, s["mu"], 1.01 * s["speed"])
    faster = np.max((pressure / LIMITS.pressure) if kind == "pressure" else (force / LIMITS.force))
    assert faster > 1.0 + 1e-4


@pytest.mark.parametrize("kind", CASES)
def test_damped_durations(robot, path, kind):
    """Damping lets the head absorb more before a limit: v_max(mu) is higher for d = 1 and 3 s/m than undamped on
    the masses of this motion, so the certified motion is faster; the durations are as measured."""
    contact = FOREHEAD.contact(robot.sites[CASES[kind][0]].impactor)
    mu = np.geomspace(1.5, HUMAN_MASS, 200)
    v0 = vs.damped_limit(contact, LIMITS.force, LIMITS.pressure, 0.0).max_speed(mu)
    undamped = retimed(robot, path, kind, None)
    assert undamped.certificate.passed and all(h.speed_ratio is None for h in undamped.certificate.hazards)
    assert undamped.duration == pytest.approx(DURATIONS[kind][0], rel=1e-9)
    previous = undamped.duration
    for d, measured in zip(DAMPINGS, DURATIONS[kind][1:]):
        assert np.all(vs.damped_limit(contact, LIMITS.force, LIMITS.pressure, d).max_speed(mu) > v0)
        damped = retimed(robot, path, kind, d)
        assert damped.duration < previous
        assert damped.duration == pytest.approx(measured, rel=1e-3)
        previous = damped.duration


# ------------------------------------------------------------------------------ 2. the surrogate

@pytest.fixture(scope="module", params=[(k, d) for k in CASES for d in (0.5, 1.0, 3.0)],
                ids=lambda p: f"{p[0]}-d{p[1]:g}")
def fitted(request, robot):
    kind, d = request.param
    contact = FOREHEAD.contact(robot.sites[CASES[kind][0]].impactor)
    limit = vs.damped_limit(contact, LIMITS.force, LIMITS.pressure, d)
    assert limit.binding == kind
    return limit, planner.fit_speed_surrogate(limit.max_speed, (0.05, 50.0))


def test_surrogate_never_above_exact(fitted):
    limit, sur = fitted
    lo, hi = sur.mass_range
    assert lo == pytest.approx(0.05, rel=1e-12) and hi == pytest.approx(50.0, rel=1e-12)
    mu = np.exp(np.random.default_rng(2024).uniform(math.log(lo), math.log(hi), 20000))  # held back from the fit
    ratio = sur(mu) / limit.max_speed(mu)
    assert np.max(ratio) <= 1.0
    assert np.max(ratio) > 0.997  # and close: one validation step below (slope ~ -1/2, 800 per decade)


def test_surrogate_within_tolerance(fitted):
    limit, sur = fitted
    mu = np.geomspace(*sur.mass_range, 200001)
    gap = 1.0 - sur(mu) / limit.max_speed(mu)
    assert np.max(gap) <= 0.0101
    assert np.max(gap) < 0.0025  # measured: 0.16-0.21 %
    assert np.min(gap) >= 0.0


def test_surrogate_summary(fitted):
    limit, sur = fitted
    s = sur.summary()
    assert s["held_back_max_excess"] <= 0.0
    assert 0.0 < s["held_back_max_gap"] <= 0.0101
    assert s["tolerance"] == 0.01 and s["mass_range_kg"] == pytest.approx([0.05, 50.0])
    assert s["validation_points"] >= 800 * 3 and s["held_back_points"] == 2000
    assert s["knots"] == sur.log_mass.size and np.all(np.diff(sur.log_speed) <= 0)  # non-increasing


def test_surrogate_refuses_masses_outside_its_range(fitted):
    _, sur = fitted
    with pytest.raises(ValueError, match="outside the surrogate's range"):
        sur(np.array([0.01]))
    with pytest.raises(ValueError, match="outside the surrogate's range"):
        sur(np.array([1.0, 60.0]))


@pytest.mark.parametrize("mass_range", [(0.0, 1.0), (2.0, 1.0), (1.0, 1.0), (1.0, math.inf), (-1.0, 2.0),
                                        (math.nan, 2.0)])
def test_fit_refuses_bad_mass_range(mass_range):
    with pytest.raises(ValueError, match="mass_range"):
        planner.fit_speed_surrogate(lambda mu: 1.0 / np.sqrt(mu), mass_range)


@pytest.mark.parametrize("tolerance", [0.0, 0.5, -0.01, 1.0, math.nan])
def test_fit_refuses_bad_tolerance(tolerance):
    with pytest.raises(ValueError, match="tolerance"):
        planner.fit_speed_surrogate(lambda mu: 1.0 / np.sqrt(mu), (0.5, 5.0), tolerance=tolerance)


def test_fit_refuses_a_bad_exact():
    with pytest.raises(ValueError, match="non-increasing"):
        planner.fit_speed_surrogate(lambda mu: 0.2 * mu ** 0.1, (0.5, 5.0))
    with pytest.raises(ValueError, match="non-increasing"):  # increasing on part of the range only
        planner.fit_speed_surrogate(lambda mu: 1.0 / np.sqrt(mu) + 0.5 * (mu > 2.0), (0.5, 5.0))
    with pytest.raises(ValueError, match="positive and finite"):
        planner.fit_speed_surrogate(lambda mu: 1.0 - mu, (0.5, 5.0))


def test_fit_of_an_exact_power_law():
    """On v = mu^-1/2 (the undamped v_max) the fit is below and within 1 % everywhere."""
    sur = planner.fit_speed_surrogate(lambda mu: 1.0 / np.sqrt(mu), (0.1, 10.0))
    mu = np.geomspace(0.1, 10.0, 100001)
    ratio = sur(mu) * np.sqrt(mu)
    assert np.max(ratio) <= 1.0 and np.min(ratio) >= 0.99
    assert sur.excess <= 0.0 and 0.0 < sur.gap <= 0.01


# ------------------------------------------------------------ 3. d = 0: the surrogate route agrees

@pytest.fixture(scope="module")
def paper_path():
    return robots.cartesian_line(robots.ur5(), Q0, Q1, n=50).q


@pytest.fixture(scope="module")
def paper_energy(paper_path):
    return planner.retime(robots.ur5(), paper_path, spec(CASES["force"]))


def test_undamped_surrogate_route_agrees_with_energy_budget(paper_path, paper_energy):
    ur5 = robots.ur5()
    via_surrogate = planner.retime(ur5, paper_path, planner.PFLConstraint(ur5, spec(CASES["force"]), surrogate=True))
    assert via_surrogate.certificate.passed and paper_energy.certificate.passed
    # the surrogate is at or below v_max = sqrt(2 E* / mu): never faster, and within 1 %
    assert paper_energy.duration * (1 - 1e-9) <= via_surrogate.duration <= 1.01 * paper_energy.duration
    assert via_surrogate.duration == pytest.approx(3.6975, abs=5e-4)
    assert paper_energy.duration == pytest.approx(3.6927, abs=5e-4)
    for h in via_surrogate.certificate.hazards:
        assert h.damping == 0.0 and h.speed_ratio is not None and h.speed_ratio <= 1.0
    assert max(h.speed_ratio for h in via_surrogate.certificate.hazards) > 0.99
    settings = via_surrogate.certificate.settings
    assert settings["solver"] == SOLVER_DAMPED and settings["damping_s_per_m"] is None
    for m in settings["models"].values():
        assert m["check_error_bound"] == 0.0  # d = 0: g* = E* / mu exactly
        assert m["surrogate"]["held_back_max_excess"] <= 0.0


# --------------------------------------------------------------------------------- 4. certificates

def test_damped_certificate_settings(damped_case, robot, independent):
    kind, d, result = damped_case
    settings = result.certificate.settings
    rebuilt = planner.certificate_settings(robot, result.constraints)
    for s in (settings, rebuilt, settings["pfl"]):
        assert s["damping_s_per_m"] == d
        assert s["solver"] == SOLVER_DAMPED and "Hunt-Crossley" in s["solver"]
    assert rebuilt["models"] == settings["models"]
    assert set(settings["models"]) == {f"{site}/forehead" for site in CASES[kind]}
    for key, m in settings["models"].items():
        assert m["tissue_damping_s_per_m"] == d
        assert m["check"].startswith("damped")
        assert 0.0 < m["check_error_bound"] < 5e-4
        sur = m["surrogate"]
        assert sur is not None
        assert 0.0 < sur["held_back_max_gap"] <= 0.0101
        assert sur["held_back_max_excess"] <= 0.0
        lo, hi = sur["mass_range_kg"]
        mu = independent[key.split("/")[0]]["mu"]
        assert lo <= np.min(mu) and np.max(mu) <= hi  # covers the motion's reduced masses
        assert hi / lo >= 10.0 * (1 - 1e-12)  # at least a decade, in eighths of a decade (shared fits)


def test_damped_hazard_reports(damped_case):
    kind, d, result = damped_case
    for h in result.certificate.hazards:
        assert h.damping == d and h.speed_ratio <= 1.0
        assert f"damping {d:g} s/m" in h.summary() and "largest safe speed" in h.summary()
        # the worst sample's (speed, mass) is within v_max(mu) of the exact damped model
        contact = next(hz.contact for hz in result.hazards if hz.site == h.site)
        limit = vs.damped_limit(contact, h.force_limit, h.pressure_limit)
        mu = h.worst_effective_mass * HUMAN_MASS / (h.worst_effective_mass + HUMAN_MASS)
        assert h.worst_speed / float(limit.max_speed(np.array([mu]))[0]) == pytest.approx(h.speed_ratio, rel=1e-9)


# ------------------------------------------------------------------------------- 5. bad damping input

@pytest.mark.parametrize("bad, shown", [(-1, "-1"), (math.nan, "nan"), ("x", "'x'"), (math.inf, "inf"),
                                        ([1.0], r"\[1.0\]")])
def test_bad_damping_raises(bad, shown):
    with pytest.raises(ValueError, match=f"damping.*{shown}"):
        planner.SafetySpec(damping=bad)


def test_damped_hazard_refuses_energy_budget_route(robot):
    with pytest.raises(ValueError, match="damped tissue"):
        planner.PFLConstraint(robot, planner.SafetySpec(damping=1.0), surrogate=False)
    with pytest.raises(ValueError, match="surrogate"):
        planner.PFLConstraint(robot, planner.SafetySpec(damping=1.0), surrogate="yes")
    planner.PFLConstraint(robot, planner.SafetySpec(damping=0.0), surrogate=False)  # undamped: allowed


# ------------------------------------------------------------------------- 6. undamped: unchanged

def test_undamped_results_unchanged(paper_path, paper_energy):
    assert planner.SafetySpec().damping is None
    zero = planner.retime(robots.ur5(), paper_path, spec(CASES["force"], 0.0))
    assert paper_energy.duration == pytest.approx(PAPER_DURATION_BEFORE, rel=1e-12)
    assert zero.duration == paper_energy.duration
    np.testing.assert_array_equal(zero.x_upper, paper_energy.x_upper)
    for r in (paper_energy, zero):
        assert r.certificate.passed
        assert r.certificate.settings["solver"] == SOLVER
        assert all(m["check"].startswith("energy budget") and "surrogate" not in m
                   for m in r.certificate.settings["models"].values())
        assert all(h.speed_ratio is None and h.damping == 0.0 for h in r.certificate.hazards)
    assert paper_energy.certificate.settings["damping_s_per_m"] is None
    assert zero.certificate.settings["damping_s_per_m"] == 0.0
    assert [h.force_ratio for h in zero.certificate.hazards] == [h.force_ratio for h in paper_energy.certificate.hazards]


# ---- speed and separation monitoring: its PFL term is built on the undamped budget, so it refuses a damped tissue

def test_ssm_with_pfl_refuses_a_damped_tissue(robot, path):
    from planner import ssm

    damped = planner.SafetySpec(sites=("A", "B", "C"), contact="transient", limit_set="quasi-static", damping=1.0)
    zone = ssm.CapsuleZone([-0.3, -1.39, 0.0], [-0.3, -1.39, 1.7], 0.2, name="operator")
    with pytest.raises(ValueError, match=r"damped tissue \(1 s/m\).*pfl=False"):
        ssm.ZoneConstraint(robot, damped, [zone])
    with pytest.raises(ValueError, match=r"damped tissue \(1 s/m\)"):
        ssm.speed_override(robot, path[0], np.zeros(6), np.array([[0.5, 0.5, 0.5]]), damped)
    # without contact (SSM only) the damping does not enter, and the override is the elastic one's
    elastic = planner.SafetySpec(sites=("A", "B", "C"), contact="transient", limit_set="quasi-static")
    qd = 0.2 * np.ones(6)
    h = np.array([[0.2, -0.6, 0.4]])
    k_damped = ssm.speed_override(robot, path[0], qd, h, damped, pfl=False)
    assert k_damped == ssm.speed_override(robot, path[0], qd, h, elastic, pfl=False)
    assert ssm.ZoneConstraint(robot, damped, [zone], pfl=False).pfl is False
