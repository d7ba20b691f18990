"""The paper's scenario end to end (``make demo``): Shin et al., Sensors 2019, 19, 4328, Sec. 4.

A UR5 moves its tool on a straight line between two postures; the contact points A, B (forearm) and C
(wrist 2) are cylinders of radius 37.5 mm; the body part is the forehead (sphere R_h = 91.4 mm, soft
tissue h = 5.3 mm), free (M_h = 4.4 kg, ISO/TS 15066 Table A.3), with the quasi-static limits (130 N,
130 N/cm^2) because transient contact with the forehead is not permitted — the paper's setting.

The paper's exact trajectory is not published. The postures used here are
``q0 = [0, -1.2, 1.5, -1.9, -1.57, 0]`` and ``q1 = [1.2, -0.9, 1.1, -1.8, -1.57, 0.3]`` rad; the tool
follows the straight line between their tool positions (and the geodesic between their orientations).
"Before" is the kinematic-only time-optimal motion (joint speed and acceleration limits); "after" is
the safety-retimed one. Prints both cycle times and the worst force and pressure ratios; writes the
Fig. 5/6-style figures and the safety report ``report.html`` (one self-contained file with the figures embedded:
the verdict, every hazard against its limits, every assumption and source; open it in a browser).

``--robot`` runs the same scenario on another built-in robot (default ur5): the tool on a straight line
from its home posture to the tool pose of a second posture, with three of its sites (two on the forearm,
one on the wrist), as ``examples/scenarios.py`` gives them; the body region and limits stay the paper's.

Run: ``python examples/paper_reproduction.py [OUT_DIR] [--robot panda] [--gridpoints N]`` (default
``demo-output/``, 1000 grid points).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

import scenarios
from planner import SafetySpec, certify, retime
from vsensor_cli.html_report import Cover, ReportInputs, write_retime_report


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", nargs="?", default="demo-output",
                        help="folder for the figures (default demo-output)")
    scenarios.add_robot_option(parser)
    scenarios.add_gridpoints_option(parser, 1000)
    args = parser.parse_args(argv)
    robot, scenario = scenarios.load(args.robot)
    sites = list(scenario.sites)
    path = scenarios.tool_line(robot, scenario, n=50)
    label = "UR5" if args.robot == "ur5" else robot.name
    print(f"Paper scenario: {label}, tool on a straight line, sites {scenario.site_note}")
    print(f"  covers these {len(sites)} points, as the paper does (a certificate of the whole robot covers every "
          f"point of every link segment: the default of planner.SafetySpec)")
    print(f"  tool line: {np.max(path.position_error) * 1e3:.4f} mm worst IK tracking error over {len(path.s)} points")
    spec = SafetySpec(sites=sites, body_region="forehead", contact="transient", limit_set="quasi-static")
    print("  body region: forehead, free (M_h = 4.4 kg), ISO/TS 15066 quasi-static limits 130 N, 130 N/cm^2\n")

    t0 = time.perf_counter()
    result = retime(robot, path.q, spec, gridpoints=args.gridpoints)
    elapsed = time.perf_counter() - t0
    before = certify(robot, result.kinematic_trajectory, result.constraints)
    after = result.certificate
    print(f"kinematic-only time-optimal cycle: {result.kinematic_duration:6.3f} s")
    print(f"safe (certified) cycle           : {result.duration:6.3f} s   (+{100 * result.cycle_time_loss:.0f} %, "
          f"retimed and certified in {elapsed:.2f} s, {after.samples} samples checked)")
    w = max(4, *(len(name) for name in sites))  # site column width (4 for A, B, C)
    print("\nworst ratio to the ISO limit" + " " * (w - 4) + "          before retiming        after retiming")
    print("  " + "site".ljust(w) + "   M_h [kg]   E* [mJ]      force   pressure         force   pressure")
    for name in sites:
        b, a = before.sites[name], after.sites[name]
        print(f"  {name:{w}s} {a.human_mass:9.1f} {a.energy_budget * 1e3:9.1f}   {b.force_ratio:8.2f} {b.pressure_ratio:10.2f}"
              f"   {a.force_ratio:11.3f} {a.pressure_ratio:10.3f}")
    worst = max(before.hazards, key=lambda h: h.force_ratio)
    paper = " (the paper reports 3.38 x at C for its trajectory)" if args.robot == "ur5" else ""
    print(f"\nBefore retiming the worst collision is at site {worst.site} (gamma = {worst.worst_gamma:.2f}): "
          f"{worst.force_ratio:.2f} x the force limit{paper}.")
    print(f"certificate: {'PASSED' if after.passed else 'FAILED'}")

    # the scenario is this script (the path is made here, not read from a file): the report names it with its SHA-256
    # the cover names the scenario; who assesses it and the revision are left blank, to be filled in by hand
    cover = Cover(cell="demo cell: UR5 (CB3) on a table", application="the paper's scenario (Shin et al. 2019, Sec. 4)",
                  task="tool on a straight line between two postures")
    inputs = ReportInputs(files=(("scenario script", os.path.abspath(__file__)),),
                          command=" ".join(["python", os.path.relpath(__file__), *(sys.argv[1:] if argv is None
                                                                                   else map(str, argv))]),
                          cover=cover)
    *figures, html = write_retime_report(robot, result, spec, args.out_dir, inputs=inputs)
    for png in figures:
        print(f"figure: {png}")
    print(f"report: {html}")


if __name__ == "__main__":
    main()
