"""Body-region presets: surface shape, soft-tissue layer and body-part mass, each with its source.

Only regions whose geometry has a stated source are shipped. Others can be built with
:class:`BodyRegion` and :func:`calibrate_to_iso` from your own geometry.

Forehead (the paper's case, Sensors 2019, 19, 4328, Sec. 4.2)
    * surface: sphere, ``R_h = 91.4 mm`` (paper, Sec. 4.2, citing its refs. [25, 26]);
    * tissue thickness ``h = 5.3 mm`` (same place);
    * body-part mass ``M_h = 4.4 kg`` (ISO/TS 15066:2016 Table A.3, skull and forehead; also the paper);
    * tissue law: ASSUMED. The paper used porcine soft-tissue properties (its ref. [24]) without giving
      them, and we found no published compression law for porcine or human forehead soft tissue with
      numeric values (the closest, Shin et al., Arch. Metall. Mater. 64(3):819-822, 2019, is fitted in
      tension and its constants were not available to us). We therefore calibrate a neo-Hookean law to
      the standard itself: ``mu`` is chosen so that, for the paper's impactor (cylinder ``R = 37.5 mm``)
      on this forehead, the energy stored at the ISO force limit (130 N) equals the Annex A linear-model
      energy ``F^2 / (2 K)`` with ``K = 150 N/mm`` (Table A.3). The model then reproduces the standard's
      force-limited speed for that impactor and departs from it, as a nonlinear model should, for other
      impactors, speeds and for pressure. The calibration has two roots; we take the stiff one, since a
      stiffer tissue gives the higher force and pressure (conservative), and round ``mu`` up.
      ``tests/test_regions.py`` re-derives the value.

Hand (back of the non-dominant hand), chest (sternum), upper arm (deltoid) -- for the retiming and
benchmark suites. Only the masses and limits are published values; the geometry and the tissue law are
ASSUMED, stated here and in each preset's ``source``:

    ==========  ============================  =======  =========  ===========  ========================
    preset      ISO Table A.2 area (p_s, F)   M_h      surface    h            neo-Hookean mu
    ==========  ============================  =======  =========  ===========  ========================
    hand        25 back of hand, nd (190, 140) 0.6 kg  sphere     6 mm         80 kPa (calib. 79.50)
                                                       R = 50 mm
    chest       8 sternum (120, 140)          40 kg    sphere     17 mm        9.7 kPa (calib. 9.652)
                                                       R = 150 mm
    upper_arm   12 deltoid muscle (190, 150)  3 kg     cylinder   15 mm        17 kPa (calib. 16.90)
                                                       R = 50 mm,
                                                       crossed
    ==========  ============================  =======  =========  ===========  ========================

    * ``M_h``: ISO/TS 15066:2016 Table A.3 (hands and fingers; chest; upper arms and elbow joints).
    * ISO area: the specific area of the region with the lowest Table A.2 pressure (conservative); the
      force limit is the region's.
    * tissue law: calibrated exactly as the forehead's (:func:`calibrate_to_iso`, the paper's 37.5 mm
      cylinder, Table A.3 ``K`` = 75, 25, 30 N/mm), stiff root, rounded up.
    * thickness ``h``: ASSUMED. The Annex A spring is compliant (``F/K`` = 1.9 mm for the hand, 5.6 mm
      for the chest, 5.0 mm for the upper arm at the force limit), and a one-layer neo-Hookean bed can
      store the Annex A energy ``F^2/(2K)`` at ``F`` only if it is thick enough: the calibration has no
      solution below about 5.6 mm (hand), 16.6 mm (chest) and 14.8 mm (upper arm) for these surfaces
      (``tests/test_regions.py`` checks both sides). We take the thinnest whole millimetre above that.
      Thinner is the conservative side here, computed, not presumed: with the calibration redone for each
      ``h``, the quasi-static (force-bound) energy budget is the Annex A energy whatever ``h``, and the
      transient budget grows with ``h`` (hand 0.283 J at 6 mm, 0.322 J at 8 mm; chest 0.800 J at 17 mm,
      0.977 J at 25 mm; upper arm 0.752 J at 15 mm, 0.934 J at 22 mm). For the chest this effective layer
      is thicker than the presternal soft tissue seen by CT (skin to a sternal-body foramen 12.7 +- 3.3 mm,
      Vojnosanitetski Pregled 76(2):186-191, 2019; subcutaneous fat over the sternal foramina
      11.3 +- 5.1 mm, Ma et al., Clin. Anat. 2023, doi:10.1002/ca.24105 -- context only, not used),
      because Table A.3's ``K`` is the compliance of the whole body region (chest wall included), not of
      the skin alone.
    * surface radius: ASSUMED (no published value found). Its effect on the budgets is below 0.3 %
      (R = 25-100 mm for the hand, 150-300 mm for the chest, 50-100 mm for the upper arm), the larger
      radius being marginally the lower budget; the upper arm is a cylinder across the link (a link
      lying along the arm is a line contact over the arm's length, which this two-surface model with
      infinite cylinders cannot bound).
    * With this calibration the free-contact force limit of each preset equals the Annex A linear
      model's for the 37.5 mm cylinder and the quasi-static limits; for the transient limits (2 F) the
      nonlinear tissue stiffens and stores less energy than the linear spring's ``(2F)^2/(2K)``
      (0.283 J against 0.523 J for the hand), i.e. the Annex A linear model allows the higher speed.

Silicone validation sample (paper Sec. 3): 50 x 40 x 4 mm rubber pressed by a 20 mm diameter cylinder
over the 40 mm width, flat, up to a normalised displacement of 0.72. The paper does not name the
rubber. As a stand-in we use a neo-Hookean law with ``mu = E/3`` from the uniaxial compression modulus
of Ecoflex 00-30, ``E = 97.26 kPa`` (A. B. Dawood et al., "A Database of Materials for Modeling Human
Tissues Across Varying Stiffnesses", data in the public repository abubakardawood/phantom-material-
database, CC BY 4.0). It is illustrative, not the paper's material.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from . import _checks, iso
from .contact import CYLINDER_SHAPE_FACTOR, Contact
from .shapes import Cylinder, Flat, Shape, Sphere
from .tissue import NeoHookean, Tissue


@dataclass(frozen=True)
class BodyRegion:
    """A body part as the contact model sees it.

    Attributes
    ----------
    name : str
        Preset name.
    iso_area : str
        ISO/TS 15066 Table A.2 key whose limits apply (see :func:`vsensor.iso.limits`).
    surface : Shape
        Human surface shape.
    tissue : Tissue
        Soft-tissue layer.
    human_mass : float
        Effective body-part mass [kg] for a free (transient) contact, ISO/TS 15066 Table A.3.
    source : str
        Where each value comes from.
    crossed : bool
        The surface is a cylinder (a limb) whose axis is perpendicular to the impactor's; see
        :class:`vsensor.Contact`. Default False.
    """

    name: str
    iso_area: str
    surface: Shape
    tissue: Tissue
    human_mass: float
    source: str
    crossed: bool = False

    def contact(self, impactor: Shape, shape_factor: float = CYLINDER_SHAPE_FACTOR) -> Contact:
        """The :class:`Contact` of ``impactor`` on this region."""
        return Contact(impactor, self.surface, self.tissue, shape_factor, self.crossed)

    def limits(self, contact: str = "quasi-static", *, allow_quasi_static_for_transient: bool = False) -> iso.Limits:
        """ISO/TS 15066 limits of this region's body area (see :func:`vsensor.iso.limits`)."""
        return iso.limits(self.iso_area, contact, allow_quasi_static_for_transient=allow_quasi_static_for_transient)


