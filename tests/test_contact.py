"""Tests for vsensor.contact: the one-layer line-element contact model (paper Eq. 1-6).

Expected values are closed forms (Winkler foundation under a linear law) or independent 1D integrals
written here with scipy (radial integrals for axisymmetric contacts, profile integrals for plane
contacts, closed-form inner integrals for cylinder-on-sphere), never vsensor internals.
"""

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, optimize

import vsensor as vs

LAM = math.pi / 2  # default shape factor (paper, cylinder)
SETTINGS = settings(max_examples=30, deadline=None)

# paper geometries: silicone validation (cylinder R = 10 mm, width w = 40 mm, rubber h = 4 mm) and
# the forehead case (link R_r = 37.5 mm, forehead R_h = 91.4 mm, skin h = 5.3 mm)
SIL_R, SIL_W, SIL_H = 0.010, 0.040, 0.004
RR, RH, HF = 0.0375, 0.0914, 0.0053


def x_minus_sin(x):
    """x - sin x without cancellation (series below 0.5)."""
    if x > 0.5:
        return x - math.sin(x)
    total, term, k = 0.0, x ** 3 / 6.0, 0
    while abs(term) > 1e-20 * x ** 3:
        total += term
        k += 1
        term *= -x * x / ((2 * k + 2) * (2 * k + 3))
    return total


def seg_area(R, d):
    """Circular segment area R^2 acos((R-d)/R) - (R-d) sqrt(2Rd-d^2), evaluated stably.

    With theta = acos(1 - d/R) = 2 asin(sqrt(d/2R)) it is R^2 (2 theta - sin 2 theta) / 2.
    """
    theta = 2.0 * math.asin(math.sqrt(d / (2.0 * R)))
    return 0.5 * R * R * x_minus_sin(2.0 * theta)


def seg_area_literal(R, d):
    return R * R * math.acos((R - d) / R) - (R - d) * math.sqrt(2 * R * d - d * d)


def circ_sag(R, r2):
    """R - sqrt(R^2 - r^2) without cancellation."""
    return r2 / (R + math.sqrt(R * R - r2))


def contact(impactor, surface, h, law, **kw):
    return vs.Contact(impactor=impactor, surface=surface, tissue=vs.Tissue(thickness=h, law=law), **kw)


# module-level contacts so that their tables are built once
SIL_LIN = contact(vs.Cylinder(SIL_R, SIL_W), vs.Flat(), SIL_H, vs.Linear(E=1.0e6))
PAPER_NH = contact(vs.Cylinder(RR), vs.Sphere(RH), HF, vs.NeoHookean(mu=2.0e5))
PAPER_LIN = contact(vs.Cylinder(RR), vs.Sphere(RH), HF, vs.Linear(E=3.0e5))
SPHERE_OG = contact(vs.Sphere(0.01), vs.Flat(), 0.004, vs.Ogden(mu=1.0e5, alpha=6.0))
CYL_NH = contact(vs.Cylinder(SIL_R, SIL_W), vs.Flat(), SIL_H, vs.NeoHookean(mu=2.0e5))
SMOOTH = [SIL_LIN, PAPER_NH, PAPER_LIN, SPHERE_OG, CYL_NH]
SMOOTH_IDS = ["silicone-linear", "paper-neo", "paper-linear", "sphere-ogden", "cylinder-neo"]


# =========================================================================== 1. Winkler closed form

WINKLER_CASES = [  # R, w, h, E  (R > h: the depth never passes the cylinder's equator)
    (SIL_R, SIL_W, SIL_H, 1.0e6),
    (RR, 0.10, HF, 3.0e5),
    (0.05, 0.02, 0.010, 1.0e5),
    (0.006, 0.01, 0.004, 2.0e6),
]


def test_segment_area_helper_is_the_closed_form():
    for R, d in [(0.01, 0.004), (0.01, 1e-3), (0.0375, 0.0053), (1.0, 1.0), (1.0, 0.3)]:
        assert seg_area(R, d) == pytest.approx(seg_area_literal(R, d), rel=1e-12)
    assert seg_area(1.0, 1.0) == pytest.approx(math.pi / 2, rel=1e-15)  # half disc


