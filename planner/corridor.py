"""The path corridor as a checked constraint: every sample within the path tolerance of the waypoints' polyline.

A retime with ``path_tolerance`` (:func:`planner.retime`) runs on a :func:`planner.blend.blended_path` and adds a
:class:`PathCorridor` to its constraints, so its certificate checks, at every dense sample it checks for the safety
limits (and the CLI's written samples at every stamp and 1 ms tick), the infinity-norm distance in joint space of
the configuration to the polyline through the waypoints (:class:`planner.blend.Polyline`, an upper bound
within ``tolerance / 200`` of the exact distance). The corridor does not limit the path speed: its grid
bound is ``inf``, and a sample outside it is a failure no slowing down removes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .blend import Polyline, check_tolerance
from .constraints import Check, GridBound, Points

__all__ = ["PathCorridor", "PathReport"]


@dataclass(frozen=True)
class PathReport:
    """The corridor entry of a certificate.

    Attributes
    ----------
    tolerance : float
        Path tolerance [rad] (infinity norm in joint space).
    max_deviation : float
        Largest distance [rad] of a checked sample's configuration to the waypoints' polyline (an upper bound).
    gamma, time : float
        Normalised path position and time [s] (``nan`` at grid points) of that sample.
    samples : int
        Samples checked.
    passed : bool
        ``max_deviation <= tolerance``.
    """

    kind: ClassVar[str] = "path"
    tolerance: float
    max_deviation: float
    gamma: float
    time: float
    samples: int
    passed: bool

    @property
    def ratio(self) -> float:
        """``max_deviation / tolerance``."""
        return self.max_deviation / self.tolerance

    def summary(self) -> str:
        """One line: the largest deviation against the tolerance, and where."""
        return (f"the path leaves the corridor of the waypoints' polyline by {self.max_deviation:.4g} rad (tolerance "
                f"{self.tolerance:.4g} rad) at gamma = {self.gamma:.3f}"
                + (f", t = {self.time:.3f} s" if np.isfinite(self.time) else ""))


class PathCorridor:
    """Every checked configuration within ``tolerance`` [rad] of the polyline through ``waypoints`` (M, dof).

    Parameters
    ----------
    robot : robots.Robot
        The robot whose configurations are checked (dof = ``robot.nq``).
    waypoints : array_like, shape (M, dof)
        The polyline's vertices [rad].
    tolerance : float
        Path tolerance [rad], > 0.
    path : planner.blend.BlendedPath, optional
        The path built for it, described in the certificate's settings.
    """

    kind = "path"
    joints = ()

    def __init__(self, robot, waypoints, tolerance, path=None):
        self.waypoints = np.array(waypoints, float)
        if self.waypoints.ndim != 2 or self.waypoints.shape[1] != robot.nq or self.waypoints.shape[0] < 2:
            raise ValueError(f"waypoints must have shape (M >= 2, {robot.nq}), got {self.waypoints.shape}")
        self.tolerance = check_tolerance(tolerance)
        self.path = path
        self.robot = robot
        self._polyline = Polyline(self.waypoints, resolution=self.tolerance / 100.0)

    def deviation(self, q) -> np.ndarray:
        """Distance [rad] (n,) of configurations ``q`` (n, dof) to the polyline: an upper bound, within
        ``tolerance / 200`` of the exact distance, exact (:func:`planner.blend.segment_distance` to the nearest
        segments) for those within ``tolerance / 100`` of the largest."""
        return self._polyline.deviation(q, exact_within=self.tolerance / 100.0)

    def grid_bound(self, points: Points) -> GridBound:
        return GridBound(np.full(points.q.shape[0], np.inf), lambda i: "nothing limits the speed for the corridor")

    def check(self, points: Points) -> Check:
        d = self.deviation(points.q)
        k = int(np.argmax(d))
        t = float(points.time[k]) if points.time is not None else float("nan")
        entry = PathReport(self.tolerance, float(d[k]), float(points.gamma[k]), t, int(d.size),
                           bool(d[k] <= self.tolerance))
        return Check((entry,), np.zeros(d.size))

    def settings(self) -> dict:
        out = {"tolerance_rad": self.tolerance, "waypoints": self.waypoints.tolist(),
               "distance": "infinity norm in joint space to the polyline through the waypoints; an upper bound, "
                           "within tolerance / 200 of the exact distance"}
        if self.path is not None:
            out["path"] = self.path.describe()
        return out
