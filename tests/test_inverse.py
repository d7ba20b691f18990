"""Tests for vsensor.inverse: energy budget E* and maximum safe speed v_max = sqrt(2 E* / mu)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq

import vsensor as vs

LAM = math.pi / 2
R_W, W_W, H_W, E_W = 0.010, 0.040, 0.004, 1.0e5
MU_F, H_F = vs.regions.FOREHEAD_MU, 0.0053


@pytest.fixture(scope="module")
def forehead():
    c = vs.regions.FOREHEAD.contact(vs.Cylinder(0.0375))
    c.table
    return c


@pytest.fixture(scope="module")
def winkler():
    c = vs.Contact(vs.Cylinder(R_W, length=W_W), vs.Flat(), vs.Tissue(H_W, vs.Linear(E_W)))
    c.table
    return c


# ----------------------------------------------------------------------------- independent closed forms
def seg_area(d):
    d = min(max(d, 0.0), R_W)
    return R_W * R_W * 2.0 * math.asin(math.sqrt(d / (2.0 * R_W))) - (R_W - d) * math.sqrt(
        max(2.0 * R_W * d - d * d, 0.0))


def f_winkler(d):
    return LAM * E_W / H_W * W_W * seg_area(d)


def w_winkler(d):
    return LAM * E_W / H_W * W_W * quad(seg_area, 0.0, d, epsabs=0.0, epsrel=1e-12, limit=200)[0]


def neo_hookean_strain(pressure):
    """Strain at which lambda * mu (s^-2 - s) = pressure (s = 1 - eps), by root finding."""
    return brentq(lambda e: LAM * MU_F * ((1 - e) ** -2 - (1 - e)) - pressure, 0.0, 0.99, xtol=1e-15)


# ----------------------------------------------------------------------------- closed-form budget
@pytest.mark.parametrize(
    "force_limit, pressure_limit, binding",
    [(40.0, 1e6, "force"), (60.0, 1e5, "pressure"), (30.0, 1.2e5, "force"), (60.0, 4e4, "pressure")],
)
def test_winkler_budget_closed_form(winkler, force_limit, pressure_limit, binding):
    d_f = brentq(lambda d: f_winkler(d) - force_limit, 1e-12, H_W, xtol=1e-18)
    d_p = H_W * pressure_limit / (LAM * E_W)
    assert (d_f < d_p) == (binding == "force")  # the case really binds as labelled
    d = min(d_f, d_p)
    b = vs.energy_budget(winkler, force_limit, pressure_limit)
    assert b.binding == binding
    assert b.penetration == pytest.approx(d, rel=1e-7)
    assert b.energy == pytest.approx(w_winkler(d), rel=1e-6)
    for m_r, m_h in [(2.0, math.inf), (7.0, 4.4)]:
        mu = 1.0 / (1.0 / m_r + 1.0 / m_h)
        v = vs.max_safe_speed(winkler, m_r, m_h, force_limit, pressure_limit)
        assert v == pytest.approx(math.sqrt(2.0 * w_winkler(d) / mu), rel=1e-6)


def test_forehead_budget_independent(forehead):
    """Force- and pressure-bound budgets from the contact's quadrature and the law in closed form."""
    # pressure bound: the strain is where lambda * P(eps) = P_lim
    b = vs.energy_budget(forehead, 1e4, 2e6)
    d_p = H_F * neo_hookean_strain(2e6)
    assert b.binding == "pressure"
    assert b.penetration == pytest.approx(d_p, rel=1e-9)
    assert b.energy == pytest.approx(float(forehead.energy(d_p)), rel=1e-6)
    # force bound: the penetration where the quadrature force equals the limit
    b = vs.energy_budget(forehead, 130.0, 1e8)
    d_f = brentq(lambda d: float(forehead.force(d)) - 130.0, 1e-7, 0.5 * H_F, xtol=1e-15)
    assert b.binding == "force"
    assert b.penetration == pytest.approx(d_f, rel=1e-6)
    assert b.energy == pytest.approx(float(forehead.energy(d_f)), rel=1e-6)