@pytest.mark.parametrize("R, w, h, E", WINKLER_CASES)
def test_winkler_cylinder_on_flat_force(R, w, h, E):
    c = contact(vs.Cylinder(R, w), vs.Flat(), h, vs.Linear(E=E))
    eps = np.r_[np.geomspace(1e-4, 1.0, 25), 0.37, 0.999]
    delta = eps * h
    exact = np.array([LAM * E / h * w * seg_area(R, d) for d in delta])
    np.testing.assert_allclose(c.force(delta), exact, rtol=1e-9)
    # the paper's element scheme (n = 30 midpoint elements) is within 1e-3
    np.testing.assert_allclose(c.force(delta, scheme="paper", elements=30), exact, rtol=1e-3)
    # contact width 2 sqrt(2Rd - d^2) over the length w; peak pressure lambda E d / h (Eq. 2)
    np.testing.assert_allclose(c.area(delta), 2 * w * np.sqrt(2 * R * delta - delta ** 2), rtol=1e-12)
    np.testing.assert_allclose(c.pressure(delta), LAM * E * delta / h, rtol=1e-14)


@pytest.mark.parametrize("R, w, h, E", WINKLER_CASES)
def test_winkler_cylinder_on_flat_energy(R, w, h, E):
    c = contact(vs.Cylinder(R, w), vs.Flat(), h, vs.Linear(E=E))
    for eps in (1e-4, 0.01, 0.2, 0.6, 1.0):
        d = eps * h
        w_exact = LAM * E / h * w * integrate.quad(lambda t: seg_area(R, t), 0.0, d, epsabs=0, epsrel=1e-13)[0]
        assert c.energy(d) == pytest.approx(w_exact, rel=1e-8)


@SETTINGS
@given(eps=st.floats(1e-4, 1.0), E=st.floats(1e3, 1e7), lam=st.floats(0.5, 3.0))
def test_winkler_silicone_property(eps, E, lam):
    c = contact(vs.Cylinder(SIL_R, SIL_W), vs.Flat(), SIL_H, vs.Linear(E=E), shape_factor=lam)
    d = eps * SIL_H
    assert c.force(d) == pytest.approx(lam * E / SIL_H * SIL_W * seg_area(SIL_R, d), rel=1e-9)
    assert c.pressure(d) == pytest.approx(lam * E * eps, rel=1e-14)


def test_cylinder_deeper_than_its_radius():
    """R = 2 mm < h = 4 mm: past the equator the whole width 2R is in contact.

    Line elements under |x| <= R are compressed by d - (R - sqrt(R^2 - x^2)), so
    F = lambda E/h w (pi R^2 / 2 + 2 R (d - R)) and A = 2 R w. The module documents gauss to be within
    1e-6 of the converged quadrature over the whole strain range.
    """
    R, w, h, E = 0.002, 0.01, 0.004, 1.0e6
    c = contact(vs.Cylinder(R, w), vs.Flat(), h, vs.Linear(E=E))
    delta = np.array([0.5, 0.7, 0.9, 1.0]) * h  # d >= R
    exact = LAM * E / h * w * (math.pi * R * R / 2 + 2 * R * (delta - R))
    np.testing.assert_allclose(c.area(delta), 2 * R * w, rtol=1e-12)
    np.testing.assert_allclose(c.force(delta), exact, rtol=1e-6)


# =========================================================================== 2. sphere on flat


@pytest.mark.parametrize("R, h, E", [(0.01, 0.004, 1.0e6), (0.05, 0.01, 1.0e5), (RR, HF, 3.0e5)])
def test_sphere_on_flat_linear_is_cap_volume(R, h, E):
    c = contact(vs.Sphere(R), vs.Flat(), h, vs.Linear(E=E))
    delta = np.r_[np.geomspace(1e-4, 1.0, 12), 0.5] * h
    force = LAM * E / h * np.pi * delta ** 2 * (R - delta / 3)  # spherical cap volume
    energy = LAM * E / h * np.pi * (R * delta ** 3 / 3 - delta ** 4 / 12)
    np.testing.assert_allclose(c.force(delta), force, rtol=1e-7)
    np.testing.assert_allclose(c.energy(delta), energy, rtol=1e-8)
    np.testing.assert_allclose(c.pressure(delta), LAM * E * delta / h, rtol=1e-14)


def test_sphere_on_flat_area_is_disc():
    """Projected contact area of a sphere on a flat: pi (2 R d - d^2) (documented gauss accuracy 1e-6)."""
    R, h = 0.01, 0.004
    c = contact(vs.Sphere(R), vs.Flat(), h, vs.Linear(E=1e6))
    delta = np.array([1e-3, 0.1, 0.5, 0.9]) * h
    np.testing.assert_allclose(c.area(delta), np.pi * (2 * R * delta - delta ** 2), rtol=1e-6)


# =========================================================================== 3. paraboloid limit


