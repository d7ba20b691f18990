"""Safety-constrained TOPP-RA retiming with an exact re-check against ISO/TS 15066.

>>> from planner import retime, SafetySpec                      # doctest: +SKIP
>>> result = retime(robot, waypoints, SafetySpec(sites=["A", "B", "C"], body_region="forehead",
...                                              contact="transient", limits="quasi-static"))
"""

from . import ssm
from .reference import ReferenceResult, time_optimal_reference
from .retime import (MAX_GRIDPOINTS, MAX_SAMPLES, Certificate, HazardReport, RetimeResult, certificate_settings,
                     certify, check_position_limits, check_samples, hazard_energy, retime, sample_times, time_optimal)
from .spec import SafetySpec, resolve, warn_if_no_armature
from .trajectory import Trajectory, as_path

__all__ = ["MAX_GRIDPOINTS", "MAX_SAMPLES", "Certificate", "HazardReport", "ReferenceResult", "RetimeResult",
           "SafetySpec", "Trajectory", "as_path", "certificate_settings", "certify", "check_position_limits",
           "check_samples", "hazard_energy", "resolve", "retime", "sample_times",
           "ssm", "time_optimal", "time_optimal_reference", "warn_if_no_armature"]
