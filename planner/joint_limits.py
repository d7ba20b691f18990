"""Joint position limits: a path or trajectory outside them is refused, never retimed or certified."""

from __future__ import annotations

import numpy as np

__all__ = ["check_position_limits"]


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
