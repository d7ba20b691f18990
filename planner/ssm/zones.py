"""Human zones (a point, an axis-aligned box, a capsule) and the nearest zone point to a site."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import vsensor as vs

from ._validate import finite_array, nonnegative

__all__ = ["BoxZone", "CapsuleZone", "PointZone", "ZONES"]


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
        p = finite_array(f"zone {self.name!r} position", self.position, (3,))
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
        lo = finite_array(f"zone {self.name!r} lower", self.lower, (3,))
        hi = finite_array(f"zone {self.name!r} upper", self.upper, (3,))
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
        a = finite_array(f"zone {self.name!r} start", self.start, (3,))
        b = finite_array(f"zone {self.name!r} end", self.end, (3,))
        for k, arr in (("start", a), ("end", b)):
            arr.flags.writeable = False
            object.__setattr__(self, k, arr)
        object.__setattr__(self, "radius", nonnegative(f"zone {self.name!r} radius", self.radius))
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


def as_zones(zones):
    """``(zones, names)``: a zone or sequence of zones checked, with unique names (``name#i`` if repeated)."""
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
