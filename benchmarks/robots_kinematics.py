"""Time of site kinematics (robots.site_kinematics, robots.site_energy) on a 1000-point joint path, against TOPP-RA.

Prints the median time for 1000 grid points x 3 sites (the paper's A, B, C on the UR5) and x 20
sites (sampled along the arm), in the default ``worst`` mode, and the time of a plain TOPP-RA
(joint velocity + acceleration constraints) on the same 1000-point grid, for the ratio (site
kinematics should cost well under one TOPP-RA run); then ``robots.site_energy`` (the planner's hot
path) and its pinocchio pass ``robots.joint_states`` against the floor under it, a bare Python loop of
``pinocchio.computeMinverse`` calls. No assertions.

Run: ``python benchmarks/robots_kinematics.py``.
"""

from __future__ import annotations


import numpy as np
import pinocchio as pin
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

import robots
from _timing import median_time

N_GRID = 1000


def _twenty_sites(robot: robots.Robot) -> robots.Robot:
    """The paper's 3 sites plus 17 sampled along the arm (spacing chosen to give exactly 20)."""
    for spacing in np.linspace(0.2, 0.02, 200):
        r = robots.sample_sites(robot, spacing=float(spacing))
        if len(r.sites) >= 20:
            names = list(r.sites)[:20]
            return r, names
    raise RuntimeError("could not sample 20 sites")


def main() -> None:
    ta.setup_logging("WARNING")
    robot = robots.ur5()
    q_start = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    q_end = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])
    t_ik = median_time(lambda: robots.cartesian_line(robot, q_start, q_end, n=N_GRID), repeat=3)[0]
    path = robots.cartesian_line(robot, q_start, q_end, n=N_GRID)
    q, dq = path.q, path.dq_ds

    t3 = median_time(lambda: robots.site_kinematics(robot, q, dq), repeat=7)[0]
    r20, names20 = _twenty_sites(robot)
    t20 = median_time(lambda: robots.site_kinematics(r20, q, dq, sites=names20), repeat=7)[0]
    t3v = median_time(lambda: robots.site_kinematics(robot, q, dq, mode="velocity"), repeat=7)[0]

    spline = ta.SplineInterpolator(path.s, q)
    vlim = np.column_stack([-robot.velocity_limit, robot.velocity_limit])
    alim = np.column_stack([-robot.acceleration_limit, robot.acceleration_limit])
    pc_vel = constraint.JointVelocityConstraint(vlim)
    pc_acc = constraint.JointAccelerationConstraint(alim)
    gridpoints = np.linspace(0.0, 1.0, N_GRID)

    def run_toppra():
        instance = algo.TOPPRA([pc_vel, pc_acc], spline, gridpoints=gridpoints,
                               parametrizer="ParametrizeConstAccel")
        return instance.compute_parameterization(0, 0)

    t_toppra = median_time(run_toppra, repeat=7)[0]
    sd = run_toppra()[1]
    ok = sd is not None

    print(f"robots.site_kinematics, UR5, {N_GRID} grid points (median of 7 runs):")
    print(f"  worst mode,     3 sites (A, B, C): {t3 * 1e3:7.2f} ms  ({t3 / (N_GRID * 3) * 1e6:.2f} us per site-point)")
    print(f"  worst mode,    20 sites          : {t20 * 1e3:7.2f} ms  ({t20 / (N_GRID * 20) * 1e6:.2f} us per site-point)")
    print(f"  velocity mode,  3 sites          : {t3v * 1e3:7.2f} ms")
    print(f"TOPP-RA (joint velocity + acceleration constraints, {N_GRID} grid points): {t_toppra * 1e3:7.2f} ms"
          f"  ({'feasible' if ok else 'infeasible'})")
    print(f"  ratio site kinematics / TOPP-RA: 3 sites {t3 / t_toppra:.2f}, 20 sites {t20 / t_toppra:.2f}")
    print(f"(one-off) Cartesian line by IK, {N_GRID} points: {t_ik * 1e3:7.1f} ms")

    model, data = robot.model, robot.data
    joints = robots.site_joints(robot, ["A", "B", "C"])

    def bare_loop():
        for qk in q:
            pin.computeMinverse(model, data, qk)

    t_se = median_time(lambda: robots.site_energy(robot, q, dq, human_mass=4.4), repeat=7)[0]
    t_js = median_time(lambda: robots.joint_states(robot, q, joints), repeat=7)[0]
    t_floor = median_time(bare_loop, repeat=7)[0]
    print(f"robots.site_energy, worst mode, M_h = 4.4 kg, 3 sites: {t_se * 1e3:7.2f} ms")
    print(f"  of which robots.joint_states (M^-1, world Jacobian, placements of joints {joints}): "
          f"{t_js * 1e3:7.2f} ms")
    print(f"  floor: bare Python loop of pinocchio.computeMinverse: {t_floor * 1e3:7.2f} ms "
          f"(joint_states / floor {t_js / t_floor:.2f})")


if __name__ == "__main__":
    main()