# ----------------------------------------------------------------------------- round trip
human = st.sampled_from([0.6, 4.4, 40.0, math.inf])


@settings(max_examples=40, deadline=None)
@given(force_limit=st.floats(20.0, 3000.0), pressure_limit=st.floats(1e5, 5e7),
       m_r=st.floats(0.2, 60.0), m_h=human)
def test_round_trip_hits_binding_limit(forehead, force_limit, pressure_limit, m_r, m_h):
    b = vs.energy_budget(forehead, force_limit, pressure_limit)
    v = vs.max_safe_speed(forehead, m_r, m_h, force_limit, pressure_limit)
    r = vs.peak(forehead, m_r, m_h, v)
    assert not r.out_of_range
    assert r.energy == pytest.approx(b.energy, rel=1e-12)
    # both limits are respected ...
    assert r.force <= force_limit * (1 + 1e-6)
    assert r.pressure <= pressure_limit * (1 + 1e-6)
    # ... and the binding one is hit
    if b.binding == "force":
        assert r.force == pytest.approx(force_limit, rel=1e-6)
    elif b.binding == "pressure":
        assert r.pressure == pytest.approx(pressure_limit, rel=1e-6)
    else:
        assert b.binding == "range"
        assert b.energy == pytest.approx(forehead.table.max_energy, rel=1e-12)
    # the speed is the largest: 0.1 % faster breaks the binding limit
    faster = vs.peak(forehead, m_r, m_h, v * 1.001)
    if b.binding == "force":
        assert faster.force > force_limit
    elif b.binding == "pressure":
        assert faster.pressure > pressure_limit
    else:
        assert faster.out_of_range


def test_round_trip_both_bindings_occur(forehead):
    """The round-trip property above sees both bindings in its limit box."""
    assert vs.energy_budget(forehead, 130.0, 1.3e6).binding == "force"
    assert vs.energy_budget(forehead, 3000.0, 1e5).binding == "pressure"


def test_forehead_iso_round_trip(forehead):
    """ISO forehead limits (130 N, 1.3 MPa) with M_h = 4.4 kg: force binds, hit to 1e-6."""
    lim = vs.regions.FOREHEAD.limits()
    m_r = np.array([1.0, 3.0, 10.0, 30.0])
    v = vs.max_safe_speed(forehead, m_r, 4.4, lim.force, lim.pressure)
    r = vs.peak(forehead, m_r, 4.4, v)
    np.testing.assert_allclose(r.force, 130.0, rtol=1e-6)
    assert np.all(r.pressure < 1.3e6)


# ----------------------------------------------------------------------------- mass dependence
@settings(max_examples=40, deadline=None)
@given(m=st.floats(0.1, 100.0), k=st.floats(1.01, 10.0), m_h=human)
def test_v_max_falls_with_robot_mass(forehead, m, k, m_h):
    v1 = vs.max_safe_speed(forehead, m, m_h, 130.0, 1.3e6)
    v2 = vs.max_safe_speed(forehead, m * k, m_h, 130.0, 1.3e6)
    assert v2 < v1
    mu1, mu2 = (1.0 / (1.0 / x + 1.0 / m_h) for x in (m, m * k))
    # v scales as sqrt(1/mu)
    assert v2 / v1 == pytest.approx(math.sqrt(mu1 / mu2), rel=1e-12)


def test_v_max_clamped_below_free(forehead):
    free = vs.max_safe_speed(forehead, 5.0, 4.4, 130.0, 1.3e6)
    clamped = vs.max_safe_speed(forehead, 5.0, math.inf, 130.0, 1.3e6)
    assert clamped < free
    assert clamped / free == pytest.approx(math.sqrt(5.0 * 4.4 / 9.4 / 5.0), rel=1e-12)


