"""The safety constraints of a retime: what every constraint gives the engine, and where it is evaluated.

A safety constraint limits the path speed ``sdot`` along a geometric path ``q(s)``. The retime engine
(:func:`planner.retime`) asks each constraint for three things:

(a) **its bound at the grid points** (:meth:`SafetyConstraint.grid_bound`): an upper bound ``x_upper_i`` on
    ``x_i = sdot_i^2`` at every TOPP-RA grid point ``s_i``, from the configurations ``q(s_i)`` and the tangents
    ``dq/ds(s_i)``; ``inf`` where the constraint does not limit the motion. TOPP-RA receives the smallest bound
    over all constraints (:class:`planner.SdotBound`);
(b) **its exact check of timed samples** (:meth:`SafetyConstraint.check`): at the dense samples of the
    retimed trajectory (configurations and joint velocities), the report entries of the certificate and, per
    sample, the factor ``f >= 1`` by which ``sdot^2`` must shrink there for the sample to pass (0 where it
    passes);
(c) **how a violation tightens the bound**: the engine lowers the bound at both grid points of every grid
    interval holding a violating sample to ``sdot_i^2 / f (1 - MARGIN)``, with ``f`` the interval's largest
    factor, and runs TOPP-RA again. For a limit on an energy ``E proportional to sdot^2`` the factor is
    ``E / E_max``; for a limit on a speed ``v proportional to sdot``, ``(v / v_max)^2``.

The grid bound holds exactly at the grid points only; the dense check is what the certificate promises.

Every constraint is evaluated at :class:`Points`: the grid points (``dq`` the tangents dq/ds, so every speed
is per unit ``sdot``) or the dense samples (``dq`` the joint velocities [rad/s]). Its pinocchio pass
(``M^-1``, joint Jacobians and placements, :func:`robots.joint_states`) is computed once per configuration
and shared by every constraint and contact site; the grid points' pass is reused by the dense samples that
fall on them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

__all__ = ["MARGIN", "Check", "GridBound", "Points", "SafetyConstraint", "interval_factor"]

#: Relative margin of every grid bound and tightening: ``x <= (1 - MARGIN) x_limit``, so that round-off of
#: tables and closed forms can never tip a sample over its limit.
MARGIN = 1e-4


@dataclass(frozen=True, eq=False)
class Points:
    """Configurations at which the safety constraints are evaluated.

    Attributes
    ----------
    q : ndarray (n, nq)
        Joint positions [rad].
    dq : ndarray (n, nq)
        Tangents dq/ds at grid points (speeds then per unit ``sdot``), joint velocities [rad/s] at samples.
    gamma : ndarray (n,)
        Normalised path position in [0, 1].
    time : ndarray (n,) or None
        Sample times [s]; None at the grid points.
    states : robots.JointStates
        The shared pinocchio pass at ``q``.
    ddq : ndarray (n, nq) or None
        Joint accelerations [rad/s^2] at samples; None at the grid points.
    pieces : planner.pieces.TimedPieces or None
        The timed trajectory between the samples, as polynomial pieces, when it is known: a constraint that can
        bound it over every instant does so (the joint limits); None at the grid points.
    intervals : ndarray (n - 1,) of bool or None
        Which consecutive samples are the ends of an interval of the trajectory to bound between (the engine's
        halving checks runs of intervals together; the step from one run to the next is none). None: every pair.
    """

    q: np.ndarray
    dq: np.ndarray
    gamma: np.ndarray
    time: np.ndarray | None
    states: object
    ddq: np.ndarray | None = None
    pieces: object = None
    intervals: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class GridBound:
    """What a constraint allows at the grid points.

    Attributes
    ----------
    x_upper : ndarray (N + 1,)
        Upper bound on ``sdot^2`` at each grid point (``inf``: not limited).
    describe : callable
        ``describe(i) -> str``: what binds at grid point ``i``, in words (for failure messages).
    """

    x_upper: np.ndarray
    describe: Callable[[int], str]


@dataclass(frozen=True, eq=False)
class Check:
    """A constraint's exact check of timed samples.

    Attributes
    ----------
    entries : tuple
        Certificate entries (e.g. :class:`planner.HazardReport`, :class:`planner.ssm.ZoneReport`), each with
        a ``passed`` attribute.
    factor : ndarray (n,)
        Per sample, the factor (> 1) by which ``sdot^2`` must shrink for the sample to pass; 0 where it
        passes. An entry may fail with no factor anywhere (a check the timing cannot fix).
    between : ndarray (n - 1,) or None
        For a constraint that bounds every instant between consecutive samples (in time order): per interval, an
        upper bound of its ratio to the limit there (the same scale as ``factor``: ``E / E*`` for an energy), over
        its parts (hazards) that pass at both samples (one that fails there fails already). Where it exceeds 1, the
        engine checks more instants in the interval, and where it still does, tightens the interval by it. None:
        the constraint is judged at its samples only.
    """

    entries: tuple
    factor: np.ndarray
    between: np.ndarray | None = None

    @property
    def passed(self) -> bool:
        """Every entry passed."""
        return all(e.passed for e in self.entries)


class SafetyConstraint(Protocol):
    """The interface of a safety constraint (see the module docstring for the maths).

    Attributes
    ----------
    robot : robots.Robot
        The robot the constraint was built for.
    kind : str
        Short name, the key of its settings in a certificate (e.g. ``"pfl"``, ``"ssm"``).
    joints : tuple of int
        pinocchio joints whose placements it needs in the shared pass (:func:`robots.site_joints`).
    """

    robot: object
    kind: str
    joints: tuple

    def grid_bound(self, points: Points) -> GridBound:
        """(a) The bound on ``sdot^2`` at the grid points."""

    def check(self, points: Points) -> Check:
        """(b) The exact check of timed samples, with (c) the per-sample tightening factor."""

    def settings(self) -> dict:
        """The model settings the certificate records for this constraint."""


def interval_factor(factor: np.ndarray, interval: np.ndarray, n_intervals: int) -> np.ndarray:
    """Largest per-sample factor (n,) in each grid interval: (n_intervals,), 0 where none."""
    out = np.zeros(n_intervals)
    bad = factor > 0
    np.maximum.at(out, interval[bad], factor[bad])
    return out
