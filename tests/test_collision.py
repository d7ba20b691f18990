"""Tests for vsensor.collision: the two-mass collision model (paper Eq. 7-11).

Reference values are computed in the tests themselves:

* the Winkler (linear law) cylinder-on-flat contact has a closed form, ``F(d) = lambda E w / h * A(d)``
  with ``A`` the circular-segment area of height ``d``, and ``W(d) = int_0^d F``;
* time-domain references integrate the equations of motion with ``scipy.integrate.solve_ivp`` on that
  closed form (single mass, two masses, Hunt-Crossley damping);
* the contact duration is the classical quadrature ``t = 2 int_0^dmax dd / sqrt(2 (E - W(d)) / mu)``.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq, minimize_scalar

import vsensor as vs

LAM = math.pi / 2  # default shape factor (paper, cylinder)

# Winkler cylinder-on-flat contact: radius R, contact length w, layer h, modulus E.
R_W, W_W, H_W, E_W = 0.010, 0.040, 0.004, 1.0e5

# The paper's contact: Cylinder(37.5 mm) on Sphere(91.4 mm), h = 5.3 mm, neo-Hookean.
MU_PAPER = 4.1e5
H_PAPER = 0.0053


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def winkler():
    c = vs.Contact(vs.Cylinder(R_W, length=W_W), vs.Flat(), vs.Tissue(H_W, vs.Linear(E_W)))
    c.table  # build once
    return c


@pytest.fixture(scope="module")
def paper_contact():
    c = vs.Contact(vs.Cylinder(0.0375), vs.Sphere(0.0914), vs.Tissue(H_PAPER, vs.NeoHookean(MU_PAPER)))
    c.table
    return c


# ----------------------------------------------------------------------------- closed forms (independent)
def seg_area(d):
    """Area of a circular segment of height d of a circle of radius R_W (stable at small d)."""
    d = min(max(d, 0.0), R_W)
    half_angle = 2.0 * math.asin(math.sqrt(d / (2.0 * R_W)))  # = acos(1 - d/R)
    return R_W * R_W * half_angle - (R_W - d) * math.sqrt(max(2.0 * R_W * d - d * d, 0.0))


def f_winkler(d):
    """Closed-form Winkler force [N]: lambda * E/h * w * segment area."""
    return LAM * E_W / H_W * W_W * seg_area(d)


def w_winkler(d, lo=0.0):
    """Closed-form stored energy int_lo^d F [J] (quadrature of the segment area)."""
    if d <= lo:
        return 0.0
    return LAM * E_W / H_W * W_W * quad(seg_area, lo, d, epsabs=0.0, epsrel=1e-12, limit=200)[0]


def d_of_energy(energy):
    """Penetration with W(d) = energy, by root finding on the closed form."""
    return brentq(lambda x: w_winkler(x) - energy, 0.0, H_W, xtol=1e-18, rtol=4 * np.finfo(float).eps)


# ----------------------------------------------------------------------------- 1. closed form
@pytest.mark.parametrize("mass, speed", [(1.0, 0.1), (5.0, 0.2), (10.0, 0.1), (2.0, 0.3), (0.5, 0.05), (20.0, 0.08)])
def test_winkler_energy_method_matches_closed_form(winkler, mass, speed):
    energy = 0.5 * mass * speed**2
    r = vs.peak(winkler, mass, math.inf, speed)
    assert not r.out_of_range and not r.bone_contact
    assert r.method == "energy" and r.duration is None
    assert r.energy == pytest.approx(energy, rel=1e-14)
    # the penetration solves 1/2 mu v^2 = W(d)
    assert w_winkler(r.penetration) == pytest.approx(energy, rel=1e-6)
    d_exact = d_of_energy(energy)
    assert r.penetration == pytest.approx(d_exact, rel=1e-6)
    # and the force is the closed-form F at that penetration
    assert r.force == pytest.approx(f_winkler(d_exact), rel=1e-6)
    # peak pressure of Eq. 2: lambda * E * d / h
    assert r.pressure == pytest.approx(LAM * E_W * d_exact / H_W, rel=1e-6)


def _ivp_single(mu, v0, damping=0.0):
    """mu d'' = -F(d) (1 + D d'), independent of vsensor; events: peak (d' = 0) and separation (d = 0)."""

    def rhs(t, y):
        return [y[1], -f_winkler(max(y[0], 0.0)) * (1.0 + damping * y[1]) / mu]

    def at_peak(t, y):
        return y[1]

    at_peak.direction = -1

    def separated(t, y):
        return y[0]

    separated.terminal, separated.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 1.0), [0.0, v0], method="DOP853", rtol=1e-12, atol=1e-16,
                    events=(at_peak, separated), dense_output=True)
    assert sol.status == 1  # stopped at separation
    return sol


@pytest.mark.parametrize("mass, speed", [(1.0, 0.1), (5.0, 0.2), (2.0, 0.3)])
def test_winkler_independent_time_domain(winkler, mass, speed):
    sol = _ivp_single(mass, speed)
    d_peak = float(sol.y_events[0][0][0])
    f_peak = f_winkler(d_peak)
    r = vs.peak(winkler, mass, math.inf, speed, method="energy")
    assert r.force == pytest.approx(f_peak, rel=1e-5)
    assert r.penetration == pytest.approx(d_peak, rel=1e-5)


def test_winkler_two_mass_time_domain(winkler):
    """Eq. 7-8 with two free masses, integrated independently, equals the library's reduced-mass result."""
    m_r, m_h, v0 = 6.0, 4.4, 0.25

    def rhs(t, y):
        f = f_winkler(max(y[0] - y[2], 0.0))
        return [y[1], -f / m_r, y[3], f / m_h]

    def closing(t, y):
        return y[1] - y[3]

    closing.terminal, closing.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 1.0), [0.0, v0, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-16,
                    events=closing)
    y = sol.y_events[0][0]
    d_peak = y[0] - y[2]
    for method in ("energy", "adaptive"):
        r = vs.peak(winkler, m_r, m_h, v0, method=method)
        assert r.penetration == pytest.approx(d_peak, rel=1e-6), method
        assert r.force == pytest.approx(f_winkler(d_peak), rel=1e-6), method
    # momentum is conserved in the independent run: both masses move at the common speed at the peak
    assert y[1] == pytest.approx(m_r * v0 / (m_r + m_h), rel=1e-9)


