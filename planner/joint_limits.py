"""The robot's joint limits: position limits refuse a path outside them (it is never retimed or certified);
velocity, acceleration and torque limits are a safety constraint checked at every dense sample."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .constraints import Check, GridBound

__all__ = ["JOINT_LIMIT_TOLERANCE", "JointLimitConstraint", "JointLimitReport", "check_position_limits", "limit_array"]


def check_position_limits(robot, q, gamma=None, *, times=None) -> None:
    """Raise ``ValueError`` if a configuration leaves the robot's joint position limits.

    Parameters
    ----------
    robot : robots.Robot
    q : ndarray (n, nq)
        Joint positions [rad, or m for a prismatic joint].
    gamma, times : ndarray (n,), optional
        Normalised path position or time [s] of each row, named in the message (else the row index).
    """
    lim = robot.position_limits
    bad = (q < lim[:, 0] - 1e-9) | (q > lim[:, 1] + 1e-9)
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        where = (f"at gamma = {gamma[i]:.4f}" if gamma is not None else
                 f"at t = {times[i]:.4g} s" if times is not None else f"in sample {i}")
        raise ValueError(f"the path leaves the position limits of joint {robot.joint_names[j]!r}: {q[i, j]:.6g} "
                         f"{where}, limits [{lim[j, 0]:.6g}, {lim[j, 1]:.6g}]")


@dataclass(frozen=True)
class JointLimitReport:
    """Certificate entry of one robot limit (joint velocity, acceleration or torque) over the dense samples.

    Attributes
    ----------
    limit : {"velocity", "acceleration", "torque"}
    joint : str
        The joint of the worst sample.
    worst_ratio : float
        Largest ``|value| / limit`` over the joints and samples.
    worst_value, limit_value : float
        That joint's value there and its limit [rad/s, rad/s^2 or N m].
    worst_gamma, worst_time : float
        Normalised path position (or time fraction) and time [s] of the worst sample.
    passed : bool
        ``worst_ratio <= 1 + JOINT_LIMIT_TOLERANCE``.
    """

    limit: str
    joint: str
    worst_ratio: float
    worst_value: float
    limit_value: float
    worst_gamma: float
    worst_time: float
    passed: bool
    kind: ClassVar[str] = "joint_limits"

    @property
    def ratio(self) -> float:
        """``worst_ratio``."""
        return self.worst_ratio

    def summary(self) -> str:
        """The worst sample in words."""
        return (f"joint {self.joint!r} reaches {self.worst_ratio:.6f} x its {self.limit} limit ({self.worst_value:.6g} "
                f"of {self.limit_value:.6g}) at gamma = {self.worst_gamma:.3f} (t = {self.worst_time:.3f} s)")


#: Relative tolerance of the dense joint-limit check (round-off of TOPP-RA's solution at the grid points).
JOINT_LIMIT_TOLERANCE = 1e-6


def limit_array(robot, name, value, default):
    """A joint limit per joint (nq,): ``value`` (one number or one per joint) or ``default``; every entry
    positive and finite, else ``ValueError`` naming ``name`` and the values."""
    try:
        arr = np.asarray(default if value is None else np.broadcast_to(np.asarray(value, float), (robot.nq,)), float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be one number or {robot.nq} numbers (one per joint), got {value!r}") from None
    if arr.shape != (robot.nq,) or not np.all(np.isfinite(arr) & (arr > 0)):
        raise ValueError(f"{name} must be positive and finite for every joint, got {np.asarray(arr).tolist()}")
    return arr


class JointLimitConstraint:
    """The robot's joint velocity, acceleration (and torque) limits at every checked sample.

    TOPP-RA keeps the joint limits at its grid points only: between them the path curvature ``q''(s)`` changes
    while ``sddot`` is constant, so ``qddot = q'' sdot^2 + q' sddot`` can exceed the limit there (and a
    controller then faults or deviates). This constraint checks every dense sample:

    * velocity ``|qdot_j| <= v_j``; ``qdot`` scales with ``sdot``, so a sample over it asks ``sdot^2`` to
      shrink by ``(|qdot_j| / v_j)^2``;
    * acceleration ``|qddot_j| <= a_j``; lowering ``sdot^2`` by a factor lowers both terms of ``qddot`` by it
      (``sddot = d(sdot^2)/ds / 2``) on an interval lowered as a whole, so the factor is ``|qddot_j| / a_j``;
    * torque ``|tau_j| <= tau_max_j`` with ``tau = rnea(q, qdot, qddot)`` (pinocchio), when a torque limit is
      given; the factor is the ratio (the velocity-dependent terms fall with ``sdot^2`` as well).

    At the grid points it adds no bound of its own: TOPP-RA's joint constraints are already there.

    Parameters
    ----------
    robot : robots.Robot
    velocity_limit, acceleration_limit : float or array_like (dof,), optional
        [rad/s], [rad/s^2]; default the robot's own.
    torque_limit : float or array_like (dof,), optional
        [N m]; default none (not checked).
    """

    kind = "joint_limits"
    joints = ()

    def __init__(self, robot, velocity_limit=None, acceleration_limit=None, torque_limit=None):
        self.robot = robot
        self.velocity_limit = limit_array(robot, "velocity_limit", velocity_limit, robot.velocity_limit)
        self.acceleration_limit = limit_array(robot, "acceleration_limit", acceleration_limit,
                                               robot.acceleration_limit)
        self.torque_limit = (None if torque_limit is None else
                             limit_array(robot, "torque_limit", torque_limit, None))

    def grid_bound(self, points):
        n = points.q.shape[0]
        return GridBound(np.full(n, np.inf), lambda i: "the joint limits")

    def _torque(self, q, qd, qdd):
        import pinocchio as pin

        model, data = self.robot.model, self.robot.model.createData()
        return np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, qdd)]).reshape(q.shape)

    def check(self, points):
        if points.ddq is None:
            raise ValueError("the joint-limit check needs the joint accelerations of the samples")
        names = self.robot.joint_names
        values = [("velocity", np.abs(points.dq), self.velocity_limit, 2.0),
                  ("acceleration", np.abs(points.ddq), self.acceleration_limit, 1.0)]
        if self.torque_limit is not None:
            values.append(("torque", np.abs(self._torque(points.q, points.dq, points.ddq)), self.torque_limit, 1.0))
        entries, factor = [], np.zeros(points.q.shape[0])
        for limit, value, lim, power in values:
            ratio = value / lim[None, :]
            ratio[~np.isfinite(ratio)] = np.inf  # a non-finite state is never taken as within the limits
            per = ratio.max(axis=1)
            over = per > 1.0 + JOINT_LIMIT_TOLERANCE
            factor[over] = np.maximum(factor[over], np.maximum(per[over], 1.0 + 1e-6) ** power)
            i, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            entries.append(JointLimitReport(limit, names[j], float(ratio[i, j]), float(value[i, j]), float(lim[j]),
                                            float(points.gamma[i]), float(points.time[i]), bool(not over.any())))
        return Check(tuple(entries), factor)

    def settings(self) -> dict:
        return {"velocity_limit": self.velocity_limit.tolist(), "acceleration_limit": self.acceleration_limit.tolist(),
                "torque_limit": None if self.torque_limit is None else self.torque_limit.tolist(),
                "tolerance": JOINT_LIMIT_TOLERANCE}