def calibrate_to_iso(impactor: Shape, surface: Shape, thickness: float, iso_name: str,
                     shape_factor: float = CYLINDER_SHAPE_FACTOR, *, crossed: bool = False) -> float:
    """Neo-Hookean ``mu`` [Pa] for which the contact reproduces the ISO/TS 15066 Annex A energy.

    Finds the stiff root of ``W(delta_F) = F_lim^2 / (2 K)``, where ``delta_F`` is the penetration
    at which the contact force reaches the quasi-static force limit ``F_lim`` of ``iso_name`` (Table
    A.2) and ``K`` is its region's effective spring constant (Table A.3).

    Parameters
    ----------
    impactor, surface : Shape
    thickness : float
        Tissue thickness h [m].
    iso_name : str
        ISO body area or region key.
    shape_factor : float
    crossed : bool
        The surface's axis is perpendicular to the impactor's (e.g. a link across a limb); see
        :class:`vsensor.Contact`.

    Returns
    -------
    float
        Shear modulus ``mu`` [Pa].
    """
    _checks.positive_scalar("thickness", thickness)
    f_lim = iso.limits(iso_name).force
    target = f_lim**2 / (2.0 * iso.region_params(iso_name).stiffness)

    def log_ratio(log_mu):
        c = Contact(impactor, surface, Tissue(thickness, NeoHookean(math.exp(log_mu))), shape_factor, crossed)
        d_f = float(c.table.penetration_at_force(f_lim))
        if not math.isfinite(d_f):
            return math.inf  # too soft: the limit force lies beyond the law's range
        return math.log(float(c.table.energy_at(d_f)) / target)

    # The stored energy at F_lim falls with mu on the stiff branch; scan down from very stiff to bracket.
    grid = np.log(np.geomspace(1e9, 1e3, 25))
    vals = [log_ratio(g) for g in grid]
    for k in range(len(grid) - 1):
        if vals[k] < 0 <= vals[k + 1] < math.inf:  # inf: F_lim beyond the law's range, not a sign change
            return math.exp(brentq(log_ratio, grid[k + 1], grid[k], xtol=1e-10))
    raise ValueError(f"no neo-Hookean law reproduces the ISO energy for {iso_name!r} with this geometry")


