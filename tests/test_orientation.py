"""A cylindrical body region (the upper arm) bounds both orientations of a link cylinder: across the arm
(crossed) and lying along it (parallel, a line contact over min(link segment length, arm length)).

The line contact is checked against an integration written here, independently of vsensor.contact: for two
parallel cylinders the gap is uniform along the line, g(x) = R1 - sqrt(R1^2 - x^2) + R2 - sqrt(R2^2 - x^2),
so F(delta) = lambda L int P((delta - g(x))/h) dx over g(x) < delta, and W(delta) = int_0^delta F. The tissue
law's pressure function is used as a black box. The planner checks use an independent worst-direction scan
(pinocchio directly, as in tests/test_planner.py).
"""

import functools
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

import planner
import robots
import vsensor as vs
from test_planner import site_quantities, worst_direction_scan
from vsensor import regions

LAM = math.pi / 2  # shape factor of the paper (cylinder)
R_LINK = 0.0375  # [m] the UR5 link cylinder of the paper
UA = regions.UPPER_ARM
R_ARM, L_ARM, H = 0.05, 0.400, 0.015  # the preset's arm radius, length and tissue thickness [m], typed here
FOREARM, UPPER_ARM_LINK, WRIST_2 = 0.39225, 0.425, 0.09465  # [m] UR5 straight segment lengths (DH a3, a2, d5)
Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
Q1 = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])


# ----------------------------------------------------------------------------- independent line contact
def gap(x, r1=R_LINK, r2=R_ARM):
    return r1 - math.sqrt(r1 * r1 - x * x) + r2 - math.sqrt(r2 * r2 - x * x)


def half_width(d, r1=R_LINK, r2=R_ARM):
    """|x| where the gap reaches ``d`` (the edge of the contact strip)."""
    return brentq(lambda x: gap(x, r1, r2) - d, 0.0, min(r1, r2) * (1 - 1e-12), xtol=1e-16, rtol=1e-15)


def line_force(d, length, law=UA.tissue.law, h=H):
    """F(d) = lambda L int_{-a}^{a} P((d - g(x))/h) dx [N], P the law's pressure [Pa]."""
    if d <= 0:
        return 0.0
    a = half_width(d)
    f = lambda x: float(law.pressure(max(d - gap(x), 0.0) / h))
    return LAM * length * 2.0 * quad(f, 0.0, a, epsabs=0.0, epsrel=1e-10, limit=200)[0]


@functools.lru_cache(maxsize=None)  # pure, and asked for the same (d, length) by several tests
def line_energy(d, length):
    """W(d) = int_0^d F [J]."""
    return quad(lambda s: line_force(s, length), 0.0, d, epsabs=0.0, epsrel=1e-10, limit=200)[0]


@functools.lru_cache(maxsize=None)
def line_budget(length, force_limit, pressure_limit, law=UA.tissue.law, h=H):
    """E* = W(min(delta_F, delta_P)) [J] of the line contact, and which limit binds."""
    top = 0.99 * h
    d_f = brentq(lambda d: line_force(d, length) - force_limit, 1e-9, top, xtol=1e-16, rtol=1e-14)
    d_p = brentq(lambda d: LAM * float(law.pressure(d / h)) - pressure_limit, 1e-9, top, xtol=1e-16, rtol=1e-14)
    return line_energy(min(d_f, d_p), length), ("force" if d_f <= d_p else "pressure")


def parallel(link_length=math.inf):
    return UA.contact(vs.Cylinder(R_LINK, link_length), orientation="parallel")


def crossed(link_length=math.inf):
    return UA.contact(vs.Cylinder(R_LINK, link_length), orientation="crossed")