# ----------------------------------------------------------------------------- 2. energy vs time domain
PAPER_QUERIES = [(1.0, 4.4, 0.2), (5.0, math.inf, 0.5), (10.0, 4.4, 0.3), (20.0, math.inf, 0.8), (2.5, 4.4, 1.2)]


def test_adaptive_agrees_with_energy(paper_contact):
    mr, mh, v = (np.array(c) for c in zip(*PAPER_QUERIES))
    e = vs.peak(paper_contact, mr, mh, v, method="energy")
    a = vs.peak(paper_contact, mr, mh, v, method="adaptive")
    assert not e.out_of_range.any() and not a.out_of_range.any()
    for name in ("force", "pressure", "penetration"):
        np.testing.assert_allclose(getattr(a, name), getattr(e, name), rtol=1e-4, atol=0, err_msg=name)
    assert np.all(np.isfinite(a.duration)) and np.all(a.duration > 0)
    # independent of the solvers: the pressure is Eq. 2 at the penetration
    s = 1.0 - e.penetration / H_PAPER
    np.testing.assert_allclose(e.pressure, LAM * MU_PAPER * (s**-2 - s), rtol=1e-12)


@pytest.mark.parametrize("mass, speed", [(1.0, 0.1), (5.0, 0.2), (2.0, 0.3)])
def test_adaptive_duration_matches_quadrature(winkler, mass, speed):
    energy = 0.5 * mass * speed**2
    d_max = d_of_energy(energy)

    # t = 2 int_0^dmax dd / sqrt(2 (E - W(d)) / mu); substitute d = dmax - u^2 to remove the 1/sqrt end
    # singularity, and write E - W(d) = int_d^dmax F to avoid cancellation.
    def integrand(u):
        d = d_max - u * u
        return 2.0 * u / math.sqrt(2.0 * w_winkler(d_max, lo=d) / mass) if u > 0 else 2.0 / math.sqrt(
            2.0 * f_winkler(d_max) / mass)

    t_quad = 2.0 * quad(integrand, 0.0, math.sqrt(d_max), epsabs=0.0, epsrel=1e-10, limit=200)[0]
    r = vs.peak(winkler, mass, math.inf, speed, method="adaptive")
    assert r.duration == pytest.approx(t_quad, rel=1e-6)
    # and the independent ODE separates at the same time
    sol = _ivp_single(mass, speed)
    t_sep = float(sol.t_events[1][0])
    assert t_sep == pytest.approx(t_quad, rel=1e-6)
    # undamped: the duration is twice the time to peak
    assert 2.0 * float(sol.t_events[0][0]) == pytest.approx(r.duration, rel=1e-6)