#: Forehead neo-Hookean shear modulus [Pa]: calibrate_to_iso(Cylinder(0.0375), Sphere(0.0914), 0.0053,
#: "forehead") = 4.058e5 Pa, rounded up (stiffer is conservative). See the module docstring.
FOREHEAD_MU = 4.1e5

FOREHEAD = BodyRegion(
    name="forehead",
    iso_area="forehead",
    surface=Sphere(radius=0.0914),
    tissue=Tissue(thickness=0.0053, law=NeoHookean(mu=FOREHEAD_MU)),
    human_mass=4.4,
    source=(
        "R_h = 91.4 mm and h = 5.3 mm: Shin et al., Sensors 2019, 19, 4328, Sec. 4.2 (refs. [25, 26] there); "
        "M_h = 4.4 kg: ISO/TS 15066:2016 Table A.3; neo-Hookean mu: assumed, calibrated to ISO/TS 15066 "
        "Annex A (Table A.3 K = 150 N/mm, Table A.2 F = 130 N) for the paper's 37.5 mm cylinder"
    ),
)

#: Calibration impactor of the added presets: the paper's UR5 link cylinder, R = 37.5 mm (as for the forehead).
CALIBRATION_IMPACTOR = Cylinder(radius=0.0375)

#: Hand (back of the hand) neo-Hookean shear modulus [Pa]: calibrate_to_iso(CALIBRATION_IMPACTOR,
#: Sphere(0.05), 0.006, "hand") = 7.950e4 Pa, rounded up (stiffer is conservative). ASSUMED, see the module docstring.
HAND_MU = 8.0e4

HAND = BodyRegion(
    name="hand",
    iso_area="back_of_hand_nondominant",
    surface=Sphere(radius=0.05),
    tissue=Tissue(thickness=0.006, law=NeoHookean(mu=HAND_MU)),
    human_mass=0.6,
    source=(
        "M_h = 0.6 kg: ISO/TS 15066:2016 Table A.3 (hands and fingers); limits: Table A.2 area 25, back of the "
        "non-dominant hand (190 N/cm2, the lowest of the region; region force 140 N); surface sphere R = 50 mm: "
        "assumed (no published value found; the radius changes the transient energy budget by < 0.2 %); "
        "h = 6 mm: assumed, the thinnest whole millimetre for which a neo-Hookean law can store the Annex A "
        "energy (Table A.3 K = 75 N/mm) at the force limit (thinner tissue gives a lower, i.e. conservative, "
        "transient budget); neo-Hookean mu: assumed, calibrated to ISO/TS 15066 Annex A for a 37.5 mm cylinder"
    ),
)

