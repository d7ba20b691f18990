"""The clause 5.5.4 separation model combined with PFL: the terms and their sourced defaults, the protective
separation distance, the closed-form allowed speed and the forward contact speed (see :mod:`planner.ssm`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import finite_array, nonnegative

__all__ = ["DECELERATION", "DEFAULT_SEPARATION", "HUMAN_SPEED", "INTRUSION_DISTANCE", "REACTION_TIME",
           "ROBOT_UNCERTAINTY", "SENSOR_UNCERTAINTY", "SeparationModel", "StoppingData", "allowed_speed",
           "contact_speed", "intrusion_distance", "protective_distance"]

#: Human approach speed [m/s] when it is not monitored: ISO/TS 15066:2016 clause 5.5.4, which takes it
#: from ISO 13855 (K = 1600 mm/s); see ../shared/iso15066-annex-a.md.
HUMAN_SPEED = 1.6

#: Reaction time [s]. ASSUMED. Shin et al. (Sensors 2019, Sec. 4.1, their ref. [23]) quote 0.08 to 0.68 s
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
    h = nonnegative("detection_height", detection_height)
    if h > 1.0:
        raise ValueError(f"detection_height must be <= 1 m (ISO 13855 clause 6.3), got {detection_height!r}")
    return max(1.2 - 0.4 * h, 0.85)


@dataclass(frozen=True)
class StoppingData:
    """Measured stopping performance of the robot: stopping time and distance against speed.

    Interpolated linearly between the measured speeds (a row ``(0, 0, 0)`` is added if missing); no
    speed above the largest measured one is ever allowed (no extrapolation). Braking from ``v`` down to
    the PFL-safe speed is the stop from ``v`` less the stop from the largest measured speed at or below
    the PFL-safe speed (a lower bound of what is subtracted), so measure at the speeds that matter.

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
        v = finite_array("StoppingData speed", self.speed, (None,))
        t = finite_array("StoppingData time", self.time, (None,))
        s = finite_array("StoppingData distance", self.distance, (None,))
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
            object.__setattr__(self, name, nonnegative(name, getattr(self, name)))
        object.__setattr__(self, "deceleration", nonnegative("deceleration", self.deceleration, positive=True))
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


def separation_model(separation) -> "SeparationModel":
    """``separation``, or :data:`DEFAULT_SEPARATION` for None; anything else is refused."""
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
    """Gap [m] closed by robot and person from now until the robot is down to ``vp``, for ``v >= vp``.

    Braking from ``v`` to ``vp`` is taken as the stop from ``v`` less the stop from ``vp``. With measured
    stopping data the subtracted stop is the table's value at the largest measured speed <= ``vp`` (the
    tables grow with speed, so that is a lower bound; interpolating it could over-estimate it between
    knots and so under-estimate the gap closed)."""
    vh, tr = m.human_speed, m.reaction_time
    if m.stopping is None:
        rest_distance, rest_time = m.stopping_distance(vp), m.stopping_time(vp)
    else:
        st = m.stopping
        below = np.clip(np.searchsorted(st.speed, vp, side="right") - 1, 0, st.speed.size - 1)
        rest_distance, rest_time = st.distance[below], st.time[below]
    return (v + vh) * tr + m.stopping_distance(v) - rest_distance + vh * (m.stopping_time(v) - rest_time)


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
    m = separation_model(separation)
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
    m = separation_model(separation)
    d = np.asarray(distance, dtype=float)
    if np.any(np.isnan(d)):
        raise ValueError(f"distance must not be NaN, got {distance!r}")
    if np.any(d < 0):
        raise ValueError(f"distance must be >= 0 [m], got {float(d[d < 0].flat[0])!r}")
    vp = _speeds("pfl_speed", pfl_speed)
    out = allowed_speed_of(m, d, vp)
    return float(out) if out.ndim == 0 else out


def allowed_speed_of(m: SeparationModel, d, vp):
    """:func:`allowed_speed` for a checked model ``m``, without input checks (arrays, broadcast) [m/s]."""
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
    m = separation_model(separation)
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