# queries of the paper-method accuracy test (all inside the range, peaks well before 20 ms)
PAPER_MR = np.array([1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 4.0, 6.0])
PAPER_MH = np.array([4.4, math.inf, 4.4, 4.4, math.inf, 4.4, math.inf, 4.4])
PAPER_V = np.array([0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.45, 0.5])


def _rel_err(res, ref):
    return {n: np.abs(np.asarray(getattr(res, n)) / np.asarray(getattr(ref, n)) - 1.0)
            for n in ("force", "pressure", "penetration")}


@pytest.fixture(scope="module")
def paper_runs(paper_contact):
    args = (paper_contact, PAPER_MR, PAPER_MH, PAPER_V)
    # Only the peaks of the refined runs are compared, and every query peaks before 11 ms (the adaptive
    # durations are 12.7-22 ms): they stop at PEAKS_BY, which gives the peaks of t_end = 20 ms bitwise
    # (a query still loading at t_end would raise) at 60 % of the steps.
    peaks = dict(method="paper", t_end=PEAKS_BY)
    return {
        "energy": vs.peak(*args),
        "adaptive": vs.peak(*args, method="adaptive"),
        (2e-4, 30): vs.peak(*args, method="paper"),  # the paper's settings (defaults), durations to 20 ms
        (1e-4, 60): vs.peak(*args, dt=1e-4, elements=60, **peaks),
        (2e-4, 60): vs.peak(*args, dt=2e-4, elements=60, **peaks),
        (2e-4, None): vs.peak(*args, dt=2e-4, elements=None, **peaks),
        (1e-4, None): vs.peak(*args, dt=1e-4, elements=None, **peaks),
    }


PEAKS_BY = 0.012  # [s]


def test_refined_runs_to_peaks_by_give_the_peaks_of_20_ms(paper_contact, paper_runs):
    """The shortened refined runs are the 20 ms runs as far as peaks go (checked on the cheapest one)."""
    full = vs.peak(paper_contact, PAPER_MR, PAPER_MH, PAPER_V, method="paper", dt=2e-4, elements=None)
    for name in ("force", "pressure", "penetration"):
        np.testing.assert_array_equal(getattr(paper_runs[(2e-4, None)], name), getattr(full, name))


def test_paper_method_within_its_error(paper_runs):
    ref = paper_runs["energy"]
    base = paper_runs[(2e-4, 30)]
    assert base.method == "paper"
    assert not np.any(base.out_of_range)
    for name, err in _rel_err(base, ref).items():
        assert err.max() < 2e-3, name
    # the duration: where the contact separated before t_end = 20 ms it matches the adaptive solver's
    adaptive = paper_runs["adaptive"]
    done = adaptive.duration < 0.02
    assert done.sum() >= 4
    np.testing.assert_allclose(base.duration[done], adaptive.duration[done], rtol=1e-3)
    assert np.all(np.isinf(base.duration[~done]))