def test_cylinder_on_sphere_small_depth_paraboloid_limit():
    E = 3.0e5
    rx = 1.0 / (1.0 / RR + 1.0 / RH)
    ry = RH
    d1, d2 = 1e-6, 1e-5  # d / R_x ~ 4e-5, 4e-4
    errs = []
    for d in (d1, d2):
        limit = LAM * E / HF * math.pi * d * d * math.sqrt(rx * ry)
        errs.append(abs(PAPER_LIN.force(d) / limit - 1))
    assert errs[0] < 1e-5
    assert errs[1] < 1e-4
    # O(d/R): ten times deeper, about ten times the error
    assert 5 < errs[1] / errs[0] < 20


def paper_case_linear_force(d, E, w=math.inf):
    """Independent cylinder (R_r, length w) on sphere (R_h) force for a linear law.

    At each x the y-extent follows from R_h - sqrt(R_h^2 - x^2 - y^2) = t(x) = d - sag_r(x), and the
    inner integral of t - sag_h over y is closed form.
    """
    def inner(x):
        t = d - circ_sag(RR, x * x)
        a2 = RH * RH - x * x
        y2 = 2 * RH * t - t * t - x * x
        if y2 <= 0:
            return 0.0
        Y = min(math.sqrt(y2), w / 2)
        return (t - RH) * Y + 0.5 * (Y * math.sqrt(a2 - Y * Y) + a2 * math.asin(Y / math.sqrt(a2)))

    X = optimize.brentq(lambda x: circ_sag(RR, x * x) + circ_sag(RH, x * x) - d, 0, RR, xtol=1e-16, rtol=1e-15)
    pts = None
    if w / 2 < math.sqrt(2 * RH * d - d * d):  # the finite length clips the contact: kink in Y(x)
        pts = [optimize.brentq(lambda x: 2 * RH * (d - circ_sag(RR, x * x)) - (d - circ_sag(RR, x * x)) ** 2
                               - x * x - w * w / 4, 0, X, xtol=1e-16, rtol=1e-15)]
    return LAM * E / HF * 4 * integrate.quad(inner, 0, X, points=pts, epsabs=0, epsrel=1e-12, limit=200)[0]


@pytest.mark.parametrize("w", [math.inf, 0.02])
def test_cylinder_on_sphere_linear_against_independent_integral(w):
    E = 3.0e5
    c = PAPER_LIN if math.isinf(w) else contact(vs.Cylinder(RR, w), vs.Sphere(RH), HF, vs.Linear(E=E))
    for eps in (1e-3, 0.05, 0.2, 0.5, 0.9, 1.0):
        d = eps * HF
        ref = paper_case_linear_force(d, E, w)
        assert c.force(d) == pytest.approx(ref, rel=1e-7)
        assert c.force(d, scheme="paper") == pytest.approx(ref, rel=1e-3)


# =========================================================================== 4. crossed cylinders, sphere-sphere


def crossed_linear_force(R1, R2, d, E, h):
    """Crossed cylinders (axes perpendicular): gap = sag_1(x) + sag_2(y); inner y-integral closed form."""
    def inner(x):
        t = d - circ_sag(R1, x * x)
        Y = math.sqrt(max(2 * R2 * t - t * t, 0.0))
        # int_0^Y (t - R2 + sqrt(R2^2 - y^2)) dy
        return (t - R2) * Y + 0.5 * (Y * math.sqrt(R2 * R2 - Y * Y) + R2 * R2 * math.asin(Y / R2))

    X = math.sqrt(2 * R1 * d - d * d)
    return LAM * E / h * 4 * integrate.quad(inner, 0, X, epsabs=0, epsrel=1e-12, limit=200)[0]


def test_crossed_equal_cylinders_like_sphere_on_flat():
    R, h, E = 0.02, 0.005, 3.0e5
    crossed = contact(vs.Cylinder(R), vs.Cylinder(R), h, vs.Linear(E=E), crossed=True)
    sphere = contact(vs.Sphere(R), vs.Flat(), h, vs.Linear(E=E))
    errs = [abs(crossed.force(d) / sphere.force(d) - 1) for d in (1e-6, 1e-5)]
    assert errs[0] < 1e-5
    assert 5 < errs[1] / errs[0] < 20
    # both tend to the paraboloid law lambda E/h pi d^2 R
    d = 1e-6
    assert crossed.force(d) == pytest.approx(LAM * E / h * math.pi * d * d * R, rel=1e-4)
    # the parallel (not crossed) pair is a different, 1D contact: it needs a finite length, and differs
    with pytest.raises(ValueError, match="unbounded"):
        contact(vs.Cylinder(R), vs.Cylinder(R), h, vs.Linear(E=E))


