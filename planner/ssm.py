"""Speed and separation monitoring (ISO/TS 15066 clause 5.5.4) combined with power and force limiting.

Separation model
----------------
Clause 5.5.4 gives the protective separation distance

    S_p = S_h + S_r + S_s + C + Z_d + Z_r ,

``S_h = v_h (T_r + T_s)`` the distance the person walks while the robot reacts (``T_r``) and stops
(``T_s``), ``S_r = v T_r`` the robot's travel during its reaction time, ``S_s`` its stopping distance,
``C`` the intrusion distance of ISO 13855 and ``Z_d``, ``Z_r`` the position uncertainties of the person
(sensor) and of the robot. With a constant deceleration ``a``, ``T_s = v/a`` and ``S_s = v^2/(2a)``.

Combined with PFL
-----------------
A robot that reaches the person is harmless if its speed there is at most the PFL-safe speed
``v_PFL`` of the contact (from the exact contact model of :mod:`vsensor`: ``v_PFL = sqrt(2 E*/mu)``).
So it does not have to stop before contact, only slow down to ``v_PFL``. Let ``D = d - C - Z_d - Z_r``
be the usable gap at separation ``d``. A robot moving towards the person at ``v > v_PFL`` reacts for
``T_r`` (gap closed: ``(v + v_h) T_r``), then brakes at ``a`` down to ``v_PFL`` (robot:
``(v^2 - v_PFL^2)/(2a)``, person, still walking: ``v_h (v - v_PFL)/a``). If the gap is not closed by
then, any later contact happens at a speed below ``v_PFL``. The speed is allowed iff

    (v + v_h) T_r + (v^2 - v_PFL^2)/(2a) + v_h (v - v_PFL)/a <= D ,

a quadratic in ``v``; its positive root gives, in closed form,

    v_allow(d) = max(v_PFL, -b + sqrt(b^2 + K)),
    b = a T_r + v_h ,    K = 2 a D + v_PFL^2 + 2 v_h v_PFL - 2 a v_h T_r ,   D clamped at >= 0.

``b^2 + K = a^2 T_r^2 + (v_h + v_PFL)^2 + 2aD > 0``, so the root is always real. At ``v_PFL = 0`` the
condition is clause 5.5.4 with ``S_s = v^2/(2a)``: ``d = v_h (T_r + v/a) + v T_r + v^2/(2a) + C + Z_d + Z_r``.
``v_allow`` is nondecreasing in ``d`` and in ``v_PFL`` and equals ``v_PFL`` for
``D <= (v_PFL + v_h) T_r``. Measured stopping data (:class:`StoppingData`) replace ``v/a`` and
``v^2/(2a)`` by tables ``T_s(v)``, ``S_s(v)``; braking from ``v`` to ``v_PFL`` then takes
``T_s(v) - T_s(v_PFL)`` and ``S_s(v) - S_s(v_PFL)`` (the braking from ``v`` is assumed to pass through
``v_PFL`` as a braking from ``v_PFL`` would: exact for any speed-dependent deceleration).

The speed ``v`` and ``v_PFL`` are the robot site's speed towards the person (its closing speed); the
person's own speed is in the separation terms but not added to the collision speed, as in clause 5.5.4
(which lets the person walk into a stopped robot) and in :mod:`planner.retime`.

Sites and directions
--------------------
For a site at ``x`` and a person (a point, or the nearest point ``p`` of a zone), ``n = (p - x)/|p - x|``;
the closing speed is ``c = n . v_site`` (only motion towards the person counts) and the separation ``d``
is ``|p - x|`` minus the site's impactor radius (the link surface is that much closer). The PFL-safe
speed is that of the exact contact model, ``sqrt(2 (1 - MARGIN) E*/mu)``, ``mu = m M_h/(m + M_h)`` with the
body region's mass ``M_h`` (``inf`` when clamped), the smallest over the body regions the person may
expose, with the robot's effective mass ``m = 1/(u^T J M^-1 J^T u)`` (Khatib; ``J`` the site's linear
Jacobian, ``M`` the joint-space mass matrix with the motor armature) in two contact models, and the
stricter one is used, expressed as a limit on the closing speed ``c``:

* point model: contact along ``n``, ``c <= v_PFL(m(n))``;
* link model (the planner's ``mode="fixed"``): a cylinder or edge site is hit across its axis, along
  ``u`` = ``n`` projected perpendicular to the link axis; ``u . v <= v_PFL(m(u))``, i.e.
  ``c <= v_PFL(m(u)) c / (u . v)`` (no limit from it when ``u . v <= 0``; for a sphere site ``u = n``).

The ratio ``c / (u . v)`` depends on the direction of the site's velocity, not on its size, so the
limit scales with a speed override. A site inside a zone (``d = 0``) has no direction: its whole speed
counts as closing speed and the largest effective mass over all directions (``1/lambda_min(J M^-1 J^T)``)
is used, which bounds both models.

Offline (:func:`retime`): at every TOPP-RA grid point, per site and zone, ``sdot^2 <= (v_allow(d) / c)^2``
with ``c`` the closing speed per unit ``sdot``; the result is re-checked densely (as
:func:`planner.certify`): closing speed ``<= v_allow(d)`` and, for the speed at which the robot would
reach the person if it braked as modelled (:func:`contact_speed`), the exact :func:`vsensor.peak`
force and pressure within the ISO/TS 15066 limits in both contact models. Online (:func:`speed_override`): the largest factor
``k`` in [0, 1] such that ``k`` times every closing speed is at most ``v_allow(d)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np
import pinocchio as pin

import vsensor as vs

from .retime import MARGIN, _kinematic_constraints, _SafetyBound, _solve, sample_times
from .spec import SafetySpec, resolve
from .trajectory import Trajectory, as_path

__all__ = ["BoxZone", "CapsuleZone", "DEFAULT_SEPARATION", "PointZone", "SSMCertificate", "SSMRetimeResult",
           "SeparationModel", "StoppingData", "ZoneReport", "allowed_speed", "certify", "closing_state",
           "contact_speed", "intrusion_distance", "protective_distance", "retime", "speed_override"]

#: Human approach speed [m/s] when it is not monitored: ISO/TS 15066:2016 clause 5.5.4, which takes it
#: from ISO 13855 (K = 1600 mm/s); see ../shared/iso15066-annex-a.md.
HUMAN_SPEED = 1.6

#: Reaction time [s]. ASSUMED. Shin et al. (Sensors 2019, Sec. 4.3, their ref. [23]) quote 0.08 to 0.68 s
#: for the nominal response time of a typical safety-rated laser sensor (ISO 13849-1); the default takes
#: the slow end and rounds it up to 0.7 s for the robot controller's reaction to the stop signal (not
#: measured). Long is conservative: it lengthens S_h and S_r.
REACTION_TIME = 0.7

#: Braking deceleration [m/s^2] of a site. ASSUMED (no published UR5 figure used): deliberately modest,
#: below what the planner's joint acceleration limit (pi rad/s^2) gives at the tool of a UR5; low is
#: conservative (longer stopping distance). Replace by measured stopping data (:class:`StoppingData`).
DECELERATION = 1.0

#: Intrusion distance C [m]: ISO 13855:2010 clause 6.3 (detection zone parallel to the approach),
#: C = 1200 mm - 0.4 H, H the height of the detection zone above the floor, C >= 850 mm, as summarised by
#: Leuze ("Safety distance calculation, parallel approach", leuze.com, user knowledge topics, safety at
#: work, protective devices) and the wenglor SS2 safety-light-grid manual, Sec. 2.3.2. The default takes
#: H = 0 (detection at the floor), the largest C: conservative. See :func:`intrusion_distance`.
INTRUSION_DISTANCE = 1.2

#: Position uncertainty of the person Z_d [m] (sensor). ASSUMED: 0.1 m, generous for a 3D sensor;
#: use your sensor's data-sheet value.
SENSOR_UNCERTAINTY = 0.1

#: Position uncertainty of the robot Z_r [m]. ASSUMED: 0.02 m (tracking and model error, far above a
#: UR5's repeatability); use your own figure.
ROBOT_UNCERTAINTY = 0.02

_TINY = 1e-9  # [m] below this a site is taken as inside the zone (no direction)
_NEAR = 1e-4  # [m] speed_override: closer points take the exact per-pair path (round-off of the quadratic forms)


def _nonneg(name, value, *, positive=False, allow_inf=False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if v < 0 or (positive and v == 0):
        raise ValueError(f"{name} must be {'> 0' if positive else '>= 0'}, got {value!r}")
    return v


def _finite_array(name, value, shape=None) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {value!r}") from None
    if shape is not None and (arr.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, arr.shape))):
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{name} must have shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ValueError(f"{name} must be finite, got {float(arr[idx])!r} at index {idx}")
    return arr


def intrusion_distance(detection_height: float = 0.0) -> float:
    """ISO 13855 intrusion distance C [m] for a detection zone parallel to the approach.

    ``C = 1.2 m - 0.4 H``, not less than 0.85 m, for ``0 <= H <= 1 m`` (ISO 13855:2010 clause 6.3, as
    summarised by Leuze and wenglor; see :data:`INTRUSION_DISTANCE`).

    Parameters
    ----------
    detection_height : float
        Height H [m] of the detection zone above the floor, in [0, 1].

    Returns
    -------
    float
        C [m].
    """
    h = _nonneg("detection_height", detection_height)
    if h > 1.0:
        raise ValueError(f"detection_height must be <= 1 m (ISO 13855 clause 6.3), got {detection_height!r}")
    return max(1.2 - 0.4 * h, 0.85)


@dataclass(frozen=True)
class StoppingData:
    """Measured stopping performance of the robot: stopping time and distance against speed.

    Interpolated linearly between the measured speeds (a row ``(0, 0, 0)`` is added if missing); no
    speed above the largest measured one is ever allowed (no extrapolation).

    Parameters
    ----------
    speed : array_like (K,)
        Speeds [m/s] at which the stop was measured, strictly increasing, >= 0.
    time : array_like (K,)
        Stopping time T_s [s] from each speed (after the reaction time), nondecreasing, >= 0.
    distance : array_like (K,)
        Stopping distance S_s [m] from each speed, nondecreasing, >= 0.
    """

    speed: np.ndarray
    time: np.ndarray
    distance: np.ndarray

    def __post_init__(self):
        v = _finite_array("StoppingData speed", self.speed, (None,))
        t = _finite_array("StoppingData time", self.time, (None,))
        s = _finite_array("StoppingData distance", self.distance, (None,))
        if not (v.size == t.size == s.size) or v.size < 1:
            raise ValueError(f"StoppingData needs as many times ({t.size}) and distances ({s.size}) as speeds "
                             f"({v.size}), at least one")
        for name, arr in (("speed", v), ("time", t), ("distance", s)):
            if np.any(arr < 0):
                raise ValueError(f"StoppingData {name} must be >= 0, got {float(arr[arr < 0][0])!r}")
        if np.any(np.diff(v) <= 0):
            i = int(np.argmax(np.diff(v) <= 0))
            raise ValueError(f"StoppingData speed must be strictly increasing, got {v[i]!r} then {v[i + 1]!r}")
        for name, arr in (("time", t), ("distance", s)):
            if np.any(np.diff(arr) < 0):
                i = int(np.argmax(np.diff(arr) < 0))
                raise ValueError(f"StoppingData {name} must not decrease with speed, got {arr[i]!r} at "
                                 f"{v[i]!r} m/s then {arr[i + 1]!r} at {v[i + 1]!r} m/s")
        if v[0] > 0:
            v, t, s = np.r_[0.0, v], np.r_[0.0, t], np.r_[0.0, s]
        for name, arr in (("speed", v), ("time", t), ("distance", s)):
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    @property
    def max_speed(self) -> float:
        """Largest measured speed [m/s]."""
        return float(self.speed[-1])


@dataclass(frozen=True)
class SeparationModel:
    """The clause 5.5.4 terms; every default cites its source or says it is assumed (module constants).

    Parameters
    ----------
    human_speed : float
        v_h [m/s], default 1.6 (ISO/TS 15066 clause 5.5.4 / ISO 13855, :data:`HUMAN_SPEED`).
    reaction_time : float
        T_r [s], default 0.7 (assumed, from the 0.08-0.68 s sensor response quoted by the paper; :data:`REACTION_TIME`).
    deceleration : float
        a [m/s^2] of the constant-deceleration braking model, default 1.0 (assumed, :data:`DECELERATION`).
    intrusion_distance : float
        C [m], default 1.2 (ISO 13855 at H = 0, :data:`INTRUSION_DISTANCE`).
    sensor_uncertainty, robot_uncertainty : float
        Z_d, Z_r [m], defaults 0.1 and 0.02 (assumed).
    stopping : StoppingData, optional
        Measured stopping time and distance; replaces the constant deceleration when given.
    """

    human_speed: float = HUMAN_SPEED
    reaction_time: float = REACTION_TIME
    deceleration: float = DECELERATION
    intrusion_distance: float = INTRUSION_DISTANCE
    sensor_uncertainty: float = SENSOR_UNCERTAINTY
    robot_uncertainty: float = ROBOT_UNCERTAINTY
    stopping: StoppingData | None = None

    def __post_init__(self):
        for name in ("human_speed", "reaction_time", "intrusion_distance", "sensor_uncertainty", "robot_uncertainty"):
            object.__setattr__(self, name, _nonneg(name, getattr(self, name)))
        object.__setattr__(self, "deceleration", _nonneg("deceleration", self.deceleration, positive=True))
        if self.stopping is not None and not isinstance(self.stopping, StoppingData):
            raise ValueError(f"stopping must be a StoppingData, got {type(self.stopping).__name__}")

    @property
    def margin(self) -> float:
        """C + Z_d + Z_r [m]: the part of S_p that does not depend on speed."""
        return self.intrusion_distance + self.sensor_uncertainty + self.robot_uncertainty

    def stopping_time(self, speed):
        """T_s [s] from ``speed`` [m/s] (array): ``v/a`` or the measured table."""
        v = np.asarray(speed, float)
        if self.stopping is None:
            return v / self.deceleration
        return np.interp(v, self.stopping.speed, self.stopping.time)

    def stopping_distance(self, speed):
        """S_s [m] from ``speed`` [m/s] (array): ``v^2/(2a)`` or the measured table."""
        v = np.asarray(speed, float)
        if self.stopping is None:
            return v * v / (2.0 * self.deceleration)
        return np.interp(v, self.stopping.speed, self.stopping.distance)

    def summary(self) -> dict:
        """The values in force (for certificates and reports)."""
        out = {"human_speed_m_per_s": self.human_speed, "reaction_time_s": self.reaction_time,
               "intrusion_distance_m": self.intrusion_distance, "sensor_uncertainty_m": self.sensor_uncertainty,
               "robot_uncertainty_m": self.robot_uncertainty}
        if self.stopping is None:
            out["braking"] = f"constant deceleration {self.deceleration:g} m/s^2"
        else:
            out["braking"] = "measured stopping data"
            out["stopping_speed_m_per_s"] = self.stopping.speed.tolist()
            out["stopping_time_s"] = self.stopping.time.tolist()
            out["stopping_distance_m"] = self.stopping.distance.tolist()
        return out


DEFAULT_SEPARATION = SeparationModel()


def _model(separation):
    if separation is None:
        return DEFAULT_SEPARATION
    if not isinstance(separation, SeparationModel):
        raise ValueError(f"separation must be a planner.ssm.SeparationModel, got {type(separation).__name__}")
    return separation


def _speeds(name, value):
    arr = np.asarray(value, dtype=float) if not isinstance(value, np.ndarray) else value.astype(float, copy=False)
    if np.any(np.isnan(arr)):
        raise ValueError(f"{name} must not be NaN, got {value!r}")
    if np.any(arr < 0):
        raise ValueError(f"{name} must be >= 0 [m/s], got {float(arr[arr < 0].flat[0])!r}")
    return arr


def _closure(m: SeparationModel, v, vp):
    """Gap [m] closed by robot and person from now until the robot is down to ``vp``, for ``v >= vp``."""
    vh, tr = m.human_speed, m.reaction_time
    return ((v + vh) * tr + m.stopping_distance(v) - m.stopping_distance(vp)
            + vh * (m.stopping_time(v) - m.stopping_time(vp)))


def protective_distance(speed, pfl_speed=0.0, separation: SeparationModel | None = None):
    """Protective separation distance S_p [m] for a site moving at ``speed`` towards the person.

    For ``pfl_speed = 0`` this is clause 5.5.4, ``S_p = v_h (T_r + T_s) + v T_r + S_s + C + Z_d + Z_r``.
    With a PFL-safe contact speed the robot only has to brake down to it: ``T_s``, ``S_s`` become the
    time and distance from ``speed`` to ``pfl_speed``. A speed at or below ``pfl_speed`` needs no
    separation (0 is returned for ``speed < pfl_speed``). The inverse of :func:`allowed_speed`.

    Parameters
    ----------
    speed : float or array_like
        Robot speed towards the person [m/s], >= 0.
    pfl_speed : float or array_like
        PFL-safe contact speed [m/s], >= 0 (broadcast with ``speed``).
    separation : SeparationModel, optional
        Default :data:`DEFAULT_SEPARATION`.

    Returns
    -------
    float or ndarray
        S_p [m].
    """
    m = _model(separation)
    v, vp = np.broadcast_arrays(_speeds("speed", speed), _speeds("pfl_speed", pfl_speed))
    if m.stopping is not None:
        over = (v > m.stopping.max_speed) & (v > vp)
        if over.any():
            raise ValueError(f"speed {float(v[over].flat[0])!r} m/s is above the largest measured stopping "
                             f"speed {m.stopping.max_speed!r} m/s (no extrapolation)")
    out = np.where(v >= vp, _closure(m, np.maximum(v, vp), vp) + m.margin, 0.0)
    return float(out) if out.ndim == 0 else out


def allowed_speed(distance, pfl_speed=0.0, separation: SeparationModel | None = None):
    """Largest speed [m/s] towards the person at separation ``distance`` (combined SSM + PFL).

    ``v_allow = max(v_PFL, -b + sqrt(b^2 + K))``, ``b = a T_r + v_h``,
    ``K = 2 a D + v_PFL^2 + 2 v_h v_PFL - 2 a v_h T_r``, ``D = max(distance - C - Z_d - Z_r, 0)``
    (module docstring); with measured stopping data the same condition is inverted exactly on the
    piecewise-linear tables (and capped at the largest measured speed). ``pfl_speed = 0`` is pure
    speed and separation monitoring (stop before contact).

    Parameters
    ----------
    distance : float or array_like
        Separation [m] between the robot (surface) and the person, >= 0 (broadcast).
    pfl_speed : float or array_like
        PFL-safe contact speed v_PFL [m/s], >= 0; default 0.
    separation : SeparationModel, optional
        Clause 5.5.4 terms; default :data:`DEFAULT_SEPARATION`.

    Returns
    -------
    float or ndarray
        v_allow [m/s], >= ``pfl_speed``.
    """
    m = _model(separation)
    d = np.asarray(distance, dtype=float)
    if np.any(np.isnan(d)):
        raise ValueError(f"distance must not be NaN, got {distance!r}")
    if np.any(d < 0):
        raise ValueError(f"distance must be >= 0 [m], got {float(d[d < 0].flat[0])!r}")
    vp = _speeds("pfl_speed", pfl_speed)
    out = _allowed(m, d, vp)
    return float(out) if out.ndim == 0 else out


def _allowed(m: SeparationModel, d, vp):
    """``allowed_speed`` without input checks (arrays, broadcast)."""
    gap = np.maximum(d - m.margin, 0.0)
    vh, tr = m.human_speed, m.reaction_time
    if m.stopping is None:
        a = m.deceleration
        b = a * tr + vh
        root = np.sqrt(b * b + 2.0 * a * gap + vp * vp + 2.0 * vh * vp - 2.0 * a * vh * tr) - b
        return np.maximum(vp, root)
    gap, vp = np.broadcast_arrays(gap, vp)
    knots = np.maximum(m.stopping.speed, vp[..., None])  # (..., K), nondecreasing, all >= vp
    c = _closure(m, knots, vp[..., None])                 # gap closed braking from each knot: nondecreasing
    ok = c <= gap[..., None]
    n_ok = ok.sum(axis=-1)
    k = np.clip(n_ok - 1, 0, knots.shape[-1] - 2) if knots.shape[-1] > 1 else np.zeros_like(n_ok)
    if knots.shape[-1] == 1:
        return np.where(n_ok > 0, knots[..., 0], vp)
    take = lambda arr, idx: np.take_along_axis(arr, idx[..., None], axis=-1)[..., 0]
    v0, v1, c0, c1 = take(knots, k), take(knots, k + 1), take(c, k), take(c, k + 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inner = v0 + (gap - c0) * (v1 - v0) / (c1 - c0)
    v = np.where(n_ok == 0, vp, np.where(n_ok >= knots.shape[-1], knots[..., -1], inner))
    return np.maximum(vp, v)


def contact_speed(speed, distance, separation: SeparationModel | None = None):
    """Speed [m/s] at which the robot reaches the person if it starts braking now (0: it stops first).

    Forward model, written independently of :func:`allowed_speed`: the robot keeps ``speed`` for the
    reaction time, then brakes as modelled, while the person walks towards it at ``v_h`` throughout;
    contact when the gap ``D = distance - C - Z_d - Z_r`` is used up. With constant deceleration:
    ``speed`` if the gap closes during the reaction, else ``-v_h + sqrt((v + v_h)^2 - 2 a G)`` with
    ``G = D - (v + v_h) T_r`` if that is real and positive, else 0.

    Parameters
    ----------
    speed : float or array_like
        Robot speed towards the person [m/s], >= 0.
    distance : float or array_like
        Separation [m], >= 0 (broadcast).
    separation : SeparationModel, optional

    Returns
    -------
    float or ndarray
        Contact speed [m/s], in [0, speed].
    """
    m = _model(separation)
    v = _speeds("speed", speed)
    d = np.asarray(distance, float)
    if np.any(np.isnan(d)) or np.any(d < 0):
        raise ValueError(f"distance must be >= 0 [m], got {distance!r}")
    vh = m.human_speed
    g = d - m.margin - (v + vh) * m.reaction_time  # gap left when the brakes act
    if m.stopping is None:
        a = m.deceleration
        disc = (v + vh) ** 2 - 2.0 * a * np.maximum(g, 0.0)
        w = np.where(disc > vh * vh, np.sqrt(np.maximum(disc, 0.0)) - vh, 0.0)
    else:
        # braking from v to w closes F(v) - F(w), F = S_s + v_h T_s (nondecreasing): contact at F(w) = F(v) - g
        st = m.stopping
        f = st.distance + vh * st.time
        target = m.stopping_distance(v) + vh * m.stopping_time(v) - np.maximum(g, 0.0)
        w = np.where(target > 0, np.interp(target, f, st.speed), 0.0)
    out = np.where(g <= 0, v, np.minimum(w, v))
    return float(out) if out.ndim == 0 else out


# ------------------------------------------------------------------------------------------- zones

def _region_value(body_region):
    if body_region is None:
        return None
    if isinstance(body_region, (str, vs.BodyRegion)):
        return body_region
    if isinstance(body_region, dict):
        raise ValueError("a zone's body_region is a region or a list of regions (not a per-site mapping)")
    return tuple(body_region)


@dataclass(frozen=True, eq=False)
class PointZone:
    """A person (or body part) at a point.

    Parameters
    ----------
    position : array_like (3,)
        World position [m].
    body_region : str, vsensor.BodyRegion or sequence, optional
        Body regions exposed there (as :class:`planner.SafetySpec`); default: the spec's.
    name : str
    """

    position: np.ndarray
    body_region: object = None
    name: str = "point"

    def __post_init__(self):
        p = _finite_array(f"zone {self.name!r} position", self.position, (3,))
        p.flags.writeable = False
        object.__setattr__(self, "position", p)
        object.__setattr__(self, "body_region", _region_value(self.body_region))

    def nearest(self, points):
        """Nearest zone point (..., 3) to each of ``points`` (..., 3) [m]."""
        return np.broadcast_to(self.position, np.shape(points))


@dataclass(frozen=True, eq=False)
class BoxZone:
    """An axis-aligned box, e.g. the space an operator occupies at a bench.

    Parameters
    ----------
    lower, upper : array_like (3,)
        Opposite corners [m] in the world frame, ``lower <= upper``.
    body_region : optional
        Exposed body regions; default: the spec's.
    name : str
    """

    lower: np.ndarray
    upper: np.ndarray
    body_region: object = None
    name: str = "box"

    def __post_init__(self):
        lo = _finite_array(f"zone {self.name!r} lower", self.lower, (3,))
        hi = _finite_array(f"zone {self.name!r} upper", self.upper, (3,))
        if np.any(lo > hi):
            raise ValueError(f"zone {self.name!r}: lower {lo.tolist()} must be <= upper {hi.tolist()} in every axis")
        for k, arr in (("lower", lo), ("upper", hi)):
            arr.flags.writeable = False
            object.__setattr__(self, k, arr)
        object.__setattr__(self, "body_region", _region_value(self.body_region))

    def nearest(self, points):
        """Nearest zone point (..., 3) to each of ``points`` (..., 3) [m] (the point itself inside)."""
        return np.clip(points, self.lower, self.upper)


@dataclass(frozen=True, eq=False)
class CapsuleZone:
    """A capsule (segment swept by a sphere), e.g. a standing operator from the floor to head height.

    Parameters
    ----------
    start, end : array_like (3,)
        Segment end points [m] in the world frame (may coincide: a sphere).
    radius : float
        [m], >= 0.
    body_region : optional
        Exposed body regions; default: the spec's.
    name : str
    """

    start: np.ndarray
    end: np.ndarray
    radius: float
    body_region: object = None
    name: str = "capsule"

    def __post_init__(self):
        a = _finite_array(f"zone {self.name!r} start", self.start, (3,))
        b = _finite_array(f"zone {self.name!r} end", self.end, (3,))
        for k, arr in (("start", a), ("end", b)):
            arr.flags.writeable = False
            object.__setattr__(self, k, arr)
        object.__setattr__(self, "radius", _nonneg(f"zone {self.name!r} radius", self.radius))
        object.__setattr__(self, "body_region", _region_value(self.body_region))

    def nearest(self, points):
        """Nearest zone point (..., 3) to each of ``points`` (..., 3) [m] (the point itself inside)."""
        ab = self.end - self.start
        L2 = float(ab @ ab)
        t = np.zeros(np.shape(points)[:-1]) if L2 == 0 else np.clip(((points - self.start) @ ab) / L2, 0.0, 1.0)
        c = self.start + t[..., None] * ab
        diff = points - c
        r = np.linalg.norm(diff, axis=-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(r > self.radius, c + diff * (self.radius / r), points)
        return out


ZONES = (PointZone, BoxZone, CapsuleZone)


# ------------------------------------------------------------------------------- per-site quantities

@dataclass(frozen=True)
class _Pairs:
    """Per site the body-region hazards of one exposure: budgets and masses, padded to R columns."""

    sites: tuple
    hazards: tuple          # (S, R) nested tuples of Hazard (None where padded)
    energy: np.ndarray      # (S, R) (1 - MARGIN) E* [J], +inf where padded
    inv_human_mass: np.ndarray  # (S, R) 1/M_h [1/kg]
    radius: np.ndarray      # (S,) impactor radius [m]


def _pairs(robot, spec: SafetySpec, body_region=None) -> _Pairs:
    if not isinstance(spec, SafetySpec):
        raise ValueError(f"spec must be a planner.SafetySpec, got {type(spec).__name__}")
    sp = spec if body_region is None else replace(spec, body_region=body_region)
    hazards = resolve(sp, robot)
    sites = tuple(dict.fromkeys(h.site for h in hazards))
    per = [[h for h in hazards if h.site == s] for s in sites]
    R = max(len(p) for p in per)
    E = np.full((len(sites), R), np.inf)
    inv_mh = np.zeros((len(sites), R))
    for i, p in enumerate(per):
        for r, h in enumerate(p):
            E[i, r] = (1.0 - MARGIN) * h.energy_budget
            inv_mh[i, r] = 1.0 / h.human_mass
    radius = np.array([float(getattr(robot.site(s).impactor, "radius", 0.0)) for s in sites])
    return _Pairs(sites, tuple(tuple(p) for p in per), E, inv_mh, radius)


@lru_cache(maxsize=32)
def _cached_pairs(robot, spec):
    return _pairs(robot, spec)


def _pfl_speed(pairs: _Pairs, inv_mass):
    """v_PFL [m/s] from the robot's inverse effective mass ``inv_mass`` (..., S): min over regions."""
    # 2 E*/mu = 2 E* (1/m + 1/M_h), smallest over the regions a site may hit
    val = 2.0 * pairs.energy * (inv_mass[..., None] + pairs.inv_human_mass)
    return np.sqrt(np.min(np.where(np.isfinite(pairs.energy), val, np.inf), axis=-1))