#: Chest (sternum) neo-Hookean shear modulus [Pa]: calibrate_to_iso(CALIBRATION_IMPACTOR, Sphere(0.15),
#: 0.017, "chest") = 9.652e3 Pa, rounded up. ASSUMED, see the module docstring.
CHEST_MU = 9.7e3

CHEST = BodyRegion(
    name="chest",
    iso_area="sternum",
    surface=Sphere(radius=0.15),
    tissue=Tissue(thickness=0.017, law=NeoHookean(mu=CHEST_MU)),
    human_mass=40.0,
    source=(
        "M_h = 40 kg: ISO/TS 15066:2016 Table A.3 (chest); limits: Table A.2 area 8, sternum (120 N/cm2, the "
        "lowest of the region; region force 140 N); surface sphere R = 150 mm: assumed (no published value "
        "found; the radius changes the transient energy budget by < 0.01 %); h = 17 mm: assumed, an effective "
        "layer, the thinnest whole millimetre for which a neo-Hookean law can store the Annex A energy "
        "(Table A.3 K = 25 N/mm) at the force limit (thinner is conservative); anatomically the presternal soft "
        "tissue is thinner (about 11-13 mm by CT, see the module docstring), the standard's K also holds the chest "
        "wall's compliance; "
        "neo-Hookean mu: assumed, calibrated to ISO/TS 15066 Annex A for a 37.5 mm cylinder"
    ),
)

#: Upper arm (deltoid) neo-Hookean shear modulus [Pa]: calibrate_to_iso(CALIBRATION_IMPACTOR, Cylinder(0.05),
#: 0.015, "upper_arm", crossed=True) = 1.690e4 Pa, rounded up. ASSUMED, see the module docstring.
UPPER_ARM_MU = 1.7e4

UPPER_ARM = BodyRegion(
    name="upper_arm",
    iso_area="deltoid_muscle",
    surface=Cylinder(radius=0.05),
    tissue=Tissue(thickness=0.015, law=NeoHookean(mu=UPPER_ARM_MU)),
    human_mass=3.0,
    crossed=True,
    source=(
        "M_h = 3 kg: ISO/TS 15066:2016 Table A.3 (upper arms and elbow joints); limits: Table A.2 area 12, "
        "deltoid muscle (190 N/cm2, the lowest of the region; region force 150 N); surface cylinder R = 50 mm "
        "across the link (crossed): assumed (no published value found; the radius changes the transient "
        "energy budget by < 0.3 %); h = 15 mm: assumed, the thinnest whole millimetre for which a neo-Hookean "
        "law can store the Annex A energy (Table A.3 K = 30 N/mm) at the force limit (thinner is "
        "conservative); neo-Hookean mu: assumed, calibrated to ISO/TS 15066 Annex A for a 37.5 mm cylinder"
    ),
)

_REGIONS = {"forehead": FOREHEAD, "hand": HAND, "chest": CHEST, "upper_arm": UPPER_ARM}

#: Silicone stand-in for the paper's validation sample: mu = E/3, E = 97.26 kPa (Ecoflex 00-30,
#: uniaxial compression; Dawood et al., phantom-material-database). Illustrative only.
SILICONE_MU = 97.26e3 / 3.0


def silicone_sample() -> Contact:
    """The paper's validation set-up (Sec. 3): 20 mm diameter cylinder over 40 mm on 4 mm rubber, flat."""
    return Contact(Cylinder(radius=0.010, length=0.040), Flat(), Tissue(0.004, NeoHookean(mu=SILICONE_MU)))


def body_region(name: str) -> BodyRegion:
    """Preset :class:`BodyRegion` by name: ``"forehead"``, ``"hand"``, ``"chest"``, ``"upper_arm"``."""
    key = str(name).strip().lower().replace(" ", "_").replace("-", "_")
    if key not in _REGIONS:
        raise ValueError(f"unknown body-region preset {name!r}; available: {', '.join(_REGIONS)}")
    return _REGIONS[key]


def available() -> tuple[str, ...]:
    """Names of the shipped body-region presets, in registry order (the paper's forehead first)."""
    return tuple(_REGIONS)