@pytest.mark.parametrize("R1, R2", [(0.02, 0.02), (0.0375, 0.05), (0.01, 0.04)])
def test_crossed_cylinders_against_independent_integral(R1, R2):
    h, E = 0.005, 3.0e5
    c = contact(vs.Cylinder(R1), vs.Cylinder(R2), h, vs.Linear(E=E), crossed=True)
    for eps in (1e-3, 0.1, 0.5, 1.0):
        d = eps * h
        assert c.force(d) == pytest.approx(crossed_linear_force(R1, R2, d, E, h), rel=1e-7)


def radial_integral(fun, gap, d, rmax):
    """2 pi int_0^rc fun(d - gap(r)) r dr over the disc where gap < d."""
    rc = rmax if gap(rmax) <= d else optimize.brentq(lambda r: gap(r) - d, 0, rmax, xtol=1e-16, rtol=1e-15)
    return 2 * math.pi * integrate.quad(lambda r: fun(max(d - gap(r), 0.0)) * r, 0, rc,
                                        epsabs=0, epsrel=1e-10, limit=200)[0]


@pytest.mark.parametrize("R1, R2, h", [(0.02, 0.05, 0.005), (0.01, 0.08, 0.006), (0.01, math.inf, 0.004)])
def test_sphere_on_sphere_neo_hookean_radial_integral(R1, R2, h):
    mu = 1.0e5
    surface = vs.Flat() if math.isinf(R2) else vs.Sphere(R2)
    c = contact(vs.Sphere(R1), surface, h, vs.NeoHookean(mu=mu))

    def gap(r):
        return circ_sag(R1, r * r) + (0.0 if math.isinf(R2) else circ_sag(R2, r * r))

    def P(di):
        s = 1 - di / h
        return mu * (s ** -2 - s)

    def Q(di):
        s = 1 - di / h
        return mu * (1 / s + s * s / 2 - 1.5)

    for eps in (1e-3, 0.1, 0.5, 0.8, 0.97, 0.99):
        d = eps * h
        F = LAM * radial_integral(P, gap, d, min(R1, R2))
        W = LAM * h * radial_integral(Q, gap, d, min(R1, R2))
        assert c.force(d) == pytest.approx(F, rel=1e-6)
        assert c.energy(d) == pytest.approx(W, rel=1e-6)
        assert c.pressure(d) == pytest.approx(LAM * P(d), rel=1e-12)


# =========================================================================== 5. rounded edge


def edge_profile(r, angle):
    phi = (math.pi - angle) / 2
    xt, zt = r * math.sin(phi), r * (1 - math.cos(phi))

    def sag(x):
        return circ_sag(r, x * x) if x <= xt else zt + (x - xt) * math.tan(phi)

    def reach(d):
        return math.sqrt(2 * r * d - d * d) if d <= zt else xt + (d - zt) / math.tan(phi)

    return sag, reach, xt, zt


@pytest.mark.parametrize("angle_deg", [30.0, 90.0, 150.0])
def test_rounded_edge_equals_cylinder_within_fillet(angle_deg):
    r, w, h = 0.003, 0.03, 0.006
    angle = math.radians(angle_deg)
    _, _, _, zt = edge_profile(r, angle)
    for law in (vs.Linear(E=3e5), vs.NeoHookean(mu=1e5)):
        edge = contact(vs.RoundedEdge(r, angle, w), vs.Flat(), h, law)
        cyl = contact(vs.Cylinder(r, w), vs.Flat(), h, law)
        delta = np.array([1e-3, 0.3, 0.7, 0.999]) * min(zt, 0.99 * h)
        np.testing.assert_allclose(edge.force(delta), cyl.force(delta), rtol=1e-12)
        np.testing.assert_allclose(edge.energy(delta), cyl.energy(delta), rtol=1e-12)
        np.testing.assert_allclose(edge.area(delta), cyl.area(delta), rtol=1e-12)