@lru_cache(maxsize=32)
def _layout(robot, names: tuple):
    """Per (robot, sites) constants: supporting joints, each site's slot among them, its point in the
    parent joint frame (homogeneous, (S, 4, 1)), its link axis there ((S, 3, 1), zeros for a sphere) and
    the joints that move it (mask (S, nv))."""
    model = robot.model
    frames = [model.frames[robot.frame_id(robot.site(n).frame)] for n in names]
    parents = tuple(sorted({f.parentJoint for f in frames}))
    slot = {j: i for i, j in enumerate(parents)}
    par = np.array([slot[f.parentJoint] for f in frames], dtype=int)
    local = np.array([np.r_[f.placement.translation, 1.0] for f in frames])[:, :, None]
    axis = np.zeros((len(frames), 3, 1))  # unit link axis in the parent joint frame (0 for a sphere site)
    for i, (n, f) in enumerate(zip(names, frames)):
        a = robot.site(n).axis
        if a is not None:
            a = f.placement.rotation @ np.asarray(a, float)
            axis[i, :, 0] = a / np.linalg.norm(a)
    mask = np.zeros((len(frames), model.nv))
    for i, f in enumerate(frames):
        for j in model.supports[f.parentJoint][1:]:
            joint = model.joints[j]
            mask[i, joint.idx_v:joint.idx_v + joint.nv] = 1.0
    for arr in (par, local, axis, mask):
        arr.flags.writeable = False
    return parents, par, local, axis, mask


