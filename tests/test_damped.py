"""Tests for vsensor.damped: the Hunt-Crossley damped collision ``mu delta'' = -F(delta) (1 + d delta')`` solved in
the phase plane (peak force and pressure, largest safe speed), and its use by ``vsensor.peak``.

References are computed here, independently of vsensor.damped:

* ``G(v) = int_0^v s / (1 + d s) ds`` by ``scipy.integrate.quad`` and by its closed form;
* the collision itself by ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-12) on the contact's tabulated force
  ``table.force_at``, stopped at the penetration peak; the peak force and pressure are the largest values over the
  approach of ``F(delta) (1 + d v)`` and ``lambda P(delta / h) (1 + d v)`` (dense output and a bounded maximiser).

Contacts: the forehead preset (ISO/TS 15066 quasi-static limits 130 N, 130 N/cm^2) with a 20 mm sphere, which
is pressure-bound, and with the paper's 37.5 mm link cylinder, which is force-bound.
"""

import math
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp
from scipy.optimize import minimize_scalar

import vsensor as vs
from vsensor.damped import damped_peak, dissipation, speed_at_dissipation

FOREHEAD = vs.body_region("forehead")
LIMITS = FOREHEAD.limits()  # quasi-static: 130 N, 1.3e6 Pa
LINK = vs.Cylinder(0.0375, length=0.2)

# The phase solution uses the table's energy W(delta) and its inverse; the time integration the table's force F.
# The table's W and int F (and W and its inverse spline) agree to ~4e-8 relative, not to 1e-9 (measured here:
# W vs quad(F) up to 3.1e-8 at strain 0.5; energy_at(penetration_at(E)) / E - 1 up to 3.6e-8), so the phase peak
# can sit above the integrated one by that much (largest seen: 6.6e-8, the 37.5 mm cylinder at d = 3 s/m,
# mu = 0.5 kg, v0 = 1 m/s). One-sided tolerance of "at or below the exact peak":
TABLE_CONSISTENCY = 2e-7


# ----------------------------------------------------------------------------- contacts (built once)
@lru_cache(maxsize=None)
def sphere():
    c = FOREHEAD.contact(vs.Sphere(0.02))
    c.table
    return c


@lru_cache(maxsize=None)
def cylinder():
    c = FOREHEAD.contact(LINK)
    c.table
    return c


CONTACTS = {"sphere": sphere, "cylinder": cylinder}


@lru_cache(maxsize=None)
def limit(name, damping):
    return vs.damped_limit(CONTACTS[name](), LIMITS.force, LIMITS.pressure, damping)


def damped_contact(contact, damping):
    return vs.Contact(contact.impactor, contact.surface, replace(contact.tissue, damping=damping),
                      contact.shape_factor, contact.crossed)


# ----------------------------------------------------------------------------- independent time integration
def hunt_crossley(contact, mu, v0, d):
    """Peak force [N], pressure [Pa] and penetration [m] of ``mu x'' = -F(x) (1 + d x')`` by solve_ivp."""
    tab, law = contact.table, contact.tissue.law
    lam, h, top = contact.shape_factor, contact.thickness, contact.table.max_penetration

    def force(x):
        return tab.force_at(np.clip(x, 0.0, top))

    def pressure(x):
        return lam * law.pressure(np.clip(x, 0.0, top) / h)

    def rhs(t, y):
        return [y[1], -float(force(y[0])) * (1.0 + d * y[1]) / mu]

    def at_peak(t, y):
        return y[1]

    at_peak.terminal, at_peak.direction = True, -1

    def beyond(t, y):
        return y[0] - top

    beyond.terminal, beyond.direction = True, 1
    sol = solve_ivp(rhs, (0.0, 100.0), [0.0, float(v0)], method="DOP853", rtol=1e-12, atol=1e-15,
                    events=(at_peak, beyond), dense_output=True)
    assert sol.t_events[0].size == 1 and sol.t_events[1].size == 0, "no peak inside the tissue law's range"
    t_peak = float(sol.t_events[0][0])
    peaks = []
    for base in (force, pressure):
        def minus(t):
            x, v = sol.sol(t)
            return -base(x) * (1.0 + d * v)

        ts = np.linspace(0.0, t_peak, 201)
        vals = minus(ts)
        k = int(np.argmin(vals))
        assert 0 < k < ts.size - 1  # the damped peak lies inside the approach, before the penetration peak
        best = minimize_scalar(lambda t: float(minus(t)), bounds=(ts[k - 1], ts[k + 1]), method="bounded",
                               options={"xatol": 1e-14 * t_peak})
        peaks.append(-min(best.fun, float(vals[k])))
    return peaks[0], peaks[1], float(sol.y_events[0][0][0])