def test_paper_method_converges_when_refined(paper_runs):
    """Halving dt and doubling the elements shrinks the error (worst case and RMS over the queries)."""
    ref = paper_runs["energy"]
    coarse, fine = _rel_err(paper_runs[(2e-4, 30)], ref), _rel_err(paper_runs[(1e-4, 60)], ref)
    for name in coarse:
        assert fine[name].max() < coarse[name].max(), name
        assert np.sqrt(np.mean(fine[name] ** 2)) < np.sqrt(np.mean(coarse[name] ** 2)), name


def test_paper_method_time_step_error_shrinks(paper_runs):
    """Time-step error alone (exact tabulated force): halving dt shrinks it."""
    ref = paper_runs["energy"]
    coarse, fine = _rel_err(paper_runs[(2e-4, None)], ref), _rel_err(paper_runs[(1e-4, None)], ref)
    for name in coarse:
        assert fine[name].max() < coarse[name].max(), name


def test_paper_method_element_error_shrinks(paper_runs):
    """Element error alone (same dt): the gap to the exact-force run shrinks when the elements double."""
    exact = paper_runs[(2e-4, None)]
    e30, e60 = _rel_err(paper_runs[(2e-4, 30)], exact), _rel_err(paper_runs[(2e-4, 60)], exact)
    for name in e30:
        assert e60[name].max() < e30[name].max(), name


# ----------------------------------------------------------------------------- 3. reduced mass
@settings(max_examples=40, deadline=None)
@given(m_r=st.floats(0.05, 200.0), m_h=st.floats(0.05, 200.0))
def test_reduced_mass_closed_form(m_r, m_h):
    assert vs.reduced_mass(m_r, m_h) == pytest.approx(m_r * m_h / (m_r + m_h), rel=1e-12)
    # clamped: the reduced mass is the robot mass (computed as 1/(1/m + 0): equal to within one ulp)
    assert vs.reduced_mass(m_r, math.inf) == pytest.approx(m_r, rel=4e-16, abs=0)
    assert vs.reduced_mass(m_r, m_h) < min(m_r, m_h)


def test_reduced_mass_broadcasts():
    out = vs.reduced_mass(np.array([[1.0], [2.0]]), np.array([1.0, 3.0, math.inf]))
    np.testing.assert_allclose(out, [[0.5, 0.75, 1.0], [2.0 / 3.0, 1.2, 2.0]], rtol=1e-14)


@settings(max_examples=40, deadline=None)
@given(m_r=st.floats(0.1, 50.0), m_h=st.floats(0.1, 50.0), v=st.floats(0.0, 2.0))
def test_two_mass_equals_single_mass_at_reduced_mass(paper_contact, m_r, m_h, v):
    mu = m_r * m_h / (m_r + m_h)
    two = vs.peak(paper_contact, m_r, m_h, v)
    one = vs.peak(paper_contact, mu, math.inf, v)
    assert two.out_of_range == one.out_of_range
    for name in ("force", "pressure", "penetration", "energy"):
        assert getattr(two, name) == pytest.approx(getattr(one, name), rel=1e-9), name
    assert two.energy == pytest.approx(0.5 * mu * v * v, rel=1e-12)


def test_clamped_is_single_mass_adaptive(paper_contact):
    m_r, m_h, v = 5.0, 4.4, 0.5
    mu = m_r * m_h / (m_r + m_h)
    two = vs.peak(paper_contact, m_r, m_h, v, method="adaptive")
    one = vs.peak(paper_contact, mu, math.inf, v, method="adaptive")
    for name in ("force", "pressure", "penetration", "duration"):
        assert getattr(two, name) == pytest.approx(getattr(one, name), rel=1e-9), name
    # a clamped contact with the same robot is harder than a free head
    clamped = vs.peak(paper_contact, m_r, math.inf, v, method="adaptive")
    assert clamped.force > two.force and clamped.pressure > two.pressure