@pytest.mark.parametrize("angle_deg", [30.0, 90.0, 150.0])
def test_rounded_edge_beyond_fillet_against_profile_integral(angle_deg):
    r, w, h = 0.003, 0.03, 0.006
    angle = math.radians(angle_deg)
    sag, reach, xt, zt = edge_profile(r, angle)
    for law in (vs.Linear(E=3e5), vs.NeoHookean(mu=1e5)):
        edge = contact(vs.RoundedEdge(r, angle, w), vs.Flat(), h, law)
        for eps in (1.3 * zt / h, 0.3, 0.6, 0.9, 0.98):
            d = eps * h
            if d <= zt * 1.01:
                continue
            X = reach(d)
            F = LAM * w * 2 * integrate.quad(lambda x: float(law.pressure((d - sag(x)) / h)), 0, X,
                                             points=[xt], epsabs=0, epsrel=1e-12, limit=200)[0]
            W = LAM * h * w * 2 * integrate.quad(lambda x: float(law.energy_density((d - sag(x)) / h)), 0, X,
                                                 points=[xt], epsabs=0, epsrel=1e-12, limit=200)[0]
            assert edge.force(d) == pytest.approx(F, rel=1e-9)
            assert edge.energy(d) == pytest.approx(W, rel=1e-9)
            assert edge.area(d) == pytest.approx(2 * w * X, rel=1e-12)


def test_rounded_edge_sag_profile():
    r, angle = 0.003, math.radians(60)
    e = vs.RoundedEdge(r, angle)
    sag, _, xt, zt = edge_profile(r, angle)
    x = np.array([0.0, 0.3 * xt, xt, 1.5 * xt, 4 * xt])
    np.testing.assert_allclose(e.sag(x, 0.0), [sag(v) for v in x], rtol=1e-14, atol=1e-18)
    np.testing.assert_allclose(e.sag(-x, 0.0), e.sag(x, 0.0), rtol=0)
    assert np.all(np.isinf(vs.RoundedEdge(r, angle, length=0.01).sag(0.0, [0.0051, -0.02])))


# =========================================================================== 6. nonlinear law, schemes


@pytest.mark.parametrize("eps", [1e-3, 0.2, 0.5, 0.8, 0.95, 0.99])
def test_neo_hookean_cylinder_on_flat_against_eq1(eps):
    mu, h, R, w = 2.0e5, SIL_H, SIL_R, SIL_W
    d = eps * h
    X = math.sqrt(2 * R * d - d * d)

    def P(x):
        s = 1 - (d - circ_sag(R, x * x)) / h
        return mu * (s ** -2 - s)

    def Q(x):
        s = 1 - (d - circ_sag(R, x * x)) / h
        return mu * (1 / s + s * s / 2 - 1.5)

    F = LAM * w * 2 * integrate.quad(P, 0, X, epsabs=0, epsrel=1e-12, limit=200)[0]
    W = LAM * h * w * 2 * integrate.quad(Q, 0, X, epsabs=0, epsrel=1e-12, limit=200)[0]
    assert CYL_NH.force(d) == pytest.approx(F, rel=1e-9)
    assert CYL_NH.energy(d) == pytest.approx(W, rel=1e-9)
    assert CYL_NH.pressure(d) == pytest.approx(LAM * mu * ((1 - eps) ** -2 - (1 - eps)), rel=1e-12)


def test_paper_case_gauss_vs_reference_and_paper_scheme():
    for eps in (1e-3, 0.3, 0.7, 0.9, 0.98):
        d = eps * HF
        gauss = PAPER_NH.force(d)
        ref = PAPER_NH.force(d, scheme="reference")
        assert gauss == pytest.approx(ref, rel=1e-6)
        e30 = abs(PAPER_NH.force(d, scheme="paper", elements=30) / gauss - 1)
        e60 = abs(PAPER_NH.force(d, scheme="paper", elements=60) / gauss - 1)
        assert e30 < 1e-3
        assert e60 < e30 / 2  # midpoint rule: error ~ 1/n^2


def test_zero_penetration_and_peak_pressure():
    d = 0.5 * HF
    assert PAPER_NH.pressure(d) == pytest.approx(LAM * 2.0e5 * (4 - 0.5), rel=1e-12)  # Eq. 2, s = 0.5
    half = contact(vs.Cylinder(RR), vs.Sphere(RH), HF, vs.NeoHookean(mu=2.0e5), shape_factor=LAM / 2)
    assert half.force(d) == pytest.approx(PAPER_NH.force(d) / 2, rel=1e-13)  # lambda scales F, W, P_c
    assert half.energy(d) == pytest.approx(PAPER_NH.energy(d) / 2, rel=1e-13)
    assert half.area(d) == pytest.approx(PAPER_NH.area(d), rel=1e-13)
    for fn in (PAPER_NH.force, PAPER_NH.energy, PAPER_NH.area, PAPER_NH.pressure):
        assert fn(0.0) == 0.0