# ----------------------------------------------------------------------------- the preset
def test_upper_arm_preset_bounds_both_orientations():
    assert UA.orientations == ("crossed", "parallel")
    assert UA.surface == vs.Cylinder(R_ARM, L_ARM) and regions.UPPER_ARM_LENGTH == L_ARM
    assert "400 mm" in UA.source and "95th percentile" in UA.source
    pairs = UA.contacts(vs.Cylinder(R_LINK, FOREARM))
    assert [o for o, _ in pairs] == ["crossed", "parallel"]
    assert [c.crossed for _, c in pairs] == [True, False]
    assert all(c.tissue == UA.tissue and c.surface == UA.surface for _, c in pairs)
    # one contact only when named: no silent choice of one orientation
    with pytest.raises(ValueError, match="upper_arm.*orientation"):
        UA.contact(vs.Cylinder(R_LINK))
    with pytest.raises(ValueError, match="'along'"):
        UA.contact(vs.Cylinder(R_LINK), orientation="along")
    # regions without an axis: one contact, no orientation
    assert regions.FOREHEAD.orientations == ()
    assert [o for o, _ in regions.FOREHEAD.contacts(vs.Cylinder(R_LINK))] == [None]


def test_body_region_orientation_checks():
    kw = dict(name="limb", iso_area="forearm", tissue=UA.tissue, human_mass=2.0, source="test")
    with pytest.raises(ValueError, match="finite length"):  # a line along an endless limb is unbounded
        vs.BodyRegion(surface=vs.Cylinder(0.04), **kw)
    assert vs.BodyRegion(surface=vs.Cylinder(0.04), orientations=("crossed",), **kw).orientations == ("crossed",)
    with pytest.raises(ValueError, match="no axis"):
        vs.BodyRegion(surface=vs.Sphere(0.1), orientations=("parallel",), **kw)
    with pytest.raises(ValueError, match="distinct values"):
        vs.BodyRegion(surface=vs.Cylinder(0.04, 0.3), orientations=("crossed", "sideways"), **kw)
    with pytest.raises(ValueError, match="at least one orientation"):
        vs.BodyRegion(surface=vs.Cylinder(0.04, 0.3), orientations=(), **kw)


# ----------------------------------------------------------------------------- line contact, independently
@pytest.mark.parametrize("link_length, line", [(0.10, 0.10), (FOREARM, FOREARM), (UPPER_ARM_LINK, L_ARM)])
def test_parallel_force_and_energy_against_line_integral(link_length, line):
    c = parallel(link_length)
    for strain in (0.05, 0.3, 0.6, 0.85):
        d = strain * H
        assert float(c.force(d)) == pytest.approx(line_force(d, line), rel=1e-6)
        assert float(c.energy(d)) == pytest.approx(line_energy(d, line), rel=1e-6)
        assert float(c.table.energy_at(d)) == pytest.approx(line_energy(d, line), rel=1e-4)


@pytest.mark.parametrize("limit_set", ["quasi-static", "transient"])
@pytest.mark.parametrize("link_length, line", [(0.10, 0.10), (FOREARM, FOREARM), (UPPER_ARM_LINK, L_ARM),
                                               (math.inf, L_ARM)])
def test_parallel_energy_budget_against_line_integral(limit_set, link_length, line):
    lim = UA.limits(limit_set)
    want, binding = line_budget(line, lim.force, lim.pressure)
    b = vs.energy_budget(parallel(link_length), lim.force, lim.pressure)
    assert float(b.energy) == pytest.approx(want, rel=1e-4)
    assert b.binding == binding == "force"


# quad's roundoff notice at the largest strains of the nested line integral (the force is checked against
# the library's to 1e-6 in the tests above, and the ratios here to 0.006)
@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
def test_parallel_budget_values_and_the_line_binds():
    """The figures the regions docstring and the README quote (UR5 link, upper arm)."""
    want = {("quasi-static", FOREARM): (0.375, 0.197), ("quasi-static", UPPER_ARM_LINK): (0.375, 0.195),
            ("transient", FOREARM): (0.753, 0.544), ("transient", UPPER_ARM_LINK): (0.753, 0.539)}
    for (limit_set, length), (e_crossed, e_parallel) in want.items():
        lim = UA.limits(limit_set)
        ec = float(vs.energy_budget(crossed(length), lim.force, lim.pressure).energy)
        ep = float(vs.energy_budget(parallel(length), lim.force, lim.pressure).energy)
        assert (ec, ep) == pytest.approx((e_crossed, e_parallel), abs=6e-4)
        assert ep < ec
    # at the crossed budget a 200-400 mm line takes 1.27-1.55 x the quasi-static force limit
    lim = UA.limits("quasi-static")
    ec = float(vs.energy_budget(crossed(), lim.force, lim.pressure).energy)
    for length, ratio in ((0.2, 1.27), (0.4, 1.55)):
        d = brentq(lambda s: line_energy(s, length) - ec, 1e-6, 0.9 * H, xtol=1e-15)
        assert line_force(d, length) / lim.force == pytest.approx(ratio, abs=0.006)


