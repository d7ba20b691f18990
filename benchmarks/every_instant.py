"""What holding the joint limits at every instant costs, against judging them at the checked samples.

The retime bounds the joint velocity and acceleration over every instant of its trajectory (:mod:`planner.pieces`)
and adds a TOPP-RA grid point where the path's curvature spikes inside a grid interval. Before, the same limits
were judged at the dense samples (at least 10 per grid interval and every 1 ms), with the grid as given. This script
runs both on the cycle-time suite (``benchmarks/cycle_time.py``: 72 UR5/UR3 paths x forehead, hand, chest, upper
arm, 250 grid points) and reports

* the cycle-time cost, ``T_every_instant / T_samples - 1`` (median, 90th percentile, max);
* how often the sampled check's certified trajectory breaks a joint limit between its samples, and by how much (the
  exact bound of that trajectory);
* the retime's time with each;
* the written file: the slow-down :func:`planner.sample_output` needs for its samples at 500 Hz to pass as a quintic
  between the stamps (``time_scale - 1``, median and max);

and, apart, the sharp corners (a joint-space corner rounded to 1e-8 .. 1e-4 rad, UR5 and Panda, hand / chest,
grid 300): both retimes' durations and the acceleration each reaches at 100 kHz.

The "samples" variant is the engine with a joint-limit constraint that ignores the trajectory's pieces and with the
grid refinement switched off (patched in this script only: the library has one way).

Run: ``python benchmarks/every_instant.py [--random N] [--random-ur3 N] [--workers N]`` (``make bench``); writes
``benchmarks/results/every_instant.md`` and ``.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import statistics
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from unittest import mock

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tests"))

import cycle_time as ct  # noqa: E402
from _timing import timed_pair  # noqa: E402
import planner  # noqa: E402
import robots  # noqa: E402
from planner import engine  # noqa: E402
from vsensor_speed import machine  # noqa: E402

warnings.filterwarnings("ignore", message="the spline through the", category=UserWarning)
warnings.filterwarnings("ignore", category=RuntimeWarning)

RESULTS = ct.RESULTS
GRID = 250
OUTPUT_RATE = 500.0


class SampledJointLimits(planner.JointLimitConstraint):
    """The joint limits judged at the checked samples only (the pieces of the trajectory ignored)."""

    def check(self, points):
        return super().check(dataclasses.replace(points, pieces=None))


def samples_only(rob, wp, spec, grid):
    """The retime as it was: joint limits at the dense samples, the grid as given."""
    with mock.patch.object(engine, "JointLimitConstraint", SampledJointLimits), \
            mock.patch.object(engine, "refine_grid", lambda pp, grid, *a, **k: grid):
        return planner.retime(rob, wp, spec, gridpoints=grid)


def exact_joint_ratio(rob, trajectory) -> float:
    """Largest joint velocity or acceleration ratio of a trajectory over every instant (the exact bound)."""
    cert = planner.certify(rob, trajectory, [planner.JointLimitConstraint(rob)])
    return max(e.worst_ratio for e in cert.joint_limits)


def evaluate(args) -> dict:
    rname, pname, wp, region = args
    rob = ct.robot(rname)
    spec = ct.spec_for(region)
    row = {"robot": rname, "path": pname, "region": region}
    try:
        planner.time_optimal(rob, wp, gridpoints=GRID)
    except ValueError as exc:
        row["error"] = f"time_optimal: {exc}"
        return row
    try:
        row["seconds_samples"], old, row["seconds_every_instant"], new = timed_pair(
            lambda: samples_only(rob, wp, spec, GRID), lambda: planner.retime(rob, wp, spec, gridpoints=GRID))
    except ValueError as exc:
        row["error"] = f"retime: {exc}"
        return row
    row["T_samples"], row["T_every_instant"] = old.duration, new.duration
    row["iterations_samples"], row["iterations_every_instant"] = old.iterations, new.iterations
    row["grid_every_instant"] = int(new.trajectory.gridpoints.size)
    row["samples_between_ratio"] = exact_joint_ratio(rob, old.trajectory)
    row["every_instant_ratio"] = max(e.worst_ratio for e in new.certificate.joint_limits)
    t0 = time.perf_counter()
    out = planner.sample_output(rob, new.trajectory, new.constraints, OUTPUT_RATE)
    row["output_seconds"] = time.perf_counter() - t0
    row["output_time_scale"] = out.time_scale
    return row


def corners() -> list:
    from test_every_instant import PANDA_Q0, UR5_Q0, corner_path

    out = []
    for rname, q0, j1, j2, region, sites in (("ur5", UR5_Q0, 4, 5, "hand", ("A", "B", "C")),
                                             ("panda", PANDA_Q0, 1, 3, "chest", ("panda_link5@25mm",))):
        rob = robots.ur5() if rname == "ur5" else robots.panda()
        spec = planner.SafetySpec(sites=sites, body_region=region, contact="transient")
        for r in (1e-8, 1e-7, 1e-6, 1e-5, 1e-4):
            wp = corner_path(q0, j1, j2, r)
            row = {"robot": rname, "radius": r}
            for key, fn in (("samples", lambda: samples_only(rob, wp, spec, 300)),
                            ("every_instant", lambda: planner.retime(rob, wp, spec, gridpoints=300))):
                res = fn()
                tr = res.trajectory
                t = np.linspace(0.0, tr.duration, int(tr.duration * 1e5))
                row[f"T_{key}"] = res.duration
                row[f"acc_100kHz_{key}"] = float(np.max(np.abs(tr.acceleration(t)) / rob.acceleration_limit))
                row[f"acc_exact_{key}"] = exact_joint_ratio(rob, tr)
                row[f"certified_{key}"] = max(e.worst_ratio for e in res.certificate.joint_limits
                                              if e.limit == "acceleration")
            out.append(row)
    return out


def _q(x, p):
    return float(np.percentile(x, p)) if len(x) else math.nan


def summarise(rows) -> dict:
    ok = [r for r in rows if "error" not in r]
    cost = [r["T_every_instant"] / r["T_samples"] - 1.0 for r in ok]
    broke = [r for r in ok if r["samples_between_ratio"] > 1.0 + planner.joint_limits.JOINT_LIMIT_TOLERANCE]
    time_ratio = [r["seconds_every_instant"] / r["seconds_samples"] for r in ok]
    scale = [r["output_time_scale"] - 1.0 for r in ok]
    return {"cases": len(rows), "evaluated": len(ok),
            "cost_median": statistics.median(cost), "cost_p90": _q(cost, 90), "cost_max": max(cost),
            "cost_min": min(cost),
            "samples_broke_between": len(broke),
            "samples_broke_worst": max((r["samples_between_ratio"] for r in broke), default=math.nan),
            "samples_broke_median": statistics.median([r["samples_between_ratio"] for r in broke]) if broke else math.nan,
            "every_instant_worst_ratio": max(r["every_instant_ratio"] for r in ok),
            "retime_time_ratio_median": statistics.median(time_ratio), "retime_time_ratio_max": max(time_ratio),
            "seconds_every_instant_median": statistics.median([r["seconds_every_instant"] for r in ok]),
            "seconds_samples_median": statistics.median([r["seconds_samples"] for r in ok]),
            "output_slowdown_median": statistics.median(scale), "output_slowdown_p90": _q(scale, 90),
            "output_slowdown_max": max(scale),
            "output_seconds_median": statistics.median([r["output_seconds"] for r in ok])}


def write_markdown(path, meta, s, corner_rows):
    pct = lambda x: f"{100 * x:.2f} %"  # noqa: E731
    lines = [
        "# Joint limits at every instant against at the checked samples", "",
        f"`python benchmarks/every_instant.py` — {meta['machine']}, {meta['date']}. The cycle-time suite "
        f"(`benchmarks/cycle_time.py`: {s['cases']} cases, {s['evaluated']} evaluated; the rest leave the joint "
        f"position limits), TOPP-RA grid {GRID}, each retimed twice: joint limits over every instant (the library) "
        "and at the dense samples with the grid as given (before).", "",
        "| | value |", "|---|---|",
        f"| cycle-time cost, median | {pct(s['cost_median'])} |",
        f"| cycle-time cost, 90th percentile | {pct(s['cost_p90'])} |",
        f"| cycle-time cost, max (min) | {pct(s['cost_max'])} ({pct(s['cost_min'])}) |",
        f"| sampled-check trajectories over a joint limit between samples | {s['samples_broke_between']} of "
        f"{s['evaluated']} (median {s['samples_broke_median']:.4f} x, worst {s['samples_broke_worst']:.4f} x) |",
        f"| every-instant certificates, worst joint ratio | {s['every_instant_worst_ratio']:.7f} |",
        f"| retime time, every instant / samples (median, max) | {s['retime_time_ratio_median']:.2f} x, "
        f"{s['retime_time_ratio_max']:.2f} x |",
        f"| retime time, median (every instant, samples) | {s['seconds_every_instant_median']:.3f} s, "
        f"{s['seconds_samples_median']:.3f} s |",
        f"| written samples at {OUTPUT_RATE:g} Hz: slow-down for the quintic to pass (median, p90, max) | "
        f"{pct(s['output_slowdown_median'])}, {pct(s['output_slowdown_p90'])}, {pct(s['output_slowdown_max'])} |",
        f"| written samples: sample_output time, median | {s['output_seconds_median']:.2f} s |", "",
        "## Sharp corners", "",
        "A joint-space corner (UR5 joints 5 into 6, hand; Panda joints 2 into 4, chest; transient) rounded to the "
        "radius given, densely sampled, grid 300. The largest |qdot_j| / v_j or |qddot_j| / a_j of each certified "
        "trajectory over every instant (the exact bound; at the smallest radii the corner is passed in less than "
        "10 µs, between 100 kHz samples), and its acceleration at 100 kHz.", "",
        "| robot | radius [rad] | T samples [s] | its worst joint ratio | T every instant [s] | its worst joint ratio | "
        "acc. at 100 kHz |",
        "|---|---|---|---|---|---|---|"]
    for r in corner_rows:
        lines.append(f"| {r['robot']} | {r['radius']:.0e} | {r['T_samples']:.4f} | {r['acc_exact_samples']:.4g} | "
                     f"{r['T_every_instant']:.4f} | {r['acc_exact_every_instant']:.7f} | "
                     f"{r['acc_100kHz_every_instant']:.7f} |")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=50)
    ap.add_argument("--random-ur3", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    cases = [(r, p, wp, reg) for r, p, wp in ct.paths(args.random, args.random_ur3) for reg in ct.REGIONS]
    t0 = time.time()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(evaluate, cases, chunksize=2))
    corner_rows = corners()
    s = summarise(rows)
    meta = {"machine": machine(), "date": time.strftime("%Y-%m-%d"), "seconds": time.time() - t0, "grid": GRID}
    os.makedirs(RESULTS, exist_ok=True)
    with open(os.path.join(RESULTS, "every_instant.json"), "w") as fh:
        json.dump({"meta": meta, "summary": s, "rows": rows, "corners": corner_rows}, fh, indent=1, default=float)
    write_markdown(os.path.join(RESULTS, "every_instant.md"), meta, s, corner_rows)
    print(open(os.path.join(RESULTS, "every_instant.md")).read())


if __name__ == "__main__":
    main()