def worst_ratio(force, pressure):
    return max(force / LIMITS.force, pressure / LIMITS.pressure)


# ============================================================================= 1. G(v) and its inverse
@pytest.mark.parametrize("d", [0.1, 1.0, 3.0, 10.0])
def test_dissipation_closed_form_and_quadrature(d):
    v = np.geomspace(1e-3 / d, 50.0, 40)  # d v >= 1e-3 .. 500: the closed form has little cancellation here
    g = dissipation(v, d)
    y = d * v
    closed = (y - np.log1p(y)) / d**2
    big = y >= 0.05
    np.testing.assert_allclose(g[big], closed[big], rtol=1e-14, atol=0)
    ref = np.array([quad(lambda s: s / (1.0 + d * s), 0.0, x, epsabs=0.0, epsrel=1e-13)[0] for x in v])
    np.testing.assert_allclose(g, ref, rtol=1e-13, atol=0)
    assert np.all(np.diff(g) > 0) and np.all(g <= 0.5 * v * v)


@pytest.mark.parametrize("d", [0.5, 3.0])
def test_dissipation_series_branch(d):
    """d v from 1e-8 to 1e-2 (the series) and across its switch at 1e-2 to the closed form."""
    y = np.r_[np.geomspace(1e-8, 1e-2, 61), 1e-2 * (1 + np.array([-1e-12, 0.0, 1e-12])), 0.0101, 0.02]
    v = y / d
    g = dissipation(v, d)
    ref = np.array([quad(lambda s: s / (1.0 + d * s), 0.0, x, epsabs=0.0, epsrel=1e-13)[0] for x in v])
    np.testing.assert_allclose(g, ref, rtol=1e-13, atol=0)
    # the leading terms: G = v^2/2 (1 - 2 y/3 + y^2/2 - ...); at y = 1e-8 G is v^2/2 to 7e-9
    assert g[0] == pytest.approx(0.5 * v[0] ** 2 * (1 - 2 * y[0] / 3), rel=1e-15)
    # no jump at the switch: neighbours across it differ by what G' gives
    lo, at, hi = g[61:64]
    slope = v[62] ** 2 / ((1 + y[62]) * at)  # d ln G / d ln v
    assert lo < at < hi and (hi - lo) / at == pytest.approx(2e-12 * slope, rel=1e-3)


def test_dissipation_undamped_and_shapes():
    v = np.array([[0.0, 0.3], [1.0, 50.0]])
    np.testing.assert_array_equal(dissipation(v, 0.0), 0.5 * v * v)
    assert dissipation(v, 2.0).shape == (2, 2) and dissipation(0.0, 2.0) == 0.0
    np.testing.assert_array_equal(speed_at_dissipation(0.5 * v * v, 0.0), v)
    # a scalar in, a scalar out (0-d), also through DampedLimit.max_speed
    assert float(speed_at_dissipation(float(dissipation(0.7, 3.0)), 3.0)) == pytest.approx(0.7, rel=1e-14)
    assert speed_at_dissipation(dissipation(v, 2.0), 2.0).shape == (2, 2)


@settings(max_examples=150)
@given(v=st.floats(1e-7, 50.0), d=st.one_of(st.just(0.0), st.floats(0.0, 10.0), st.floats(1e-3, 10.0)))
def test_speed_at_dissipation_inverts(v, d):
    """Scalar and 2-d inputs (each element converges on its own), any d down to subnormal ones."""
    g = dissipation(v, d)
    assert float(speed_at_dissipation(g, d)) == pytest.approx(v, rel=1e-13)
    vs_ = np.array([[v, v * 1e-3], [v * 0.5, 1e-7]])
    np.testing.assert_allclose(speed_at_dissipation(dissipation(vs_, d), d), vs_, rtol=1e-13, atol=0)