def test_tabulated_law_cylinder_on_flat_against_eq1():
    """A tabulated (PCHIP) law: the gauss scheme must keep its documented 1e-6 accuracy."""
    law = vs.Tabulated([0.1, 0.3, 0.5, 0.7, 0.8], [1.0e4, 5.0e4, 2.0e5, 8.0e5, 2.0e6])
    c = contact(vs.Cylinder(SIL_R, SIL_W), vs.Flat(), SIL_H, law)
    for eps in (0.2, 0.4, 0.6, 0.75, 0.8):
        d = eps * SIL_H
        X = math.sqrt(2 * SIL_R * d - d * d)
        # x where the element strain passes a data point (the interpolant's curvature jumps there)
        knots = [math.sqrt(max(0.0, 2 * SIL_R * (d - k * SIL_H) - (d - k * SIL_H) ** 2))
                 for k in (0.1, 0.3, 0.5, 0.7) if k * SIL_H < d]
        F = LAM * SIL_W * 2 * integrate.quad(lambda x: float(law.pressure((d - circ_sag(SIL_R, x * x)) / SIL_H)),
                                             0, X, points=knots or None, epsabs=0, epsrel=1e-12, limit=200)[0]
        assert c.force(d) == pytest.approx(F, rel=1e-6), eps


# =========================================================================== 7. invariants


# The invariants below are checked at 30 fixed points over the whole range, in one vectorised call per
# quantity, and at 10 hypothesis examples (one point each): the contact's scalar calls dominate their cost.
INVARIANT_SETTINGS = settings(max_examples=10, deadline=None)
GRID_U = np.r_[1e-3, np.linspace(0.02, 0.96, 28), 0.98]  # within each test's strategy range


def _check_energy_derivative(c, u):
    top = c.max_penetration
    d = np.asarray(u, float) * top
    step = 1e-3 * np.minimum(d, top - d)
    dW = (np.asarray(c.energy(d + step)) - np.asarray(c.energy(d - step))) / (2 * step)
    np.testing.assert_allclose(dW, c.force(d), rtol=1e-5)


@pytest.mark.parametrize("c", SMOOTH, ids=SMOOTH_IDS)
@INVARIANT_SETTINGS
@given(u=st.floats(1e-3, 0.98))
def test_energy_derivative_is_force(c, u):
    _check_energy_derivative(c, [u])


@pytest.mark.parametrize("c", SMOOTH, ids=SMOOTH_IDS)
def test_energy_derivative_is_force_on_a_grid(c):
    _check_energy_derivative(c, GRID_U)


@pytest.mark.parametrize("c", SMOOTH, ids=SMOOTH_IDS)
def test_energy_is_integral_of_force(c):
    """W(d) = int_0^d F: 64-point Gauss-Legendre in s with t = d s^2 (smooth at t = 0, where F grows like a
    power of t) in one vectorised force call; on these contacts it agrees with an adaptive quad (epsrel 1e-9,
    up to 231 scalar force calls) to 1e-12."""
    d = 0.7 * c.max_penetration
    x, w = np.polynomial.legendre.leggauss(64)
    s = 0.5 * (x + 1.0)
    W = float(np.sum(0.5 * w * np.asarray(c.force(d * s * s)) * 2.0 * d * s))
    assert c.energy(d) == pytest.approx(W, rel=1e-7)


def _check_increase(c, u, v):
    """Pairs d1 = u top < d2 = d1 + v (top - d1): F, W, A and P_c increase, and W(d2) <= d2 F(d2)."""
    top = c.max_penetration
    d1 = np.asarray(u, float) * top
    d2 = d1 + np.asarray(v, float) * (top - d1)
    assert np.all(d2 > d1 * (1 + 1e-5))
    d = np.r_[d1, d2]
    n = d1.size
    F, W, A, P = (np.asarray(f(d)) for f in (c.force, c.energy, c.area, c.pressure))
    for name, x in (("force", F), ("energy", W), ("area", A)):
        assert np.all((0 < x[:n]) & (x[:n] < x[n:])), name
    # W(d) <= d F(d) (F increasing) and P_c increasing
    assert np.all(W[n:] <= d2 * F[n:])
    assert np.all(P[:n] < P[n:])


@pytest.mark.parametrize("c", SMOOTH, ids=SMOOTH_IDS)
@INVARIANT_SETTINGS
@given(u=st.floats(1e-4, 0.99), v=st.floats(1e-3, 1.0))
def test_force_energy_area_increase(c, u, v):
    _check_increase(c, [u], [v])