@pytest.mark.parametrize("limit_set", ["quasi-static", "transient"])
def test_parallel_line_is_the_shorter_of_link_and_arm(limit_set):
    lim = UA.limits(limit_set)
    budget = lambda L: float(vs.energy_budget(parallel(L), lim.force, lim.pressure).energy)
    # a shorter link: a shorter line and a higher budget (over the lengths of real links and arms)
    lengths = [0.1, 0.2, 0.3, FOREARM, L_ARM]
    values = [budget(L) for L in lengths]
    assert all(a > b for a, b in zip(values, values[1:])), values
    # a link longer than the arm: exactly the arm's length; no length at all: the arm's length too
    assert budget(UPPER_ARM_LINK) == budget(0.5) == budget(math.inf) == values[-1]
    assert budget(0.399) > values[-1]


# ----------------------------------------------------------------------------- through the planner
def test_resolve_gives_one_hazard_per_orientation_and_min_binds():
    robot = robots.ur5()
    for contact, limit_set in (("transient", "transient"), ("quasi-static", "quasi-static")):
        spec = planner.SafetySpec(sites=["A", "B", "C"], body_region="upper_arm", contact=contact)
        hazards = planner.resolve(spec, robot)
        assert [(h.site, h.orientation) for h in hazards] == [(s, o) for s in "ABC" for o in ("crossed", "parallel")]
        lim = UA.limits(limit_set)
        for site, length in (("A", FOREARM), ("B", FOREARM), ("C", WRIST_2)):
            assert robot.sites[site].impactor == vs.Cylinder(R_LINK, length)
            by = {h.orientation: h for h in hazards if h.site == site}
            assert by["parallel"].label == "upper_arm (parallel)" and by["crossed"].label == "upper_arm (crossed)"
            e_par, _ = line_budget(length, lim.force, lim.pressure)
            assert by["parallel"].energy_budget == pytest.approx(e_par, rel=1e-4)
            e_cr = float(vs.energy_budget(crossed(length), lim.force, lim.pressure).energy)
            assert by["crossed"].energy_budget == pytest.approx(e_cr, rel=1e-12)
            binding = min(by.values(), key=lambda h: h.energy_budget)
            assert binding.energy_budget == min(e_cr, by["parallel"].energy_budget)
        # on the forearm the line binds in both limit sets
        assert min((h for h in hazards if h.site == "A"), key=lambda h: h.energy_budget).orientation == "parallel"


def test_site_on_the_upper_arm_link_sees_both_hazards_in_a_certificate():
    robot = robots.ur5()
    seg = next(s for s in robot.links if s.frame == "upper_arm_link")
    robot = robots.sample_sites(robot, spacing=1.0, links=[seg])  # one site, mid upper-arm link
    (name,) = [n for n in robot.sites if n.startswith("upper_arm_link@")]
    assert robot.sites[name].impactor == vs.Cylinder(seg.radius, seg.length)
    assert seg.length == pytest.approx(UPPER_ARM_LINK, abs=1e-12)
    spec = planner.SafetySpec(sites=[name], body_region="upper_arm", contact="transient")
    path = robots.cartesian_line(robot, Q0, Q1, n=30).q
    res = planner.retime(robot, path, spec, gridpoints=100)
    entries = res.certificate.hazards
    assert [(e.site, e.body_region, e.orientation) for e in entries] == [
        (name, "upper_arm", "crossed"), (name, "upper_arm", "parallel")]
    lim = UA.limits("transient")
    e_line = float(vs.energy_budget(UA.contact(vs.Cylinder(seg.radius), orientation="parallel"), lim.force,
                                    lim.pressure).energy)  # the line is the arm's 400 mm, not the 425 mm link
    assert entries[1].energy_budget == pytest.approx(e_line, rel=1e-12)
    assert entries[1].energy_budget < entries[0].energy_budget
    assert res.certificate.passed
    models = res.certificate.settings["models"]
    assert set(models) == {f"{name}/upper_arm (crossed)", f"{name}/upper_arm (parallel)"}
    assert models[f"{name}/upper_arm (parallel)"]["orientation"] == "parallel"