_SKEW_COLS = np.array([2, 1, 2, 0, 1, 0])          # -[x]x = [[0, x2, -x1], [-x2, 0, x0], [x1, -x0, 0]]
_SKEW_SIGN = np.array([1.0, -1.0, -1.0, 1.0, 1.0, -1.0])
_SKEW_FLAT = np.array([0 * 6 + 4, 0 * 6 + 5, 1 * 6 + 3, 1 * 6 + 5, 2 * 6 + 3, 2 * 6 + 4])  # (row, 3 + col)


def _pinocchio_pass(robot, q, parents, lower):
    """M^-1 (symmetric), the world-frame joint Jacobian (6, nv) and the parents' placements (J, 4, 4)."""
    model, data = robot.model, robot.data
    Minv = pin.computeMinverse(model, data, q)  # runs the forward kinematics (data.oMi) ...
    Jw = pin.computeJointJacobians(model, data)  # ... which the Jacobians reuse (as robots.kinematics does)
    if model.nv == 1:  # pinocchio returns 1-d arrays for one dof
        Minv, Jw = Minv.reshape(1, 1), Jw.reshape(6, 1)
    Minv[lower] = Minv.T[lower]  # pinocchio fills the upper triangle only
    oMi = data.oMi
    return Minv, Jw, np.array([oMi[j].homogeneous for j in parents])