@settings(max_examples=30, deadline=None)
@given(m_r=st.floats(0.1, 50.0), v=st.floats(0.01, 1.0))
def test_energy_penetration_solves_energy_balance(paper_contact, m_r, v):
    """W(delta_max) = 1/2 mu v^2 with W from the contact's own quadrature (not the table)."""
    r = vs.peak(paper_contact, m_r, 4.4, v)
    if r.out_of_range:  # beyond the table: the energy exceeds W at max_strain
        assert r.energy > float(paper_contact.energy(paper_contact.max_penetration))
        return
    assert float(paper_contact.energy(r.penetration)) == pytest.approx(r.energy, rel=1e-6)
    assert float(paper_contact.force(r.penetration)) == pytest.approx(r.force, rel=1e-6)


# ----------------------------------------------------------------------------- 4. monotonicity
masses = st.floats(0.1, 100.0)
factors = st.floats(1.0, 10.0)
human = st.sampled_from([0.6, 4.4, 40.0, math.inf])


@settings(max_examples=40, deadline=None)
@given(m=masses, k=factors, m_h=human, v=st.floats(0.0, 3.0))
def test_monotone_in_robot_mass(paper_contact, m, k, m_h, v):
    lo = vs.peak(paper_contact, m, m_h, v)
    hi = vs.peak(paper_contact, m * k, m_h, v)
    assert hi.force >= lo.force
    assert hi.pressure >= lo.pressure
    assert hi.penetration >= lo.penetration


@settings(max_examples=40, deadline=None)
@given(m=masses, m_h=human, v=st.floats(0.0, 3.0), k=factors)
def test_monotone_in_speed(paper_contact, m, m_h, v, k):
    lo = vs.peak(paper_contact, m, m_h, v)
    hi = vs.peak(paper_contact, m, m_h, v * k)
    assert hi.force >= lo.force
    assert hi.pressure >= lo.pressure
    assert hi.penetration >= lo.penetration


def test_monotone_on_a_dense_sweep(paper_contact, winkler):
    """Strictly increasing over a fine speed grid up to the edge of the range (no spline wiggles)."""
    for contact in (paper_contact, winkler):
        v_top = math.sqrt(2.0 * contact.table.max_energy / 5.0)
        v = np.linspace(1e-4, v_top * (1 - 1e-9), 4001)
        r = vs.peak(contact, 5.0, math.inf, v)
        assert not np.any(r.out_of_range)
        for name in ("force", "pressure", "penetration"):
            assert np.all(np.diff(getattr(r, name)) > 0), name


@settings(max_examples=25, deadline=None)
@given(m=masses, m_h=human)
def test_zero_speed_gives_zero(paper_contact, m, m_h):
    r = vs.peak(paper_contact, m, m_h, 0.0)
    assert (r.force, r.pressure, r.penetration, r.energy) == (0.0, 0.0, 0.0, 0.0)
    assert r.out_of_range is False and r.bone_contact is False


def test_zero_speed_time_domain(paper_contact):
    for method in ("adaptive", "paper"):
        r = vs.peak(paper_contact, [2.0, 3.0], 4.4, [0.0, 0.0], method=method)
        np.testing.assert_array_equal(r.force, [0.0, 0.0])
        np.testing.assert_array_equal(r.pressure, [0.0, 0.0])
        np.testing.assert_array_equal(r.duration, [0.0, 0.0])


def test_broadcasting_equals_loop(paper_contact):
    mr = np.array([[1.0], [5.0], [20.0]])
    v = np.array([0.1, 0.3, 0.7, 1.1])
    r = vs.peak(paper_contact, mr, 4.4, v)
    assert r.force.shape == (3, 4) and r.out_of_range.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            s = vs.peak(paper_contact, float(mr[i, 0]), 4.4, float(v[j]))
            assert isinstance(s.force, float) and isinstance(s.out_of_range, bool)
            assert r.force[i, j] == s.force and r.pressure[i, j] == s.pressure
            assert r.out_of_range[i, j] == s.out_of_range