@pytest.fixture(scope="module")
def paper_upper_arm():
    """The paper path retimed for the clamped upper arm (quasi-static: there safety binds; with a free arm the
    paper path runs at the joint limits), and the same with the crossed orientation only."""
    robot = robots.ur5()
    path = robots.cartesian_line(robot, Q0, Q1, n=200).q
    spec = planner.SafetySpec(sites=["A", "B", "C"], body_region="upper_arm", contact="quasi-static")
    res = planner.retime(robot, path, spec, gridpoints=300)
    crossed_only = vs.BodyRegion(name="upper_arm_crossed_only", iso_area=UA.iso_area, surface=UA.surface,
                                 tissue=UA.tissue, human_mass=UA.human_mass, source="test: one orientation",
                                 orientations=("crossed",))
    old = planner.retime(robot, path, planner.SafetySpec(sites=["A", "B", "C"], body_region=crossed_only,
                                                         contact="quasi-static"), gridpoints=300)
    return robot, res, old


def test_paper_path_certified_against_the_line_contact(paper_upper_arm):
    robot, res, old = paper_upper_arm
    cert = res.certificate
    assert res.success and cert.passed
    assert {(e.site, e.orientation) for e in cert.hazards} == {(s, o) for s in "ABC" for o in ("crossed", "parallel")}
    worst = max(cert.hazards, key=lambda e: e.ratio)
    assert worst.orientation == "parallel" and 0.95 < worst.ratio <= 1.0
    # bounding the crossed contact only allowed a faster, unsafe motion (2.84 s against 3.79 s here): its
    # trajectory fails the line contact
    assert old.certificate.passed and old.duration < 0.8 * res.duration
    recheck = planner.certify(robot, old.trajectory, res.constraints)
    assert not recheck.passed
    assert all(e.orientation == "parallel" for e in recheck.hazards if not e.passed)


def test_paper_path_independent_energy_check(paper_upper_arm):
    """1/2 mu (u.v)^2 by pinocchio and a brute-force direction scan, at 1 kHz and 20 samples per grid interval,
    against each orientation's E* computed here: no violation, and the line contact is where it is tight."""
    robot, res, _ = paper_upper_arm
    traj = res.trajectory
    t = np.unique(np.r_[np.arange(0.0, traj.duration, 1e-3), traj.duration,
                        (traj.times[:-1, None] + np.diff(traj.times)[:, None] * np.arange(20) / 20).ravel()])
    q, qd = traj(t), traj.velocity(t)
    lim = UA.limits("quasi-static")
    tight = {}
    for site, length in (("A", FOREARM), ("B", FOREARM), ("C", WRIST_2)):
        axis, lam_inv, vel = site_quantities(robot, q, qd, site)
        _, _, energy = worst_direction_scan(axis, lam_inv, vel, math.inf)  # clamped arm
        e_max = float(np.max(energy))
        budgets = {"crossed": float(vs.energy_budget(crossed(length), lim.force, lim.pressure).energy),
                   "parallel": line_budget(length, lim.force, lim.pressure)[0]}
        for o, e_star in budgets.items():
            assert e_max <= e_star * (1 + 1e-4), (site, o, e_max, e_star)
        tight[site] = e_max / min(budgets.values())
    assert max(tight.values()) > 0.95  # the certified motion uses the line contact's budget, not the crossed one's