@pytest.mark.parametrize("d", [1e-170, 5e-324])
def test_dissipation_tiny_damping(d):
    """d * d underflows to 0 below ~1.5e-162 s/m: G must still be v^2 / 2 (it was 0 / 0 = nan)."""
    v = np.array([1e-7, 0.3, 50.0])
    np.testing.assert_allclose(dissipation(v, d), 0.5 * v * v, rtol=1e-15, atol=0)
    np.testing.assert_allclose(speed_at_dissipation(0.5 * v * v, d), v, rtol=1e-15, atol=0)
    r = vs.peak(cylinder(), 5.0, math.inf, 0.3, method="phase", damping=d)
    assert r.force == pytest.approx(vs.peak(cylinder(), 5.0, math.inf, 0.3).force, rel=1e-9)


def test_speed_at_dissipation_many_at_once():
    rng = np.random.default_rng(7)
    v = 10 ** rng.uniform(-7, math.log10(50.0), (400, 50))  # 2-d, as the phase grid passes them
    for d in (0.5, 3.0, 10.0):
        np.testing.assert_allclose(speed_at_dissipation(dissipation(v, d), d), v, rtol=1e-13, atol=0)


# ============================================================================= 2. d = 0: the undamped model
def undamped_contacts():
    out = [("forehead sphere", sphere(), LIMITS), ("forehead cylinder", cylinder(), LIMITS)]
    for name in ("chest", "hand", "upper_arm"):
        region = vs.body_region(name)
        orientation, c = region.contacts(LINK)[0]  # the upper arm: crossed (the link across the arm)
        out.append((region.label(orientation), c, region.limits()))
    return out


def test_undamped_limit_and_peak_equal_energy_method():
    mu = np.geomspace(0.05, 2000.0, 60)
    seen = set()
    for label, c, lim in undamped_contacts():
        budget = vs.energy_budget(c, lim.force, lim.pressure)
        seen.add(budget.binding)
        lim0 = vs.damped_limit(c, lim.force, lim.pressure, 0.0)
        assert lim0.binding == budget.binding and lim0.limit_penetration == budget.penetration
        np.testing.assert_allclose(lim0.max_speed(mu), vs.max_safe_speed(c, mu, math.inf, lim.force, lim.pressure),
                                   rtol=1e-12, atol=0, err_msg=label)
        lo, hi = lim0.max_speed_bracket(mu)
        np.testing.assert_array_equal(lo, hi)
        assert lim0.error_bound == 0.0
        # peaks: robot masses against the region's body mass, speeds up to the budget's
        m_r = np.array([0.5, 3.0, 20.0, 150.0])[:, None]
        v = np.array([0.05, 0.3, 1.0])[None, :] * float(np.min(vs.max_safe_speed(c, m_r, math.inf, lim.force,
                                                                                  lim.pressure)))
        phase = vs.peak(c, m_r, 4.0, v, method="phase", damping=0.0)
        energy = vs.peak(c, m_r, 4.0, v, method="energy")
        assert phase.method == "phase" and energy.method == "energy"
        for field in ("force", "pressure", "penetration", "energy"):
            np.testing.assert_allclose(getattr(phase, field), getattr(energy, field), rtol=1e-9, atol=0,
                                       err_msg=f"{label}: {field}")
        assert not np.any(phase.out_of_range)
    assert seen == {"force", "pressure"}


# ============================================================================= 3. against the time integration
# (reduced mass [kg], speed [m/s]) per damping [s/m]; the first, light and fast, has its force peak well before the
# penetration peak, where the phase grid must be refined in the right cells (before a fix it missed by 2e-5 .. 4e-5)
ODE_CASES = {0.5: [(0.5, 1.0), (200.0, 0.05)], 1.0: [(0.5, 1.0), (20.0, 0.2)], 3.0: [(0.5, 1.0), (5.0, 0.3)]}


