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

Offline (:func:`retime`): at every TOPP-RA grid point, per site and zone, ``sdot^2 <= (1 - PLAN_MARGIN)
(v_allow(d) / c)^2`` with ``c`` the closing speed per unit ``sdot``; the result is re-checked densely (as
:func:`planner.certify`): closing speed ``<= v_allow(d)`` and, for the speed at which the robot would
reach the person if it braked as modelled (:func:`contact_speed`), the exact :func:`vsensor.peak`
force and pressure within the ISO/TS 15066 limits in both contact models; between the checked instants an upper
bound of ``c / v_allow`` holds (:mod:`.between`, from the site's speed, acceleration and reduced-mass bounds). Online (:func:`speed_override`): the largest factor
``k`` in [0, 1] such that ``k`` times every closing speed is at most ``v_allow(d)``.

Package layout: :mod:`.separation` (the model, its sourced defaults and closed forms), :mod:`.zones` (human
zones), :mod:`.approach` (site kinematics and the two contact models along the approach, :func:`closing_state`),
:mod:`.override` (online :func:`speed_override`), :mod:`.ramp` (:func:`ramp_override`, that override
ramped within the joint limits), :mod:`.replay` (a trajectory played through it), :mod:`.offline`
(:class:`ZoneConstraint`, the zones as a constraint of the retime engine, and :func:`retime`, :func:`certify`),
:mod:`.between` (the bound of the speed ratio between the checked instants).
"""

from .approach import closing_state
from .offline import PLAN_MARGIN, SPEED_TOLERANCE, ZoneConstraint, ZoneReport, certify, retime
from .override import speed_override
from .ramp import ramp_override
from .replay import Replay, replay
from .separation import (DECELERATION, DEFAULT_SEPARATION, HUMAN_SPEED, INTRUSION_DISTANCE, REACTION_TIME,
                         ROBOT_UNCERTAINTY, SENSOR_UNCERTAINTY, SeparationModel, StoppingData, allowed_speed,
                         contact_speed, intrusion_distance, protective_distance)
from .zones import BoxZone, CapsuleZone, PointZone

__all__ = ["BoxZone", "CapsuleZone", "DECELERATION", "DEFAULT_SEPARATION", "HUMAN_SPEED", "INTRUSION_DISTANCE",
           "PLAN_MARGIN", "REACTION_TIME", "ROBOT_UNCERTAINTY", "SENSOR_UNCERTAINTY", "PointZone", "Replay", "SPEED_TOLERANCE", "SeparationModel", "StoppingData", "ZoneConstraint", "ZoneReport", "allowed_speed", "certify", "closing_state",
           "contact_speed", "intrusion_distance", "protective_distance", "ramp_override", "replay", "retime", "speed_override"]
