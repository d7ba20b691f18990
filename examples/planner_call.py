"""A motion planner hands its path to ``planner.retime`` and gets a safe trajectory at 500 Hz.

A tiny pick-and-place "planner" builds tool poses (above the pick, down, up, across, down at the
place) and turns them into one joint path with the IK helper of :mod:`robots`; the path goes to
:func:`planner.retime`, which returns the fastest timing that keeps every hypothetical collision of
the sampled arm sites with the forehead under the ISO/TS 15066 limits; the trajectory is then sampled
at 500 Hz, the UR servo rate, as a controller would stream it.

Run: ``python examples/planner_call.py``
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import robots
from planner import SafetySpec, retime

Q_HOME = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])


def pick_and_place_path(robot, pick=(0.10, -0.15), place=(-0.15, 0.20), lift=0.10):
    """Joint path (N, 6) through the tool poses of a pick-and-place move, by IK from ``Q_HOME``.

    ``pick`` and ``place`` are horizontal offsets [m] from the home tool position; ``lift`` [m] the
    approach height. The tool keeps its home orientation."""
    start = robots.frame_pose(robot, Q_HOME)
    poses = []
    for (dx, dy), dz in ((pick, 0.0), (pick, -lift), (pick, 0.0), (place, 0.0), (place, -lift)):
        poses.append(pin.SE3(start.rotation, start.translation + np.array([dx, dy, dz])))
    return robots.cartesian_path(robot, Q_HOME, poses, n=150).q


def main() -> None:
    robot = robots.ur5()
    waypoints = pick_and_place_path(robot)
    spec = SafetySpec(sites=["A", "B", "C"], body_region="forehead", contact="transient", limit_set="quasi-static")
    result = retime(robot, waypoints, spec, gridpoints=1000)
    t, q, qd, qdd = result.trajectory.sample(500.0)
    print(f"pick-and-place: {len(waypoints)} waypoints, kinematic-only {result.kinematic_duration:.3f} s, "
          f"safe {result.duration:.3f} s (+{100 * result.cycle_time_loss:.0f} %), "
          f"certified: {result.certificate.passed}")
    print(f"streamed at 500 Hz: {len(t)} samples, max |qdot| / limit = {np.max(np.abs(qd) / robot.velocity_limit):.3f}, "
          f"max |qddot| / limit = {np.max(np.abs(qdd) / robot.acceleration_limit):.3f}")
    print("  (the certificate checks the joint velocity and acceleration limits at every 1 ms tick and at least 10 "
          "times per grid interval; the 500 Hz samples are on that trajectory)")
    print("   t [s]  " + "  ".join(f"q{j + 1} [rad]" for j in range(6)))
    for k in range(0, len(t), max(1, len(t) // 6)):
        print(f"  {t[k]:6.3f}  " + "  ".join(f"{v:8.4f}" for v in q[k]))


if __name__ == "__main__":
    main()