@pytest.mark.parametrize("name, binding", [("sphere", "pressure"), ("cylinder", "force")])
@pytest.mark.parametrize("d", [0.5, 1.0, 3.0])
def test_phase_peak_matches_time_integration(name, binding, d):
    c = CONTACTS[name]()
    assert vs.energy_budget(c, LIMITS.force, LIMITS.pressure).binding == binding
    cases = ODE_CASES[d]
    mu = np.array([m for m, _ in cases])
    v0 = np.array([v for _, v in cases])
    force, pressure, pen, out = damped_peak(c, mu, v0, d)
    assert not out.any()
    for i, (m, v) in enumerate(cases):
        f_ref, p_ref, d_ref = hunt_crossley(c, m, v, d)
        assert force[i] == pytest.approx(f_ref, rel=1e-5) and pressure[i] == pytest.approx(p_ref, rel=1e-5)
        assert pen[i] == pytest.approx(d_ref, rel=1e-7)
        # at or below the exact peak (up to the table's own consistency, see TABLE_CONSISTENCY)
        assert force[i] <= f_ref * (1 + TABLE_CONSISTENCY) and pressure[i] <= p_ref * (1 + TABLE_CONSISTENCY)
        # damping moves the force peak before the penetration peak: above the elastic force there
        assert force[i] > float(c.table.force_at(d_ref))


def test_peak_defaults_to_tissue_damping_and_phase():
    c = damped_contact(cylinder(), 1.5)
    r = vs.peak(c, 4.0, 4.4, 0.4)
    assert r.method == "phase" and r.duration is None
    mu = 4.0 * 4.4 / 8.4
    f, p, pen, _ = damped_peak(cylinder(), mu, 0.4, 1.5)
    assert (r.force, r.pressure, r.penetration) == (pytest.approx(float(f), rel=1e-14),
                                                   pytest.approx(float(p), rel=1e-14),
                                                   pytest.approx(float(pen), rel=1e-14))
    assert r.energy == pytest.approx(0.5 * mu * 0.16, rel=1e-14)
    # an explicit damping overrides the tissue's; the adaptive (DOP853) method agrees
    zero = vs.peak(c, 4.0, 4.4, 0.4, damping=0.0)
    assert zero.method == "energy" and zero.force > r.force
    adaptive = vs.peak(c, 4.0, 4.4, 0.4, method="adaptive")
    assert adaptive.force == pytest.approx(r.force, rel=1e-6) and adaptive.pressure == pytest.approx(r.pressure,
                                                                                                  rel=1e-6)
    # damped_limit takes the tissue's damping too
    lim = vs.damped_limit(c, LIMITS.force, LIMITS.pressure)
    assert lim.damping == 1.5
    np.testing.assert_array_equal(lim.max_speed([0.3, 30.0]), limit("cylinder", 1.5).max_speed([0.3, 30.0]))


# ============================================================================= 4. the largest safe speed
LIMIT_CASES = [("sphere", 1.0, 0.5), ("sphere", 3.0, 20.0), ("sphere", 0.5, 200.0),
               ("cylinder", 3.0, 0.5), ("cylinder", 1.0, 20.0), ("cylinder", 0.5, 200.0)]


@pytest.mark.parametrize("name, d, mu", LIMIT_CASES)
def test_max_speed_safe_and_tight(name, d, mu):
    c, lim = CONTACTS[name](), limit(name, d)
    v_max = float(lim.max_speed(mu))
    lo, hi = (float(x) for x in lim.max_speed_bracket(mu))
    assert lo == v_max and lo <= hi and 1 - lo / hi <= lim.error_bound
    f, p, _ = hunt_crossley(c, mu, v_max, d)
    assert f <= LIMITS.force * (1 + 1e-9) and p <= LIMITS.pressure * (1 + 1e-9)
    # tight: the speed is at most error_bound below the exact one, so the peak is close to a limit
    assert worst_ratio(f, p) > 1 - 3 * lim.error_bound - 1e-6
    # the bracket's upper end is at or above the exact value, so a little faster than it breaks a limit. The phase
    # peak is at or below the exact one (test above), so its exceeding the limit by more than TABLE_CONSISTENCY
    # means the exact collision does
    faster = v_max * (1 + 2 * lim.error_bound + 1e-4)
    fp, pp, _, _ = damped_peak(c, [mu, mu], [v_max, faster], d)
    assert worst_ratio(fp[0], pp[0]) <= 1.0
    assert worst_ratio(fp[1], pp[1]) > 1.0 + TABLE_CONSISTENCY