def _site_jacobians(H, par, local, mask, Jw):
    """Site points x (..., S, 3) and linear Jacobians J = (J_lin - [x]x J_ang) diag(mask) (..., S, 3, nv)
    from the parents' placements H (..., J, 4, 4) and pinocchio's world-frame joint Jacobian Jw (..., 6, nv)."""
    x = (H[..., par, :, :] @ local)[..., :3, 0]
    rows = np.zeros(x.shape[:-1] + (3, 6))
    rows[..., :, :3] = np.eye(3)
    rows.reshape(x.shape[:-1] + (18,))[..., _SKEW_FLAT] = x[..., _SKEW_COLS] * _SKEW_SIGN
    return x, (rows @ Jw[..., None, :, :]) * mask[:, None, :]


def _site_states(robot, q, dq, sites):
    """Positions (N,S,3), velocities J dq (N,S,3), J M^-1 J^T (N,S,3,3) and world link axes (N,S,3) of
    sites at configurations q.

    One pinocchio pass per configuration (``computeMinverse``, ``computeJointJacobians``, joint
    placements), the rest vectorised."""
    parents, par, local, axis, mask = _layout(robot, tuple(sites))
    nv = robot.model.nv
    lower = np.tril_indices(nv, -1)
    n = q.shape[0]
    Minv, Jw, H = np.empty((n, nv, nv)), np.empty((n, 6, nv)), np.empty((n, len(parents), 4, 4))
    for k in range(n):
        Minv[k], Jw[k], H[k] = _pinocchio_pass(robot, q[k], parents, lower)
    x, J = _site_jacobians(H, par, local, mask, Jw)  # (N,S,3), (N,S,3,nv)
    vel = (J @ dq[:, None, :, None])[..., 0]
    A = (J @ Minv[:, None]) @ np.swapaxes(J, -1, -2)
    world_axis = (H[:, par, :3, :3] @ axis)[..., 0]
    return x, vel, 0.5 * (A + np.swapaxes(A, -1, -2)), world_axis


