"""Whole retime with certification against plain TOPP-RA on the same path and grid (prints figures).

Case: the UR5 paper scenario (tool on a straight line between two postures, sites A, B, C, forehead,
free contact with the quasi-static limits): retime with its certificate (>= 10 dense samples per grid
interval and every 1 kHz tick) against plain TOPP-RA (joint velocity and acceleration only) at N = 1000. Also the
scaling in N (100, 1000, 10 000) and in the number of sites (3, 20). Medians of repeated runs, both
timings taken in the same run.

Run: ``python benchmarks/planner_speed.py``. :func:`measure` returns the rows (``benchmarks/speed.py``).
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

import robots
from planner import SafetySpec, retime

Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
Q1 = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])
CASES = ((100, 3), (1000, 3), (10000, 3), (1000, 20))


def _plain_toppra(robot, waypoints, n):
    steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    path = ta.SplineInterpolator(np.r_[0.0, np.cumsum(steps)], waypoints)
    vel = np.column_stack([-robot.velocity_limit, robot.velocity_limit])
    acc = np.column_stack([-robot.acceleration_limit, robot.acceleration_limit])
    grid = np.linspace(*path.path_interval, n)

    def run():
        inst = algo.TOPPRA([constraint.JointVelocityConstraint(vel), constraint.JointAccelerationConstraint(acc)],
                           path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
        return inst.compute_parameterization(0.0, 0.0)

    return run


def _interleaved(plain, safe, repeat: int):
    """Median wall times [s] of ``plain`` and ``safe`` called alternately ``repeat`` times (after one
    warm-up call each), and the last result of ``safe``."""
    plain(), safe()
    t_plain, t_safe = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        plain()
        t1 = time.perf_counter()
        out = safe()
        t_safe.append(time.perf_counter() - t1)
        t_plain.append(t1 - t0)
    return statistics.median(t_plain), statistics.median(t_safe), out


def setup(n_sites: int = 3):
    """(robot, waypoints, spec) of the paper scenario with ``n_sites`` (3: A, B, C; 20: sampled along the arm)."""
    robot = robots.ur5()
    waypoints = robots.cartesian_line(robot, Q0, Q1, n=50).q
    if n_sites == 3:
        names = ["A", "B", "C"]
    else:
        robot = robots.sample_sites(robot, spacing=0.09)
        names = list(robot.sites)[:n_sites]
        if len(names) < n_sites:
            raise ValueError(f"only {len(names)} sites sampled, {n_sites} asked")
    spec = SafetySpec(sites=names, body_region="forehead", contact="transient", limit_set="quasi-static")
    return robot, waypoints, spec


def measure(cases=CASES, repeat_small: int = 5, repeat_large: int = 3, verbose: bool = True) -> list:
    """One row per (N, sites): plain TOPP-RA and retime + certify medians [s], ratio, iterations, samples."""
    ta.setup_logging("WARNING")
    rows = []
    if verbose:
        print("UR5 paper scenario, forehead (free, quasi-static limits); medians")
        print(f"{'N':>6} {'sites':>5} {'plain TOPP-RA':>14} {'retime+certify':>15} {'ratio':>6} {'iters':>5} "
              f"{'samples':>8} {'T_kin [s]':>9} {'T_safe [s]':>10}")
    for n, n_sites in cases:
        rob, waypoints, sp = setup(n_sites)
        repeat = repeat_small if n <= 1000 else repeat_large
        # interleaved (plain, retime) pairs, so that a burst of other work on the machine hits both alike
        t_plain, t_safe, res = _interleaved(_plain_toppra(rob, waypoints, n),
                                            lambda: retime(rob, waypoints, sp, gridpoints=n), repeat)
        row = {"N": n, "sites": n_sites, "repeat": repeat, "plain_toppra_s": t_plain, "retime_s": t_safe,
               "ratio": t_safe / t_plain, "iterations": res.iterations, "samples": res.certificate.samples,
               "T_kin": res.kinematic_duration, "T_safe": res.duration}
        rows.append(row)
        if verbose:
            print(f"{n:>6} {n_sites:>5} {t_plain * 1e3:>11.1f} ms {t_safe * 1e3:>12.1f} ms {t_safe / t_plain:>6.2f} "
                  f"{res.iterations:>5} {res.certificate.samples:>8} {res.kinematic_duration:>9.3f} "
                  f"{res.duration:>10.3f}", flush=True)
    return rows


def main() -> None:
    measure()


if __name__ == "__main__":
    main()