@pytest.mark.parametrize("name", ["sphere", "cylinder"])
@pytest.mark.parametrize("d", [0.5, 1.0, 3.0])
def test_max_speed_bracket_and_monotone(name, d):
    lim = limit(name, d)
    assert lim.binding == vs.energy_budget(CONTACTS[name](), LIMITS.force, LIMITS.pressure).binding
    mu = np.geomspace(1e-2, 1e4, 20001)
    lo, hi = lim.max_speed_bracket(mu)
    v = lim.max_speed(mu)
    np.testing.assert_array_equal(v, lo)
    assert np.all(lo <= hi) and np.all(lo > 0)
    assert 0 < lim.error_bound < 5e-4
    assert np.max(1 - lo / hi) <= lim.error_bound * (1 + 1e-12)
    assert np.all(np.diff(v) <= 0), "max_speed must be non-increasing in the reduced mass"
    assert np.all(np.diff(hi) <= 0)
    # damping only helps at the largest masses: there the collision is slow and the budget is E* / mu
    e_star = vs.energy_budget(CONTACTS[name](), LIMITS.force, LIMITS.pressure).energy
    assert v[-1] >= math.sqrt(2 * e_star / mu[-1])
    assert float(lim.max_speed(math.inf)) == 0.0


# ============================================= the speed ratio over a family known by its energy and speed bounds

def _scan_ratio(lim, energy, speed, max_mass):
    """``max v / v_max(mu)`` over ``1/2 mu v^2 <= E``, ``v <= V`` and ``mu < max_mass``, by scanning the mass
    (2 * 10^5 masses from 1e-7 kg, the largest safe speed of the exact model's envelope at each)."""
    mu = np.geomspace(1e-7, min(max_mass, 1e9), 200001)
    mu = mu[mu < max_mass] if math.isfinite(max_mass) else mu
    v = np.minimum(speed, np.sqrt(2.0 * energy / mu))
    return float(np.max(v / lim.max_speed(mu)))


@pytest.mark.parametrize("name, d", [("sphere", 1.0), ("sphere", 3.0), ("cylinder", 0.5), ("cylinder", 3.0)])
@pytest.mark.parametrize("max_mass", [0.05, 4.4, 40.0, math.inf])
def test_speed_ratio_bound_covers_the_family_and_is_tight(name, d, max_mass):
    """Never below the largest ratio over every mass (scanned), and within 0.3 % of it, from light to heavy
    collisions; 0 without energy or speed."""
    lim = limit(name, d)
    rng = np.random.default_rng(7)
    for energy, speed in zip(10.0 ** rng.uniform(-4, 1, 12), 10.0 ** rng.uniform(-2, 1, 12)):
        scan = _scan_ratio(lim, energy, speed, max_mass)
        bound = float(lim.speed_ratio_bound(energy, speed, max_mass))
        assert scan <= bound, (energy, speed)
        if math.isfinite(max_mass):  # the scan stops at 1e9 kg: the clamped tail lies beyond it
            assert bound <= scan * 1.003, (energy, speed)
    np.testing.assert_array_equal(lim.speed_ratio_bound([0.0, 1.0], [1.0, 0.0], max_mass), [0.0, 0.0])
    # a mass bound per element, as one call per element
    caps = np.array([0.3, max_mass, 2.0])
    many = lim.speed_ratio_bound(0.05, 0.4, caps)
    np.testing.assert_array_equal(many, [float(lim.speed_ratio_bound(0.05, 0.4, m)) for m in caps])
    assert math.isinf(float(lim.speed_ratio_bound(math.inf, 1.0, max_mass)))


@pytest.mark.parametrize("max_mass", [4.4, math.inf])
def test_speed_ratio_bound_undamped_closed_form(max_mass):
    """Without damping ``v_max = sqrt(2 E* / mu)``, so the ratio ``v sqrt(mu / (2 E*))`` over the family is
    ``sqrt(E / E*)`` once the mass ``2 E / V^2`` is reachable, else ``V sqrt(M / (2 E*))`` at the largest mass."""
    c = sphere()
    lim = vs.damped_limit(c, LIMITS.force, LIMITS.pressure, 0.0)
    e_star = vs.energy_budget(c, LIMITS.force, LIMITS.pressure).energy
    for energy, speed in ((0.1, 0.5), (0.01, 2.0), (1.0, 0.1), (0.3, 0.3)):
        mu_c = 2.0 * energy / speed ** 2
        exact = math.sqrt(energy / e_star) if mu_c < max_mass else speed * math.sqrt(max_mass / (2.0 * e_star))
        bound = float(lim.speed_ratio_bound(energy, speed, max_mass))
        assert exact <= bound <= exact * (1.0 + 2.5e-3), (energy, speed)