@pytest.mark.parametrize("c", SMOOTH, ids=SMOOTH_IDS)
def test_force_energy_area_increase_on_a_grid(c):
    u, v = np.meshgrid([1e-4, 0.01, 0.2, 0.5, 0.8, 0.99], [1e-3, 0.05, 0.3, 0.7, 1.0])
    _check_increase(c, u.ravel(), v.ravel())


def test_scalar_and_array_inputs_agree():
    d = np.array([[1e-4, 1e-3], [2e-3, 4e-3]])
    F = PAPER_NH.force(d)
    assert F.shape == (2, 2)
    assert isinstance(PAPER_NH.force(1e-3), float)
    np.testing.assert_allclose(F.ravel(), [PAPER_NH.force(x) for x in d.ravel()], rtol=1e-13)


def _check_table(c, u):
    tab = c.table
    d = np.asarray(u, float) * c.max_penetration
    F, W = np.asarray(c.force(d)), np.asarray(c.energy(d))
    np.testing.assert_allclose(tab.force_at(d), F, rtol=1e-5)
    np.testing.assert_allclose(tab.energy_at(d), W, rtol=1e-5)
    np.testing.assert_allclose(tab.penetration_at(W), d, rtol=1e-6)
    np.testing.assert_allclose(tab.penetration_at_force(F), d, rtol=1e-5)


@pytest.mark.parametrize("c", SMOOTH, ids=SMOOTH_IDS)
@INVARIANT_SETTINGS
@given(u=st.floats(1e-5, 1.0))
def test_table_matches_direct_quadrature(c, u):
    _check_table(c, [u])


@pytest.mark.parametrize("c", SMOOTH, ids=SMOOTH_IDS)
def test_table_matches_direct_quadrature_on_a_grid(c):
    _check_table(c, np.r_[1e-5, 1e-4, GRID_U, 1.0])


@pytest.mark.parametrize("c", SMOOTH, ids=SMOOTH_IDS)
def test_table_ends_and_limits(c):
    tab = c.table
    assert tab.max_penetration == pytest.approx(c.max_penetration, rel=1e-14)
    assert tab.max_energy == pytest.approx(c.energy(c.max_penetration), rel=1e-12)
    assert float(tab.penetration_at(tab.max_energy)) == pytest.approx(c.max_penetration, rel=1e-9)
    assert np.isinf(tab.penetration_at(1.01 * tab.max_energy))
    assert float(tab.force_at(0.0)) == 0.0 and float(tab.penetration_at(0.0)) == 0.0
    # below the table grid the power-law tail still holds to 1e-4
    d = 1e-9 * c.thickness
    assert float(tab.force_at(d)) == pytest.approx(c.force(d), rel=1e-4)


def test_table_tabulated_law_paper_case():
    """Tabulated law on the paper geometry: table look-ups within 1e-5 of direct quadrature on a dense grid."""
    law = vs.Tabulated([0.1, 0.3, 0.5, 0.7, 0.8], [1.0e4, 5.0e4, 2.0e5, 8.0e5, 2.0e6])
    c = contact(vs.Cylinder(RR), vs.Sphere(RH), HF, law)
    delta = np.linspace(1e-3, 0.8, 400) * HF
    F = c.force(delta)
    W = c.energy(delta)
    rel_f = np.abs(c.table.force_at(delta) / F - 1)
    rel_w = np.abs(c.table.energy_at(delta) / W - 1)
    worst = float(delta[np.argmax(rel_f)] / HF)
    assert rel_f.max() < 1e-5, f"force_at off by {rel_f.max():.2e} at strain {worst:.4f}"
    assert rel_w.max() < 1e-5


# =========================================================================== 8. bad input


def test_bad_penetration():
    c = PAPER_NH
    for fn in (c.force, c.energy, c.area, c.pressure):
        with pytest.raises(ValueError, match=r"-0\.001"):
            fn(-1e-3)
        with pytest.raises(ValueError, match="nan"):
            fn(float("nan"))
        with pytest.raises(ValueError, match=r"penetration.*inf"):
            fn(float("inf"))
        with pytest.raises(ValueError, match=r"-0\.0002"):
            fn(np.array([1e-3, -2e-4]))


@pytest.mark.parametrize("c, d, bone", [
    (PAPER_NH, 0.0053, True),     # strain 1 > max_strain 0.99
    (PAPER_NH, 0.006, True),
    (SIL_LIN, 0.0044, True),      # linear law: max_strain 1
])
def test_penetration_beyond_range(c, d, bone):
    for fn in (c.force, c.energy, c.area, c.pressure):
        with pytest.raises(ValueError, match=re.escape(repr(d))) as info:
            fn(d)
        assert "bone contact" in str(info.value)
    # the top of the range is valid
    assert np.isfinite(c.force(c.max_penetration))