# ----------------------------------------------------------------------------- 5. damping
def test_hunt_crossley_damping_independent(winkler):
    """Adaptive with damping equals an independent Hunt-Crossley integration on the closed form."""
    mass, v0, damping = 2.0, 0.3, 0.8
    sol = _ivp_single(mass, v0, damping)
    t_peak, t_sep = float(sol.t_events[0][0]), float(sol.t_events[1][0])
    d_peak = float(sol.y_events[0][0][0])

    def total_force(t):
        d, vel = sol.sol(t)
        return f_winkler(max(d, 0.0)) * (1.0 + damping * vel)

    ts = np.linspace(0.0, t_peak, 4001)
    vals = np.array([total_force(t) for t in ts])
    k = int(np.argmax(vals))
    best = minimize_scalar(lambda t: -total_force(t), bounds=(ts[max(k - 1, 0)], ts[min(k + 1, ts.size - 1)]),
                           method="bounded", options={"xatol": 1e-14})
    f_peak = max(vals[k], -best.fun)
    assert f_peak > f_winkler(d_peak)  # damping moves the force peak before the penetration peak

    r = vs.peak(winkler, mass, math.inf, v0, method="adaptive", damping=damping)
    undamped = vs.peak(winkler, mass, math.inf, v0, method="adaptive")
    assert r.penetration == pytest.approx(d_peak, rel=1e-6)
    assert r.force == pytest.approx(f_peak, rel=1e-6)
    assert r.duration == pytest.approx(t_sep, rel=1e-6)
    assert r.penetration < undamped.penetration
    assert math.isfinite(r.duration) and r.duration > 0


def test_damping_paper_contact(paper_contact):
    mr, mh, v = np.array([2.0, 5.0, 10.0]), np.array([4.4, math.inf, 4.4]), np.array([0.2, 0.4, 0.3])
    undamped = vs.peak(paper_contact, mr, mh, v, method="adaptive")
    damped = vs.peak(paper_contact, mr, mh, v, method="adaptive", damping=0.5)
    assert np.all(damped.penetration < undamped.penetration)
    assert np.all(np.isfinite(damped.duration)) and np.all(damped.duration > 0)
    assert not np.any(damped.out_of_range)
    # explicit zero damping is the undamped model
    zero = vs.peak(paper_contact, mr, mh, v, method="adaptive", damping=0.0)
    np.testing.assert_array_equal(zero.force, undamped.force)


def test_energy_method_rejects_damping(paper_contact):
    with pytest.raises(ValueError, match="damping = 0.5 s/m"):
        vs.peak(paper_contact, 5.0, 4.4, 0.3, method="energy", damping=0.5)
    with pytest.raises(ValueError, match="damping"):
        vs.peak(paper_contact, 5.0, 4.4, 0.3, method="adaptive", damping=-0.1)


# ----------------------------------------------------------------------------- 6. out of range
def _assert_unsafe(r):
    for name in ("force", "pressure", "penetration"):
        val = getattr(r, name)
        assert val == math.inf, name
    for name in ("force", "pressure", "penetration", "energy"):
        assert not math.isnan(getattr(r, name)), name


def test_out_of_range_linear_is_bone_contact(winkler):
    e_max = winkler.table.max_energy
    # independent: W at full compression (strain 1) from the closed form
    assert e_max == pytest.approx(w_winkler(H_W), rel=1e-9)
    mass = 3.0
    v = math.sqrt(2.0 * e_max * 1.05 / mass)
    for method in ("energy", "adaptive"):
        r = vs.peak(winkler, mass, math.inf, v, method=method)
        assert r.out_of_range is True and r.bone_contact is True, method
        _assert_unsafe(r)
        assert r.energy == pytest.approx(1.05 * e_max, rel=1e-12)
    # just inside the range: finite and flagged safe
    inside = vs.peak(winkler, mass, math.inf, math.sqrt(2.0 * e_max * 0.99 / mass))
    assert inside.out_of_range is False and inside.bone_contact is False
    assert math.isfinite(inside.force)