def test_speed_ratio_bound_refuses_bad_input():
    lim = limit("sphere", 1.0)
    for e, v in ((-1.0, 1.0), (1.0, math.nan)):
        with pytest.raises(ValueError, match="energy and speed must be numbers >= 0"):
            lim.speed_ratio_bound(e, v)
    with pytest.raises(ValueError, match="max_reduced_mass must be > 0"):
        lim.speed_ratio_bound(1.0, 1.0, 0.0)


# ============================================================================= 5. monotone in mass and speed
@pytest.mark.parametrize("d", [0.5, 3.0])
def test_phase_peak_monotone_in_mass_and_speed(d):
    """The planner's surrogate relies on it (planner/surrogate.py): non-decreasing in mu and in v0."""
    mu = np.geomspace(0.05, 500.0, 101)
    v = np.linspace(0.01, 1.0, 81)
    fine = 5.0 * (1 + np.linspace(0.0, 1e-5, 21))  # steps of 5e-7 relative, ~100 times the phase peak's resolution
    for name in ("sphere", "cylinder"):
        c = CONTACTS[name]()
        cases = [("mass", damped_peak(c, mu, 0.15, d)), ("speed", damped_peak(c, 5.0, v, d)),
                 ("mass (fine)", damped_peak(c, fine, 0.3, d))]
        for what, (force, pressure, pen, out) in cases:
            assert not out.any()
            for label, arr in (("force", force), ("pressure", pressure), ("penetration", pen)):
                step = np.diff(arr)
                assert np.all(step >= 0), (f"{name}, d={d}: peak {label} falls with {what} by "
                                           f"{np.min(step / arr[1:]):.2e} relative")


def test_phase_peak_not_monotone_in_damping():
    """Documented in vsensor.damped: more damping dissipates more but adds d v to the force."""
    ds = np.linspace(0.0, 5.0, 11)
    p = np.array([float(damped_peak(sphere(), 0.5, 1.0, d)[1]) for d in ds])
    k = int(np.argmin(p))
    assert 0 < k < ds.size - 1  # falls, then rises again
    assert ds[k] == pytest.approx(1.0, abs=0.2)
    assert np.all(np.diff(p[:k + 1]) < 0) and np.all(np.diff(p[k:]) > 0)
    assert p[k] < 0.85 * p[0] and p[-1] > 1.1 * p[0]  # 2.60 MPa at d = 1 s/m, 3.11 at 0, 3.58 at 5


# ============================================================================= 6. at the undamped budget
X = np.array([0.5, 1.0, 1.5, 2.0, 3.0])  # d * v0 [-]


def ratio_at_undamped_budget(name, x, v0=0.5):
    """Worst limit ratio of the damped collision whose energy 1/2 mu v0^2 is the undamped budget E*."""
    c = CONTACTS[name]()
    e_star = vs.energy_budget(c, LIMITS.force, LIMITS.pressure).energy
    mu = 2 * e_star / v0**2
    out = []
    for xi in np.atleast_1d(x):
        f, p, _, oor = damped_peak(c, mu, v0, xi / v0)
        assert not oor
        out.append(worst_ratio(float(f), float(p)))
    return np.array(out), mu


