#!/usr/bin/env bash
# Retime a joint path stored as CSV from the command line, then certify the written trajectory.
#
#   bash examples/retime_csv.sh [OUT_DIR]      (default: retime-output/; uses .venv if present)
#
# 1. writes a UR5 joint path (tool on a straight line, the paper's postures) to OUT_DIR/path.csv,
#    one column per joint with a header row, no time column;
# 2. `vsensor retime` times it safely for the forehead (free contact, quasi-static limits) and writes the
#    trajectory sampled at 500 Hz (CSV) and as ROS trajectory_msgs/JointTrajectory JSON, each with its own
#    certificate (trajectory.csv.certificate.json, trajectory.json.certificate.json);
# 3. `vsensor check` re-certifies the CSV it wrote, independently of the planner: exit 0 = passed.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-retime-output}"
mkdir -p "$out"
bin=".venv/bin"; [ -x "$bin/vsensor" ] || bin="$(dirname "$(command -v python3)")"

"$bin/python" - "$out/path.csv" <<'PY'
import sys
import numpy as np
import robots
robot = robots.ur5()
q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
q1 = np.array([1.2, -0.9, 1.1, -1.8, -1.57, 0.3])
q = robots.cartesian_line(robot, q0, q1, n=40).q
np.savetxt(sys.argv[1], q, delimiter=",", header=",".join(robot.joint_names), comments="", fmt="%.10f")
PY

spec=(--robot ur5 --sites A,B,C --body-region forehead --contact transient --limits quasi-static)
"$bin/vsensor" retime "$out/path.csv" "${spec[@]}" --rate 500 --out "$out/trajectory.csv"
"$bin/vsensor" retime "$out/path.csv" "${spec[@]}" --out "$out/trajectory.json"
"$bin/vsensor" check "$out/trajectory.csv" "${spec[@]}"
"$bin/vsensor" check "$out/trajectory.json" "${spec[@]}"
echo "wrote $out/trajectory.csv and $out/trajectory.json, each with its certificate (.certificate.json)"