def test_out_of_range_duration_is_not_zero(winkler):
    """An out-of-range (bone-contact) collision did happen: its duration must not read 0 s, the value
    reported for no contact at all (speed 0). The paper method reports inf (not separated); the adaptive
    method must agree with it."""
    e_max = winkler.table.max_energy
    v = np.array([math.sqrt(2.0 * e_max * 1.05 / 3.0), 0.0])
    paper = vs.peak(winkler, 3.0, math.inf, v, method="paper")
    adaptive = vs.peak(winkler, 3.0, math.inf, v, method="adaptive")
    np.testing.assert_array_equal(paper.out_of_range, [True, False])
    np.testing.assert_array_equal(adaptive.out_of_range, [True, False])
    np.testing.assert_array_equal(paper.duration, [math.inf, 0.0])
    np.testing.assert_array_equal(adaptive.duration, paper.duration)


def test_out_of_range_mixed_array(winkler):
    e_max = winkler.table.max_energy
    v = np.sqrt(2.0 * e_max * np.array([0.5, 2.0, 0.9]) / 1.0)
    r = vs.peak(winkler, 1.0, math.inf, v)
    np.testing.assert_array_equal(r.out_of_range, [False, True, False])
    np.testing.assert_array_equal(r.bone_contact, [False, True, False])
    assert np.isinf(r.force[1]) and np.isfinite(r.force[[0, 2]]).all()
    assert not np.isnan(r.force).any() and not np.isnan(r.pressure).any()


def test_out_of_range_neo_hookean_not_bone(paper_contact):
    e_max = paper_contact.table.max_energy
    assert paper_contact.tissue.law.max_strain < 1.0
    v = math.sqrt(2.0 * e_max * 1.3 / 50.0)
    r = vs.peak(paper_contact, 50.0, math.inf, v)
    assert r.out_of_range is True and r.bone_contact is False
    _assert_unsafe(r)


# ----------------------------------------------------------------------------- 7. truncation
def test_paper_t_end_too_short_raises(paper_contact):
    with pytest.raises(ValueError, match="t_end"):
        vs.peak(paper_contact, 5.0, 4.4, 0.3, method="paper", t_end=1e-3)


def test_adaptive_t_end_too_short_raises(paper_contact):
    with pytest.raises(ValueError, match="t_end"):
        vs.peak(paper_contact, 5.0, 4.4, 0.3, method="adaptive", t_end=1e-3)


def test_adaptive_t_end_after_peak_gives_open_duration(paper_contact):
    full = vs.peak(paper_contact, 5.0, 4.4, 0.3, method="adaptive")
    cut = vs.peak(paper_contact, 5.0, 4.4, 0.3, method="adaptive", t_end=0.75 * full.duration)
    assert cut.duration == math.inf
    assert cut.force == pytest.approx(full.force, rel=1e-9)


# ----------------------------------------------------------------------------- 8. bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(robot_mass=math.nan), r"robot_mass.*nan"),
        (dict(robot_mass=-1.0), r"robot_mass.*-1\.0"),
        (dict(robot_mass=0.0), r"robot_mass.*0\.0"),
        (dict(robot_mass=math.inf), r"robot_mass.*inf"),
        (dict(robot_mass=[1.0, -2.5]), r"robot_mass.*-2\.5"),
        (dict(human_mass=-4.4), r"human_mass.*-4\.4"),
        (dict(human_mass=math.nan), r"human_mass.*nan"),
        (dict(human_mass=0.0), r"human_mass.*0\.0"),
        (dict(speed=-0.3), r"speed.*-0\.3"),
        (dict(speed=math.nan), r"speed.*nan"),
        (dict(speed=math.inf), r"speed.*inf"),
        (dict(method="rk45"), r"method.*rk45"),
    ],
)
def test_bad_input_raises(paper_contact, kwargs, match):
    args = dict(robot_mass=5.0, human_mass=4.4, speed=0.3) | kwargs
    with pytest.raises(ValueError, match=match):
        vs.peak(paper_contact, **args)


@pytest.mark.parametrize("method", ["adaptive", "paper"])
def test_bad_input_time_domain(paper_contact, method):
    with pytest.raises(ValueError, match=r"speed.*-0\.3"):
        vs.peak(paper_contact, 5.0, 4.4, -0.3, method=method)
    with pytest.raises(ValueError, match=r"robot_mass.*nan"):
        vs.peak(paper_contact, math.nan, 4.4, 0.3, method=method)