def test_damped_collision_at_undamped_budget():
    sph, mu_s = ratio_at_undamped_budget("sphere", X)
    cyl, _ = ratio_at_undamped_budget("cylinder", X)
    # measured: sphere 0.934, 0.972, 1.037, 1.109, 1.257; cylinder 0.873, 0.846, 0.847, 0.859, 0.894
    np.testing.assert_allclose(sph, [0.934251, 0.972034, 1.036584, 1.108809, 1.256728], rtol=2e-5)
    np.testing.assert_allclose(cyl, [0.873422, 0.845610, 0.847073, 0.859140, 0.893647], rtol=2e-5)
    assert np.all(sph[X >= 1.5] > 1.0) and np.all(sph[X <= 1.0] < 1.0)  # the pressure-bound sphere: unsafe
    assert np.all(cyl < 1.0)  # the force-bound cylinder stays safe
    assert np.all(np.diff(sph) > 0)  # rising with d v0 from 0.5 on
    assert np.argmin(cyl) in (1, 2) and np.all(np.diff(cyl[1:]) > 0)  # a minimum near d v0 = 1 .. 1.5, then rising
    # a function of d v0 only: the same at another speed (and mass)
    np.testing.assert_allclose(ratio_at_undamped_budget("sphere", [1.5, 3.0], v0=0.2)[0], sph[[2, 4]], rtol=1e-7)
    # without damping the undamped budget is exactly at the (pressure) limit; a little damping stays close
    assert ratio_at_undamped_budget("sphere", 1e-6)[0][0] == pytest.approx(1.0, abs=1e-4)
    # the 4-digit values, checked by the time integration
    for x, expect in ((1.5, sph[2]), (3.0, sph[4])):
        f, p, _ = hunt_crossley(sphere(), mu_s, 0.5, x / 0.5)
        assert worst_ratio(f, p) == pytest.approx(expect, rel=1e-6)
        assert p / LIMITS.pressure > f / LIMITS.force  # the pressure binds


# ============================================================================= 7. bad input
@pytest.mark.parametrize("bad, shown", [(-1, "-1"), (float("nan"), "nan"), ("x", "'x'"), (math.inf, "inf")])
def test_tissue_rejects_bad_damping(bad, shown):
    with pytest.raises(ValueError, match=rf"Tissue damping.*got {shown}"):
        vs.Tissue(0.005, vs.NeoHookean(1e5), damping=bad)


def test_tissue_damping_stored_as_float():
    t = vs.Tissue(0.005, vs.NeoHookean(1e5), damping=2)
    assert t.damping == 2.0 and isinstance(t.damping, float)
    assert vs.Tissue(0.005, vs.NeoHookean(1e5)).damping == 0.0


def test_bad_damping_in_peak_and_limit():
    c = cylinder()
    with pytest.raises(ValueError, match=r"damping.*-0\.1"):
        vs.peak(c, 5.0, 4.4, 0.3, damping=-0.1)
    with pytest.raises(ValueError, match=r"damping.*-0\.1"):
        vs.peak(c, 5.0, 4.4, 0.3, method="phase", damping=-0.1)
    with pytest.raises(ValueError, match=r"damping.*nan"):
        vs.damped_limit(c, LIMITS.force, LIMITS.pressure, damping=float("nan"))
    with pytest.raises(ValueError, match=r"damping.*scalar"):
        vs.damped_limit(c, LIMITS.force, LIMITS.pressure, damping=[0.5, 1.0])
    with pytest.raises(ValueError, match=r"damping"):
        damped_peak(c, 5.0, 0.3, -1.0)
    with pytest.raises(ValueError, match="reduced_mass"):
        limit("cylinder", 1.0).max_speed(0.0)


def test_energy_method_refuses_damped_tissue():
    c = damped_contact(cylinder(), 0.8)
    with pytest.raises(ValueError, match=r"damping = 0\.8 s/m.*'phase'"):
        vs.peak(c, 5.0, 4.4, 0.3, method="energy")
    with pytest.raises(ValueError, match="'phase'"):
        vs.peak(cylinder(), 5.0, 4.4, 0.3, method="energy", damping=0.8)


def test_out_of_range_is_flagged_and_infinite():
    c = cylinder()
    r = vs.peak(c, [5.0, 5.0], math.inf, [0.3, 50.0], method="phase", damping=1.0)
    assert list(r.out_of_range) == [False, True]
    assert np.isfinite(r.force[0]) and r.force[1] == math.inf and r.pressure[1] == math.inf
    assert r.penetration[1] == math.inf
    assert bool(r.bone_contact[1]) is False  # the neo-Hookean range ends at strain 0.99, before bone
    f, p, pen, out = damped_peak(c, 1e4, 10.0, 3.0)
    assert bool(out) and f == math.inf and p == math.inf and pen == math.inf
    # zero speed: no collision
    f, p, pen, out = damped_peak(c, 5.0, 0.0, 1.0)
    assert (float(f), float(p), float(pen), bool(out)) == (0.0, 0.0, 0.0, False)