def test_penetration_beyond_short_law_range():
    c = contact(vs.Sphere(0.01), vs.Flat(), 0.004, vs.Linear(E=1e6, max_strain=0.5))
    assert c.max_penetration == pytest.approx(0.002)
    with pytest.raises(ValueError, match=r"0\.0025"):
        c.force(0.0025)


@pytest.mark.parametrize("make, match", [
    (lambda: contact(vs.Cylinder(0.01), vs.Flat(), 0.004, vs.Linear(E=1e6)), "unbounded"),
    (lambda: contact(vs.RoundedEdge(0.01, 1.0), vs.Flat(), 0.004, vs.Linear(E=1e6)), "unbounded"),
    (lambda: vs.Sphere(0.0), r"radius.*0\.0"),
    (lambda: vs.Sphere(-0.01), r"radius.*-0\.01"),
    (lambda: vs.Sphere(float("nan")), r"radius.*nan"),
    (lambda: vs.Cylinder(0.0), r"radius.*0\.0"),
    (lambda: vs.Cylinder(-0.02, 0.04), r"radius.*-0\.02"),
    (lambda: vs.Cylinder(float("nan")), r"radius.*nan"),
    (lambda: vs.Cylinder(0.01, 0.0), r"length.*0\.0"),
    (lambda: vs.RoundedEdge(0.0, 1.0), r"radius.*0\.0"),
    (lambda: vs.RoundedEdge(-1e-3, 1.0), r"radius.*-0\.001"),
    (lambda: vs.RoundedEdge(float("nan"), 1.0), r"radius.*nan"),
    (lambda: vs.RoundedEdge(0.01, 0.0), r"angle.*0\.0"),
    (lambda: vs.RoundedEdge(0.01, math.pi), r"angle.*3\.14159"),
    (lambda: vs.RoundedEdge(0.01, -0.5), r"angle.*-0\.5"),
    (lambda: vs.RoundedEdge(0.01, 4.0), r"angle.*4\.0"),
    (lambda: vs.RoundedEdge(0.01, float("nan")), r"angle.*nan"),
    (lambda: vs.Tissue(0.0, vs.Linear(E=1e6)), r"thickness.*0\.0"),
    (lambda: vs.Tissue(-0.004, vs.Linear(E=1e6)), r"thickness.*-0\.004"),
    (lambda: vs.Tissue(float("nan"), vs.Linear(E=1e6)), r"thickness.*nan"),
    (lambda: contact(vs.Sphere(0.01), vs.Flat(), 0.004, vs.Linear(E=1e6), shape_factor=0.0), r"shape_factor.*0\.0"),
    (lambda: contact(vs.Sphere(0.01), vs.Flat(), 0.004, vs.Linear(E=1e6), shape_factor=-1.2), r"shape_factor.*-1\.2"),
    (lambda: contact(vs.Sphere(0.01), vs.Flat(), 0.004, vs.Linear(E=1e6), shape_factor=float("nan")),
     r"shape_factor.*nan"),
    (lambda: contact(vs.Flat(), vs.Sphere(0.05), 0.004, vs.Linear(E=1e6)), "flat"),
    (lambda: vs.Contact(vs.Sphere(0.01), vs.Flat(), tissue=0.004), r"tissue.*0\.004"),
])
def test_bad_construction(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_unknown_scheme_and_bad_elements():
    for fn in (PAPER_NH.force, PAPER_NH.energy, PAPER_NH.area):
        with pytest.raises(ValueError, match="simpson"):
            fn(1e-3, scheme="simpson")
    with pytest.raises(ValueError, match=r"elements.*0"):
        PAPER_NH.force(1e-3, scheme="paper", elements=0)


def test_gap_is_sum_of_sags():
    x = np.array([0.0, 0.005, 0.01, 0.02])
    y = np.array([0.0, 0.01, -0.02, 0.03])
    expected = [circ_sag(RR, a * a) + circ_sag(RH, a * a + b * b) for a, b in zip(x, y)]
    np.testing.assert_allclose(PAPER_NH.gap(x, y), expected, rtol=1e-14, atol=1e-20)
    crossed = contact(vs.Cylinder(0.02), vs.Cylinder(0.03), 0.005, vs.Linear(E=1e5), crossed=True)
    np.testing.assert_allclose(crossed.gap(x, y), [circ_sag(0.02, a * a) + circ_sag(0.03, b * b)
                                                   for a, b in zip(x, y)], rtol=1e-14, atol=1e-20)