# ----------------------------------------------------------------------------- range
def test_range_binding_winkler(winkler):
    # the Winkler layer carries at most lambda*E = 157 kPa and F(h) ~ 70 N at full compression
    assert f_winkler(H_W) < 100.0
    b = vs.energy_budget(winkler, 100.0, 1e6)
    assert b.binding == "range"
    assert b.energy == pytest.approx(winkler.table.max_energy, rel=1e-12)
    assert b.energy == pytest.approx(w_winkler(H_W), rel=1e-9)
    assert b.penetration == pytest.approx(H_W, rel=1e-12)
    v = vs.max_safe_speed(winkler, 2.0, math.inf, 100.0, 1e6)
    assert v == pytest.approx(math.sqrt(2.0 * w_winkler(H_W) / 2.0), rel=1e-9)
    r = vs.peak(winkler, 2.0, math.inf, v)
    assert not r.out_of_range and r.force < 100.0 and r.pressure < 1e6


def test_range_binding_forehead(forehead):
    b = vs.energy_budget(forehead, 1e7, 1e12)
    assert b.binding == "range"
    assert b.energy == pytest.approx(forehead.table.max_energy, rel=1e-12)
    assert b.penetration == pytest.approx(0.99 * H_F, rel=1e-12)


# ----------------------------------------------------------------------------- vectorisation
def test_vectorised_over_robot_masses(forehead):
    m_r = np.array([0.5, 1.0, 2.0, 5.0, 10.0, 25.0])
    v = vs.max_safe_speed(forehead, m_r, 4.4, 130.0, 1.3e6)
    assert isinstance(v, np.ndarray) and v.shape == m_r.shape
    loop = [vs.max_safe_speed(forehead, float(m), 4.4, 130.0, 1.3e6) for m in m_r]
    assert all(isinstance(x, float) for x in loop)
    np.testing.assert_array_equal(v, loop)
    assert np.all(np.diff(v) < 0)


def test_vectorised_over_limits(forehead, winkler):
    f_lim = np.array([130.0, 3000.0, 1e7])
    p_lim = np.array([1.3e6, 1e5, 1e12])
    b = vs.energy_budget(forehead, f_lim, p_lim)
    assert list(b.binding) == ["force", "pressure", "range"]
    for i in range(3):
        s = vs.energy_budget(forehead, f_lim[i], p_lim[i])
        assert s.binding == b.binding[i]
        assert s.energy == b.energy[i] and s.penetration == b.penetration[i]
    # broadcasting masses (column) against limits (row)
    v = vs.max_safe_speed(forehead, np.array([[1.0], [4.0]]), 4.4, f_lim, p_lim)
    assert v.shape == (2, 3)
    mu = np.array([[1.0], [4.0]]) * 4.4 / (np.array([[1.0], [4.0]]) + 4.4)
    np.testing.assert_allclose(v, np.sqrt(2.0 * b.energy / mu), rtol=1e-14)


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "force_limit, pressure_limit, match",
    [
        (0.0, 1e6, r"force_limit.*0\.0"),
        (-130.0, 1e6, r"force_limit.*-130\.0"),
        (math.nan, 1e6, r"force_limit.*nan"),
        (130.0, 0.0, r"pressure_limit.*0\.0"),
        (130.0, -1.0, r"pressure_limit.*-1\.0"),
        (130.0, math.nan, r"pressure_limit.*nan"),
        ([130.0, -5.0], 1e6, r"force_limit.*-5\.0"),
    ],
)
def test_bad_limits_raise(forehead, force_limit, pressure_limit, match):
    with pytest.raises(ValueError, match=match):
        vs.energy_budget(forehead, force_limit, pressure_limit)
    with pytest.raises(ValueError, match=match):
        vs.max_safe_speed(forehead, 5.0, 4.4, force_limit, pressure_limit)


@pytest.mark.parametrize(
    "m_r, m_h, match",
    [(0.0, 4.4, r"robot_mass"), (math.nan, 4.4, r"robot_mass.*nan"), (-1.0, 4.4, r"robot_mass.*-1\.0"),
     (5.0, -4.4, r"human_mass.*-4\.4"), (5.0, math.nan, r"human_mass.*nan")],
)
def test_bad_masses_raise(forehead, m_r, m_h, match):
    with pytest.raises(ValueError, match=match):
        vs.max_safe_speed(forehead, m_r, m_h, 130.0, 1.3e6)