def _approach(pos, vel, A, axis, nearest, radius):
    """Separation and the two contact models' quantities for each site and the person's nearest point.

    ``nearest`` (..., 3) is the person's nearest point to each site ``pos`` (..., 3); ``axis`` (..., 3) the
    unit link axis (zeros for a sphere site). Returns, with ``n`` the unit vector from the site to the
    person:

    ``distance``
        ``|nearest - pos|`` minus the impactor ``radius``, >= 0 [m];
    ``closing``
        ``n . v``, the rate at which the separation shrinks;
    ``inv_n``
        ``n^T A n``, the inverse effective mass along ``n`` [1/kg] (point model);
    ``normal``, ``inv_u``
        the speed ``u . v`` and inverse mass ``u^T A u`` along the planner's collision normal for a link,
        ``u`` = ``n`` projected across the link axis (as ``mode="fixed"``; ``u = n`` for a sphere site).
        Along the axis (no projection) the radial speed ``|P v|`` and an infinite mass (``inv_u = 0``).

    Inside a zone (``|nearest - pos| < _TINY``): closing speed ``|v|`` and the smallest inverse mass over
    all directions (``lambda_min(A)``), which bound both models (``normal`` is then -1: not used)."""
    diff = nearest - pos
    dist = np.sqrt(np.sum(diff * diff, axis=-1))
    inside = dist < _TINY
    n = diff / np.where(inside, 1.0, dist)[..., None]
    closing = np.sum(n * vel, axis=-1)
    An = (A @ n[..., None])[..., 0]
    inv_n = np.sum(n * An, axis=-1)
    na, av = np.sum(n * axis, axis=-1), np.sum(axis * vel, axis=-1)
    aAn, aAa = np.sum(axis * An, axis=-1), np.sum(axis * (A @ axis[..., None])[..., 0], axis=-1)
    has_axis = np.sum(axis * axis, axis=-1) > 0.5
    s2 = 1.0 - na * na
    ok = has_axis & (s2 > 1e-12) & ~inside
    along = has_axis & ~ok & ~inside
    safe = np.where(ok, s2, 1.0)
    radial = np.sqrt(np.maximum(np.sum(vel * vel, axis=-1) - av * av, 0.0))
    normal = np.where(ok, (closing - na * av) / np.sqrt(safe), np.where(along, radial, closing))
    inv_u = np.where(ok, (inv_n - 2.0 * na * aAn + na * na * aAa) / safe, np.where(along, 0.0, inv_n))
    if inside.any():
        closing = np.where(inside, np.linalg.norm(vel, axis=-1), closing)
        inv_n = inv_n.copy()
        inv_n[inside] = np.linalg.eigvalsh(A[inside])[..., 0]
        normal = np.where(inside, -1.0, normal)
    return {"distance": np.maximum(dist - radius, 0.0), "closing": closing, "inv_n": np.maximum(inv_n, 0.0),
            "inv_u": np.maximum(inv_u, 0.0), "normal": normal}


def _pfl_closing(pairs: _Pairs, ap: dict):
    """The PFL-safe speed as a closing speed (..., S): the smaller of the point model (``n . v`` at most
    v_PFL(m along n)) and the link model (``u . v`` at most v_PFL(m along u), i.e. ``n . v`` at most
    v_PFL(u) (n . v)/(u . v)). Pairs that do not close in keep the point model's value."""
    vp_n = _pfl_speed(pairs, ap["inv_n"])
    vp_u = _pfl_speed(pairs, ap["inv_u"])
    normal, closing = ap["normal"], ap["closing"]
    valid = (normal > 0) & (closing > 0)
    c_u = np.where(valid, vp_u * closing / np.where(valid, normal, 1.0), np.inf)
    return np.minimum(vp_n, c_u)


def closing_state(robot, q, dq, zone, spec: SafetySpec, separation: SeparationModel | None = None):
    """Per configuration and site: separation, closing speed, v_PFL and v_allow for one zone.

    Parameters
    ----------
    robot : robots.Robot
    q : array_like (N, dof)
        Configurations [rad].
    dq : array_like (N, dof)
        Joint velocities [rad/s] (or path tangents dq/ds: closing speed then per unit sdot).
    zone : PointZone, BoxZone or CapsuleZone
    spec : SafetySpec
        Sites, contact, limit set; body regions from the zone (or the spec when the zone has none).
    separation : SeparationModel, optional

    Returns
    -------
    dict of ndarray (N, S)
        ``distance`` [m], ``closing_speed`` [m/s or per unit sdot], ``pfl_speed`` (the PFL-safe contact
        speed as a closing speed) [m/s], ``allowed_speed`` [m/s], ``inverse_mass`` along the approach
        [1/kg], ``normal_speed`` and ``inverse_mass_normal`` along the link collision normal, and
        ``sites`` (tuple).
    """
    m = _model(separation)
    q = _finite_array("q", q, (None, robot.nq))
    dq = _finite_array("dq", dq, (None, robot.nq))
    pairs = _pairs(robot, spec, zone.body_region)
    pos, vel, A, axis = _site_states(robot, q, dq, pairs.sites)
    ap = _approach(pos, vel, A, axis, zone.nearest(pos), pairs.radius)
    vp = _pfl_closing(pairs, ap)
    return {"sites": pairs.sites, "distance": ap["distance"], "closing_speed": ap["closing"], "pfl_speed": vp,
            "allowed_speed": _allowed(m, ap["distance"], vp), "inverse_mass": ap["inv_n"],
            "normal_speed": ap["normal"], "inverse_mass_normal": ap["inv_u"]}


# ------------------------------------------------------------------------------------------ online

@dataclass(frozen=True, eq=False)
class _OverridePlan:
    """Per (robot, spec) constants of :func:`speed_override` (computed once, cached)."""

    pairs: _Pairs
    parents: tuple          # supporting joints of the sites
    par: np.ndarray         # (S,) index into parents
    local: np.ndarray       # (S, 4, 1) homogeneous site points in the parent joint frames
    axis: np.ndarray        # (S, 3, 1) unit link axes in the parent joint frames (0: sphere site)
    point_axis: np.ndarray  # (S, 4, 2) [homogeneous point, axis with w = 0]: one product gives both in the world
    rows0: np.ndarray       # (S, 3, 6) [I, 0]: the site Jacobian rows before the -[x]x block
    mask: np.ndarray        # (S, 1, nv) joints that move each site
    two_e: np.ndarray       # (S, 1) 2 (1 - MARGIN) E* (one region per site) [J]
    two_e_mh: np.ndarray    # (S, 1) 2 (1 - MARGIN) E* / M_h [m^2/s^2]
    lower: tuple            # strict lower-triangle indices of M^-1
    one: np.ndarray         # (S, 1) ones
    two_e3: np.ndarray      # (S, 1, 1) two_e, to scale (S, 3, 3) matrices
    positive_pfl: bool      # every site's v_PFL > 0 in every direction (free body part: M_h finite)

    def two_radius_a(self, a, margin):
        """(S, 1) 2 a (radius + C + Z_d + Z_r): the gap is 2 a D = 2 a |p - x| - this."""
        return 2.0 * a * (self.pairs.radius[:, None] + margin)


_FI, _FJ = np.array([0, 1, 2, 0, 0, 1]), np.array([0, 1, 2, 1, 2, 2])  # point features p_i p_j


def _coefficients():
    """(30, 50) map from per-site ``g = (x, v, B, Bx, |x|^2, x.v, x^T B x, 1, a, Ba, a.x, (Ba).x)`` to the
    coefficients of five forms in the point p over its features ``(p_i p_j for ij = 00, 11, 22, 01, 02, 12;
    p_0, p_1, p_2; 1)``: ``|p - x|^2``, ``(p - x).v``, ``(p - x)^T B (p - x)`` (B symmetric),
    ``a.(p - x)`` and ``(B a).(p - x)``."""
    W = np.zeros((30, 5, 10))
    X, V, B, BX, XX, XV, XBX, ONE, AX_, BA, AXX, BAX = 0, 3, 6, 15, 18, 19, 20, 21, 22, 25, 28, 29
    W[ONE, 0, 0:3] = 1.0                      # |p|^2 - 2 x.p + |x|^2
    W[XX, 0, 9] = 1.0
    for k in range(3):
        W[X + k, 0, 6 + k] = -2.0
        W[V + k, 1, 6 + k] = 1.0              # v.p - x.v
        W[BX + k, 2, 6 + k] = -2.0            # p^T B p - 2 (B x).p + x^T B x
        W[AX_ + k, 3, 6 + k] = 1.0            # a.p - a.x
        W[BA + k, 4, 6 + k] = 1.0             # (B a).p - (B a).x
    W[XV, 1, 9] = -1.0
    for f, (i, j) in enumerate(zip(_FI, _FJ)):
        W[B + 3 * i + j, 2, f] = 1.0 if i == j else 2.0
    W[XBX, 2, 9] = 1.0
    W[AXX, 3, 9] = -1.0
    W[BAX, 4, 9] = -1.0
    return W.reshape(30, 50)


