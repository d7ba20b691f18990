"""Cycle-time cost of the path tolerance on planner paths: OMPL RRTConnect paths retimed at 0.001, 0.01, 0.05 rad.

For each robot (UR5 and the 7-axis Panda) and OMPL seed, ``examples/ompl_planning.py`` plans a joint path around
its sphere (RRTConnect, simplified, planning clearance 5 cm); the same waypoints are then retimed with the
forehead spec of that example (transient contact, quasi-static limits, the scenario's three sites) on a grid of
300 points, with ``path_tolerance`` 0.001, 0.01 and 0.05 rad and with the default spline through the waypoints
(which does not keep to the planner's polyline; its largest distance from it is reported). Per path and
tolerance: the certified duration, the kinematic-only duration of the same path, the corridor entry's largest
deviation, the corners the blended path kept and the retime's wall time. The cost of a tolerance is its
duration over the duration at 0.05 rad, minus 1 (and over the spline's). Last, noisy over-dense input: 2000 points of the UR5 joint-space
line between the paper postures with 0.1 mrad Gaussian noise (seed 1), through the spline and with
``path_tolerance=1e-3``, against the noise-free line (joint limits only, and certified).

Writes ``benchmarks/results/path_tolerance.md`` and ``.json``. Run: ``python benchmarks/path_tolerance.py``
(``make bench``; about 5 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "examples"))

import ompl_planning as op  # noqa: E402
import scenarios  # noqa: E402

import planner  # noqa: E402
from vsensor_speed import machine  # noqa: E402

TOLERANCES = (0.001, 0.01, 0.05)
RESULTS = os.path.join(HERE, "results")


def one(robot, scenario, sphere, seed, grid):
    home, goal = np.array(scenario.home), np.array(scenario.goal)
    L = op.lipschitz_bound(robot)
    checker = op.SphereChecker(robot, sphere, clearance=op.CLEARANCE)
    path = op.plan(robot, home, goal, checker, step=op.CLEARANCE / L, seed=seed)
    spec = planner.SafetySpec(sites=list(scenario.sites), body_region="forehead", contact="transient",
                              limit_set="quasi-static")
    row = {"seed": seed, "waypoints": int(path.waypoints.shape[0])}
    for tol in TOLERANCES + (None,):
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", planner.PathWarning)
            try:
                res = planner.retime(robot, path.waypoints, spec, gridpoints=grid, path_tolerance=tol)
            except planner.CertificationError as err:
                res = err.result
        secs = time.perf_counter() - t0
        key = "spline" if tol is None else f"{tol:g}"
        entry = {"success": bool(res.success), "duration_s": float(res.duration),
                 "kinematic_s": float(res.kinematic_duration), "seconds": secs}
        if tol is None:
            t = np.r_[np.arange(0.0, res.duration, 1e-3), res.duration]
            entry["max_deviation_rad"] = float(np.max(planner.polyline_deviation(res.trajectory(t), path.waypoints)))
        else:
            entry["max_deviation_rad"] = float(res.certificate.of("path")[0].max_deviation)
            entry["corners_kept"] = int(res.trajectory.path.kept.size - 2)
        row[key] = entry
    return row


def noisy_line(grid):
    """{label: (kinematic duration [s], certified duration [s])} of the noisy 2000-point line."""
    robot, scenario = scenarios.load("ur5")
    q0, q1 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0]), np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])
    base = q0 + np.linspace(0.0, 1.0, 2000)[:, None] * (q1 - q0)
    noisy = base + np.random.default_rng(1).normal(scale=1e-4, size=base.shape)
    spec = planner.SafetySpec(sites=["A", "B", "C"], body_region="forehead", contact="transient",
                              limit_set="quasi-static")
    out = {}
    for label, wp, tol in (("noisy, spline", noisy, None), ("noisy, path_tolerance 1e-3", noisy, 1e-3),
                           ("noise-free line", base[[0, -1]], None)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", planner.PathWarning)
            res = planner.retime(robot, wp, spec, gridpoints=grid, path_tolerance=tol)
        out[label] = (float(res.kinematic_duration), float(res.duration))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=8, help="OMPL seeds per robot (default 8)")
    ap.add_argument("--grid", type=int, default=300)
    ap.add_argument("--out", default=os.path.join(RESULTS, "path_tolerance.md"))
    a = ap.parse_args(argv)
    import toppra

    toppra.setup_logging("WARNING")
    op.ou.setLogLevel(op.ou.LOG_WARN)
    rows = {}
    for name in ("ur5", "panda"):
        robot, scenario = scenarios.load(name)
        sphere = op.sphere_between(robot, np.array(scenario.home), np.array(scenario.goal), op.CLEARANCE)
        rows[name] = [one(robot, scenario, sphere, seed, a.grid) for seed in range(1, a.seeds + 1)]
        print(name, "done", flush=True)

    noisy = noisy_line(a.grid)
    keys = [f"{t:g}" for t in TOLERANCES]
    lines = [f"# Cycle-time cost of the path tolerance (`python benchmarks/path_tolerance.py`)", "",
             f"{machine()}; OMPL RRTConnect paths (simplified) around the example's sphere, {a.seeds} seeds per robot, "
             f"grid {a.grid}, forehead, transient contact, quasi-static limits.", "",
             "Per robot, medians over the seeds (min–max in brackets). Cost: duration / duration at 0.05 rad − 1. "
             "The spline does not keep to the planner's polyline (its largest deviation is in the last column).", "",
             "| robot | tolerance [rad] | certified | safe duration [s] | kinematic [s] | cost vs 0.05 rad | "
             "cost vs spline | max deviation [rad] | corners kept | retime [s] |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]

    def span(v, fmt):
        v = np.asarray(v, float)
        return f"{fmt(np.median(v))} ({fmt(v.min())}–{fmt(v.max())})"

    for name, rs in rows.items():
        ok = [r for r in rs if all(r[k]["success"] for k in keys + ["spline"])]
        for k in keys + ["spline"]:
            d = [r[k]["duration_s"] for r in ok]
            base = [r["0.05"]["duration_s"] for r in ok]
            spl = [r["spline"]["duration_s"] for r in ok]
            cost = [100 * (x / b - 1) for x, b in zip(d, base)]
            vs_spline = [100 * (x / s - 1) for x, s in zip(d, spl)]
            pct = lambda x: f"{x:+.1f} %"  # noqa: E731
            lines.append(
                f"| {name} | {k} | {sum(r[k]['success'] for r in rs)}/{len(rs)} | {span(d, lambda x: f'{x:.3f}')} "
                f"| {span([r[k]['kinematic_s'] for r in ok], lambda x: f'{x:.3f}')} | {span(cost, pct)} "
                f"| {span(vs_spline, pct)} | {span([r[k]['max_deviation_rad'] for r in ok], lambda x: f'{x:.3g}')} "
                f"| {span([r[k].get('corners_kept', 0) for r in ok], lambda x: f'{x:.0f}') if k != 'spline' else '-'} "
                f"| {span([r[k]['seconds'] for r in ok], lambda x: f'{x:.2f}')} |")
        lines.append(f"| {name} | waypoints per path | | {span([r['waypoints'] for r in rs], lambda x: f'{x:.0f}')} "
                     f"| | | | | | |")
    lines += ["", "Noisy over-dense input (UR5, 2000 points of a joint-space line, 0.1 mrad noise, grid "
              f"{a.grid}):", "", "| path | kinematic [s] | certified [s] |", "|---|---:|---:|"]
    lines += [f"| {k} | {v[0]:.3f} | {v[1]:.3f} |" for k, v in noisy.items()]
    text = "\n".join(lines) + "\n"
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as fh:
        fh.write(text)
    with open(os.path.splitext(a.out)[0] + ".json", "w") as fh:
        json.dump({**rows, "noisy_line": noisy}, fh, indent=1)
    print(text)


if __name__ == "__main__":
    main()