_COEF = _coefficients()
_SCALAR_ROWS = np.r_[0:3, 3:6, 15:18, 22:25, 25:28]  # x, v, B x, a, B a in g
_SCALARS = np.array([18, 19, 20, 28, 29])           # their dot products with x


def _plan(robot, spec) -> _OverridePlan:
    pairs = _pairs(robot, spec)
    parents, par, local, axis, mask = _layout(robot, pairs.sites)
    n = len(pairs.sites)
    rows0 = np.zeros((n, 3, 6))
    rows0[:, :, :3] = np.eye(3)
    one = pairs.energy.shape[1] == 1
    two_e = 2.0 * pairs.energy[:, :1] if one else None
    two_e_mh = two_e * pairs.inv_human_mass[:, :1] if one else None
    point_axis = np.concatenate([local, np.concatenate([axis, np.zeros((n, 1, 1))], axis=1)], axis=2)
    return _OverridePlan(pairs, tuple(parents), par, local, axis, point_axis, rows0, mask[:, None, :],
                         two_e, two_e_mh, np.tril_indices(robot.model.nv, -1), np.ones((n, 1)),
                         None if two_e is None else two_e[:, :, None],
                         bool(one and np.all(two_e_mh > 0)))


@lru_cache(maxsize=32)
def _cached_plan(robot, spec):
    return _plan(robot, spec)


def _check_robot_state(robot, q, qd, human_points):
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    h = np.asarray(human_points, dtype=float)
    if q.shape != (robot.nq,) or qd.shape != (robot.nq,):
        raise ValueError(f"q and qd must have shape ({robot.nq},), got {q.shape} and {qd.shape}")
    if h.ndim == 1 and h.size == 3:
        h = h[None, :]
    if h.ndim != 2 or h.shape[1] != 3:
        raise ValueError(f"human_points must have shape (P, 3) [m], got shape {h.shape}")
    if not math.isfinite(q.sum() + qd.sum() + h.sum()):  # one cheap test; the loop names the bad value
        for name, arr in (("q", q), ("qd", qd), ("human_points", h)):
            if not np.isfinite(arr).all():
                idx = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
                raise ValueError(f"{name} must be finite, got {float(arr[idx])!r} at index {idx}")
    return q, qd, h


def speed_override(robot, q, qd, human_points, spec: SafetySpec, separation: SeparationModel | None = None,
                   *, pfl: bool = True) -> float:
    """Speed-override factor in [0, 1] for a scaled trajectory controller.

    The largest ``k <= 1`` such that, moving at ``k qd``, every site's closing speed towards every
    human point is at most ``v_allow(d)`` (:func:`allowed_speed`, with the site's PFL-safe speed along
    that direction: site and point as in the module docstring). 1 when no site closes in on anyone
    faster than allowed (or there are no points). One pinocchio pass (``computeMinverse``,
    ``computeJointJacobians``) per call, then numpy over sites x points; the spec is resolved once per
    (robot, spec) and cached.

    Parameters
    ----------
    robot : robots.Robot
    q, qd : array_like (dof,)
        Joint positions [rad] and velocities [rad/s] of the nominal trajectory now.
    human_points : array_like (P, 3)
        Measured points of the person [m] in the world frame (P may be 0).
    spec : SafetySpec
        Sites, body regions (the regions every point may expose), contact and limit set.
    separation : SeparationModel, optional
        Default :data:`DEFAULT_SEPARATION`.
    pfl : bool
        False: pure SSM, ``v_PFL = 0`` (stop before contact).

    Returns
    -------
    float
        k in [0, 1].
    """
    m = DEFAULT_SEPARATION if separation is None else _model(separation)
    q, qd, h = _check_robot_state(robot, q, qd, human_points)
    if not isinstance(spec, SafetySpec):
        raise ValueError(f"spec must be a planner.SafetySpec, got {type(spec).__name__}")
    try:
        plan = _cached_plan(robot, spec)
    except TypeError:  # an unhashable spec (e.g. a list of regions): no cache
        plan = _plan(robot, spec)
    if h.shape[0] == 0:
        return 1.0
    Minv, Jw, H = _pinocchio_pass(robot, q, plan.parents, plan.lower)
    XA = (H[plan.par] @ plan.point_axis)[:, :3]                   # (S,3,2) site points and world link axes
    x, ax = XA[..., 0], XA[..., 1]
    rows = plan.rows0.copy()
    rows.reshape(-1, 18)[:, _SKEW_FLAT] = x[:, _SKEW_COLS] * _SKEW_SIGN
    J = (rows @ Jw) * plan.mask                                   # (S,3,nv) = (J_lin - [x]x J_ang) diag(mask)
    v = J @ qd                                                    # (S,3) site velocities
    A = (J @ Minv) @ J.transpose(0, 2, 1)                         # (S,3,3) J M^-1 J^T
    # every (site, point) quantity below is a linear or quadratic form in the point p: one (5S x 10) @ (10 x P)
    # product gives them for all pairs, from the features (p_i p_j, p_i, 1) of the points and per-site
    # coefficients linear in g (matrix _COEF); B = 2 E* A when each site has one body region (then B-forms
    # are v_PFL^2 terms directly), else A
    n_s = x.shape[0]
    hT = h.T
    F = np.concatenate([hT[_FI] * hT[_FJ], hT, np.ones((1, h.shape[0]))])       # (10,P)
    B = A * plan.two_e3 if plan.two_e is not None else A
    BXA = B @ XA                                                                # (S,3,2): B x, B a
    Bx, Ba = BXA[..., 0], BXA[..., 1]
    g = np.empty((n_s, 30))
    g[:, 0:3], g[:, 3:6], g[:, 6:15], g[:, 15:18], g[:, 21] = x, v, B.reshape(n_s, 9), Bx, 1.0
    g[:, 22:25], g[:, 25:28] = ax, Ba
    # |x|^2, x.v, x^T B x, a.x, (B a).x from the entries just written
    g[:, _SCALARS] = (g[:, _SCALAR_ROWS].reshape(n_s, 5, 3) @ x[:, :, None])[..., 0]
    coef = (g @ _COEF).reshape(n_s, 5, 10).transpose(1, 0, 2).reshape(5 * n_s, 10)  # form-major rows
    d2, dv, dBd, da, daB = (coef @ F).reshape(5, n_s, -1)                        # each (S,P), contiguous
    if d2.min() < _NEAR * _NEAR:  # a point on (or within 0.1 mm of) a site: exact, slower path
        shape = (n_s, h.shape[0], 3)
        ap = _approach(np.broadcast_to(x[:, None], shape), np.broadcast_to(v[:, None], shape),
                       np.broadcast_to(A[:, None], shape + (3,)), np.broadcast_to(ax[:, None], shape),
                       np.broadcast_to(h[None], shape), plan.pairs.radius[:, None])
        dist, closing = ap["distance"] + plan.pairs.radius[:, None], ap["closing"]  # radius taken off below
        vp = _pfl_closing(plan.pairs, {k: val.T for k, val in ap.items()}).T if pfl else 0.0  # sites last
    else:
        dist = np.sqrt(d2)
        closing = dv / dist                                          # n . v
        if pfl:
            # link model: u = n projected across the axis; with s = a.(p - x), w = |P(p - x)|^2 = d^2 - s^2:
            # u.v = nn/sqrt(w), nn = v.(p - x) - s a.v; u^T B u = ((p-x)^T B (p-x) - 2 s a^T B (p-x) + s^2 a^T B a)/w;
            # its closing-speed limit squared is v_PFL(u)^2 (c / u.v)^2 = v_PFL(u)^2 c^2 w / nn^2
            av = (ax * v).sum(axis=1)[:, None]
            aBa = (ax * Ba).sum(axis=1)[:, None]
            w = np.maximum(d2 - da * da, 1e-30)
            nn = np.maximum(dv - da * av, 0.0)                       # (u . v) sqrt(w), 0 where u . v <= 0
            c2 = closing * closing
            if plan.two_e is not None:
                vn2 = dBd / d2 + plan.two_e_mh                      # v_PFL(n)^2
                vu2 = (dBd - da * (2.0 * daB - da * aBa)) / w + plan.two_e_mh
            else:
                vn2 = _pfl_speed(plan.pairs, np.maximum(dBd / d2, 0.0).T).T ** 2
                vu2 = _pfl_speed(plan.pairs, np.maximum((dBd - da * (2.0 * daB - da * aBa)) / w, 0.0).T).T ** 2
            with np.errstate(divide="ignore", invalid="ignore"):
                cu2 = vu2 * c2 * w / (nn * nn)                       # inf where u . v <= 0: no link limit
            # fmin: 0/0 (not closing in, c = u . v = 0) leaves the point model; pairs that do not close in
            # (dv <= 0) cannot bind whatever their v_PFL
            vp2 = np.fmin(vn2, cu2)
            vp = np.sqrt(vp2 if plan.positive_pfl else np.maximum(vp2, 0.0))
        else:
            vp = 0.0
    if m.stopping is None:
        # v_allow = max(v_PFL, sqrt(b^2 + K) - b), b^2 + K = (v_PFL + v_h)^2 + a^2 T_r^2 + 2 a D (module docstring)
        a, vh, tr = m.deceleration, m.human_speed, m.reaction_time
        b = a * tr + vh
        base = (a * tr) ** 2
        # 2 a D + a^2 T_r^2 = max(2 a |p - x| - 2 a (radius + margin), 0) + a^2 T_r^2
        gap_base = np.maximum((2.0 * a) * dist + (base - plan.two_radius_a(a, m.margin)), base)
        va = np.maximum(vp, np.sqrt((vp + vh) ** 2 + gap_base) - b)
    else:
        va = _allowed(m, np.maximum(dist - plan.pairs.radius[:, None], 0.0), np.broadcast_to(vp, dist.shape))
    if not (pfl and plan.positive_pfl):  # v_allow may be 0 (no PFL, or a clamped contact): no 0/0
        va = np.maximum(va, 1e-300)
    worst = (closing / va).max()                                    # largest closing speed / v_allow
    if worst <= 1.0:
        return 1.0
    return 0.0 if worst > 1e200 else float(1.0 / worst)


# ----------------------------------------------------------------------------------------- offline

@dataclass(frozen=True)
class ZoneReport:
    """Certificate entry of one (site, zone) pair.

    Attributes
    ----------
    site, zone : str
    speed_ratio : float
        Worst closing speed / v_allow(d) over the dense samples (<= 1 passes; 0 if never closing).
    worst_time, worst_gamma : float
        Time [s] and normalised path position of that sample.
    worst_distance, worst_closing_speed, worst_allowed_speed, worst_pfl_speed : float
        Separation [m], closing speed [m/s], v_allow [m/s] and v_PFL [m/s] there.
    min_distance : float
        Smallest separation along the motion [m].
    contact_speed : float
        Largest speed [m/s] at which the site would reach the person if it braked as modelled.
    force_ratio, pressure_ratio : float
        Worst exact peak force / limit and pressure / limit of those contacts (:func:`vsensor.peak`),
        over the exposed body regions; 0 with ``pfl=False`` (no contact allowed: the speed ratio is the check).
    passed : bool
    """

    site: str
    zone: str
    speed_ratio: float
    worst_time: float
    worst_gamma: float
    worst_distance: float
    worst_closing_speed: float
    worst_allowed_speed: float
    worst_pfl_speed: float
    min_distance: float
    contact_speed: float
    force_ratio: float
    pressure_ratio: float
    passed: bool


@dataclass(frozen=True)
class SSMCertificate:
    """Dense re-check of a trajectory against speed and separation (and PFL at contact).

    Attributes
    ----------
    passed : bool
    reports : tuple of ZoneReport
        One per (site, zone).
    samples : int
        Number of time samples checked.
    settings : dict
        Separation model, PFL on/off, tolerance, sampling, spec.
    """

    passed: bool
    reports: tuple
    samples: int
    settings: dict = field(default_factory=dict)

    def worst(self) -> ZoneReport:
        """The entry with the largest speed ratio."""
        return max(self.reports, key=lambda r: r.speed_ratio)


@dataclass(frozen=True)
class SSMRetimeResult:
    """Output of :func:`retime` (the attributes of :class:`planner.RetimeResult` that apply).

    Attributes
    ----------
    trajectory : Trajectory
    certificate : SSMCertificate
    duration, kinematic_duration : float
        Safe and kinematic-only time-optimal durations [s].
    kinematic_trajectory : Trajectory
    iterations : int
    x_upper : ndarray (gridpoints,)
        Final bound on sdot^2 at the grid points.
    zones : tuple
    separation : SeparationModel
    """

    trajectory: Trajectory
    certificate: SSMCertificate
    duration: float
    kinematic_duration: float
    kinematic_trajectory: Trajectory
    iterations: int
    x_upper: np.ndarray
    zones: tuple = ()
    separation: SeparationModel = DEFAULT_SEPARATION

    @property
    def cycle_time_loss(self) -> float:
        """``duration / kinematic_duration - 1``."""
        return self.duration / self.kinematic_duration - 1.0


#: Relative tolerance of the dense speed check (round-off of the closed form).
SPEED_TOLERANCE = 1e-9


def _zones(zones):
    if isinstance(zones, ZONES):
        zones = (zones,)
    zones = tuple(zones)
    if not zones:
        raise ValueError("zones must hold at least one PointZone, BoxZone or CapsuleZone")
    for z in zones:
        if not isinstance(z, ZONES):
            raise ValueError(f"zones must be PointZone, BoxZone or CapsuleZone objects, got {z!r}")
    names = [z.name for z in zones]
    if len(set(names)) != len(names):
        names = [f"{z.name}#{i}" for i, z in enumerate(zones)]
    return zones, tuple(names)


def _evaluate(robot, q, dq, spec, zones, m, pfl):
    """Per zone: (pairs, approach quantities (:func:`_approach`), v_PFL as a closing speed, v_allow), (N, S)."""
    out = []
    cache = {}
    for z in zones:
        pairs = _pairs(robot, spec, z.body_region)
        key = pairs.sites
        if key not in cache:
            cache[key] = _site_states(robot, q, dq, pairs.sites)
        pos, vel, A, axis = cache[key]
        ap = _approach(pos, vel, A, axis, z.nearest(pos), pairs.radius)
        vp = _pfl_closing(pairs, ap) if pfl else np.zeros_like(ap["distance"])
        out.append((pairs, ap, vp, _allowed(m, ap["distance"], vp)))
    return out


def certify(robot, trajectory: Trajectory, spec: SafetySpec, zones, separation: SeparationModel | None = None, *,
            pfl: bool = True, samples_per_interval: int = 10, rate: float = 1000.0):
    """Dense check of a timed trajectory against speed and separation monitoring (+ PFL at contact).

    At every sample (:func:`planner.sample_times`), site and zone: closing speed <= v_allow(d) (relative
    tolerance :data:`SPEED_TOLERANCE`), and the contact the braking model predicts
    (:func:`contact_speed`) within the ISO/TS 15066 limits by the exact :func:`vsensor.peak`.

    Returns
    -------
    certificate : SSMCertificate
    violations : ndarray (k, 2)
        Grid intervals with a sample over v_allow and the worst (closing / v_allow) there.
    """
    m = _model(separation)
    zones, names = _zones(zones)
    t = sample_times(trajectory, samples_per_interval, rate)
    s, sd, _ = trajectory.path_state(t)
    q, qd = trajectory.path(s), trajectory.path(s, 1) * sd[:, None]
    s0, s1 = trajectory.gridpoints[0], trajectory.gridpoints[-1]
    gamma = (s - s0) / (s1 - s0)
    interval = np.clip(np.searchsorted(trajectory.gridpoints, s, side="right") - 1, 0, trajectory.times.size - 2)
    worst_interval = np.zeros(trajectory.times.size - 1)
    reports = []
    for z, name, (pairs, ap, vp, va) in zip(zones, names, _evaluate(robot, q, qd, spec, zones, m, pfl)):
        dist, closing = ap["distance"], ap["closing"]
        c = np.maximum(closing, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(c > 0, c / np.where(va > 0, va, 0.0), 0.0)
        ratio = np.nan_to_num(ratio, nan=0.0, posinf=np.inf)
        over = ratio > 1.0 + SPEED_TOLERANCE
        if over.any():
            np.maximum.at(worst_interval, interval[over.any(axis=1)], np.max(np.where(over, ratio, 0.0), axis=1)[over.any(axis=1)])
        vc = contact_speed(c, dist, m)
        # the same contact seen by the link model: speed along u scales with the closing speed
        with np.errstate(divide="ignore", invalid="ignore"):
            vc_u = np.where((ap["normal"] > 0) & (c > 0), vc * ap["normal"] / np.where(c > 0, c, 1.0), 0.0)
        for j, site in enumerate(pairs.sites):
            i = int(np.argmax(ratio[:, j]))
            f_ratio = p_ratio = 0.0
            if pfl:
                for hz in pairs.hazards[j]:
                    for inv, speed in ((ap["inv_n"], vc), (ap["inv_u"], vc_u)):
                        res = vs.peak(hz.contact, 1.0 / np.maximum(inv[:, j], 1e-300), hz.human_mass, speed[:, j])
                        f_ratio = max(f_ratio, float(np.max(np.asarray(res.force) / hz.force_limit)))
                        p_ratio = max(p_ratio, float(np.max(np.asarray(res.pressure) / hz.pressure_limit)))
            ok = (not over[:, j].any()) and f_ratio <= 1.0 and p_ratio <= 1.0
            reports.append(ZoneReport(site=site, zone=name, speed_ratio=float(ratio[i, j]), worst_time=float(t[i]),
                                      worst_gamma=float(gamma[i]), worst_distance=float(dist[i, j]),
                                      worst_closing_speed=float(c[i, j]), worst_allowed_speed=float(va[i, j]),
                                      worst_pfl_speed=float(vp[i, j]), min_distance=float(np.min(dist[:, j])),
                                      contact_speed=float(np.max(vc[:, j])), force_ratio=f_ratio,
                                      pressure_ratio=p_ratio, passed=bool(ok)))
    settings = {"separation": m.summary(), "pfl": bool(pfl), "speed_tolerance": SPEED_TOLERANCE,
                "samples_per_interval": samples_per_interval, "rate_hz": rate, "contact": spec.contact,
                "limits": spec.limit_set, "robot": robot.name, "energy_margin": MARGIN,
                "direction": "site to nearest zone point; inside a zone: whole speed, largest effective mass",
                "solver": "vsensor.peak energy method (exact, undamped)"}
    cert = SSMCertificate(passed=all(r.passed for r in reports), reports=tuple(reports), samples=int(t.size),
                          settings=settings)
    bad = np.nonzero(worst_interval > 0)[0]
    return cert, np.column_stack([bad, worst_interval[bad]])


def retime(robot, waypoints, spec: SafetySpec, zones, *, separation: SeparationModel | None = None, pfl: bool = True,
           times=None, gridpoints: int = 1000, velocity_limit=None, acceleration_limit=None, torque_limit=None,
           samples_per_interval: int = 10, rate: float = 1000.0, max_iterations: int = 20) -> SSMRetimeResult:
    """Fastest motion along the path that keeps every site within v_allow of every human zone.

    At each grid point, per site and zone, ``sdot^2 <= (1 - MARGIN) (v_allow(d) / c)^2`` with ``c`` the
    closing speed per unit ``sdot`` (only where ``c > 0``); TOPP-RA with the joint limits; then the
    dense :func:`certify`. Where a sample exceeds ``v_allow``, the bound is tightened on that grid
    interval and TOPP-RA runs again (as :func:`planner.retime`). Motion away from every zone is not
    limited (no PFL bound without distance credit: use :func:`planner.retime` for PFL alone).

    Parameters
    ----------
    robot : robots.Robot
    waypoints : array_like (M, dof), toppra path, or callable q(s)
    spec : SafetySpec
        Sites, contact and limit set; body regions of zones without their own.
    zones : zone or sequence of PointZone, BoxZone, CapsuleZone
    separation : SeparationModel, optional
        Default :data:`DEFAULT_SEPARATION`.
    pfl : bool
        True (default): combined SSM + PFL. False: SSM only (``v_PFL = 0``, stop before contact).
    times, gridpoints, velocity_limit, acceleration_limit, torque_limit, samples_per_interval, rate, max_iterations
        As in :func:`planner.retime`.

    Returns
    -------
    SSMRetimeResult
    """
    m = _model(separation)
    zones, _ = _zones(zones)
    if not isinstance(spec, SafetySpec):
        raise ValueError(f"spec must be a planner.SafetySpec, got {type(spec).__name__}")
    if not isinstance(gridpoints, (int, np.integer)) or gridpoints < 3:
        raise ValueError(f"gridpoints must be an integer >= 3, got {gridpoints!r}")
    if not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
        raise ValueError(f"max_iterations must be an integer >= 1, got {max_iterations!r}")
    path = as_path(waypoints, robot.nq, times)
    s0, s1 = path.path_interval
    grid = np.linspace(s0, s1, gridpoints)
    kinematic = _kinematic_constraints(robot, velocity_limit, acceleration_limit, torque_limit)
    sd_kin = _solve(kinematic, path, grid)
    if sd_kin is None:
        raise ValueError("the path cannot be timed even with the joint limits alone: toppra found no solution")
    kinematic_trajectory = Trajectory.from_sdot(path, grid, sd_kin)
    q, dq = path(grid), path(grid, 1)
    x_upper = np.full(grid.size, np.inf)
    where = [None] * grid.size
    for z, (pairs, ap, vp, va) in zip(zones, _evaluate(robot, q, dq, spec, zones, m, pfl)):
        dist, closing = ap["distance"], ap["closing"]
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = np.where(closing > 0, (1.0 - MARGIN) * (va / np.where(closing > 0, closing, 1.0)) ** 2, np.inf)
        j = np.argmin(bound, axis=1)
        b = bound[np.arange(grid.size), j]
        tighter = b < x_upper
        for i in np.nonzero(tighter)[0]:
            where[i] = (pairs.sites[j[i]], z.name, float(dist[i, j[i]]))
        x_upper = np.minimum(x_upper, b)
    vel = robot.velocity_limit if velocity_limit is None else np.broadcast_to(velocity_limit, (robot.nq,))
    with np.errstate(divide="ignore"):
        x_vel = np.min(vel[None, :] ** 2 / np.maximum(dq * dq, 1e-300), axis=1)
    x_upper = np.minimum(x_upper, np.minimum(2.0 * x_vel, 1e8))
    for iteration in range(1, max_iterations + 1):
        sd = _solve(kinematic + [_SafetyBound(x_upper)], path, grid)
        if sd is None:
            i = int(np.argmin(x_upper[1:-1])) + 1
            site, zone, d = where[i] or ("?", "?", float("nan"))
            raise ValueError(
                f"cannot certify: at gamma = {(grid[i] - s0) / (s1 - s0):.3f} site {site!r} is {d:.3f} m from zone "
                f"{zone!r} and may close in at sdot^2 <= {x_upper[i]:.3g} only; no motion along the path meets that "
                f"with the joint limits" + ("" if pfl else " (SSM only: the robot must stop inside the protective "
                                                           "distance)"))
        stuck = (sd[:-1] + sd[1:]) <= 0
        if stuck.any():
            i = int(np.argmax(stuck))
            site, zone, d = where[i] or where[i + 1] or ("?", "?", float("nan"))
            raise ValueError(
                f"cannot certify: the robot must stand still at gamma = {(grid[i] - s0) / (s1 - s0):.3f}, where site "
                f"{site!r} is {d:.3f} m from zone {zone!r} and moving on closes in on it"
                + ("" if pfl else " (SSM only: no approach is allowed inside the protective distance)"))
        trajectory = Trajectory.from_sdot(path, grid, sd)
        cert, violations = certify(robot, trajectory, spec, zones, m, pfl=pfl,
                                   samples_per_interval=samples_per_interval, rate=rate)
        if cert.passed:
            return SSMRetimeResult(trajectory, cert, trajectory.duration, kinematic_trajectory.duration,
                                   kinematic_trajectory, iteration, x_upper, zones, m)
        if violations.size == 0:  # a PFL contact check failed with the speeds in bounds: cannot happen by design
            w = min(cert.reports, key=lambda r: r.passed)
            raise ValueError(f"cannot certify: site {w.site!r} near zone {w.zone!r} would reach the person at "
                             f"{w.contact_speed:.3g} m/s, {max(w.force_ratio, w.pressure_ratio):.4f} x its limit")
        for idx, ratio in violations:
            i = int(idx)
            for k in (i, i + 1):
                x_upper[k] = min(x_upper[k], sd[k] ** 2 / ratio ** 2 * (1.0 - MARGIN))
    w = cert.worst()
    raise ValueError(f"cannot certify after {max_iterations} tightenings: site {w.site!r} still closes in on zone "
                     f"{w.zone!r} at {w.speed_ratio:.6f} x v_allow at gamma = {w.worst_gamma:.3f}")
