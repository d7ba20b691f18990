"""The examples run as a user would run them and print what they promise (subprocess, real numbers)."""

import os
import re
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _run(script, *args):
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "examples", script), *args], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    return proc.stdout


def test_paper_reproduction_retimes_certifies_and_writes_figures(tmp_path):
    out = _run("paper_reproduction.py", str(tmp_path))
    kin = float(re.search(r"kinematic-only time-optimal cycle:\s+([\d.]+) s", out).group(1))
    safe = float(re.search(r"safe \(certified\) cycle\s+:\s+([\d.]+) s", out).group(1))
    assert safe > kin > 0
    assert "certificate: PASSED" in out
    rows = {m.group(1): [float(x) for x in m.group(2).split()] for m in re.finditer(r"^\s+([ABC])\s+([\d.\s]+)$", out, re.M)}
    assert set(rows) == {"A", "B", "C"}
    for name, (m_h, budget, f_before, p_before, f_after, p_after) in rows.items():
        assert m_h == pytest.approx(4.4)
        assert f_after <= 1.0 and p_after <= 1.0
    assert max(r[2] for r in rows.values()) > 1.0  # the time-optimal motion is unsafe somewhere
    for png in ("profiles.png", "postures.png"):
        assert os.path.getsize(tmp_path / png) > 20_000


def test_planner_call_streams_500_hz():
    out = _run("planner_call.py")
    assert "certified: True" in out
    n = int(re.search(r"streamed at 500 Hz: (\d+) samples", out).group(1))
    safe = float(re.search(r"safe ([\d.]+) s", out).group(1))
    assert n == pytest.approx(safe * 500 + 1, abs=1.5)


def test_forehead_demo_prints_the_contact_model():
    out = _run("forehead_demo.py")
    assert "Maximum safe normal speed" in out and "force limit binds" in out


def test_retime_csv_shell_example(tmp_path):
    """examples/retime_csv.sh: CSV path in, safe trajectory (CSV at 500 Hz and ROS JSON) and certificates
    out, then `vsensor check` passes on what was written."""
    import json

    proc = subprocess.run(["bash", os.path.join(ROOT, "examples", "retime_csv.sh"), str(tmp_path)],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert "check: PASSED" in proc.stdout
    assert proc.stdout.count("check: PASSED") == 2  # both written files pass vsensor check
    # one certificate per written file, each naming its own output and interpolation
    for name, rate in (("trajectory.csv", 500.0), ("trajectory.json", 500.0)):
        cert = json.loads((tmp_path / f"{name}.certificate.json").read_text())
        assert cert["passed"] is True and cert["output"] == str((tmp_path / name).resolve())
        assert cert["settings"]["output_rate_hz"] == rate and "quintic" in cert["settings"]["interpolation"]
    traj = json.loads((tmp_path / "trajectory.json").read_text())
    assert len(traj["joint_names"]) == 6 and len(traj["points"]) > 100
    last = traj["points"][-1]["time_from_start"]
    assert last["sec"] + last["nanosec"] * 1e-9 == pytest.approx(cert["duration_s"], abs=1e-6)


def test_ssm_operator_distance_buys_speed_and_replay_slows_down(tmp_path):
    out = _run("ssm_operator.py", str(tmp_path))
    kin, pfl = (float(x) for x in re.search(r"joint limits only: ([\d.]+) s; PFL only .*: ([\d.]+) s", out).groups())
    rows = re.findall(r"^\s+([\d.]+)\s+(must stop|[\d.]+)\s+([\d.]+)\s+(True|False)$", out, re.M)
    assert len(rows) == 4 and all(r[3] == "True" for r in rows)
    both = [float(r[2]) for r in rows]
    assert all(kin - 1e-9 <= b for b in both) and both == sorted(both, reverse=True)  # farther is faster
    assert both[0] > 0.99 * pfl and both[-1] == pytest.approx(kin, rel=0.01)
    assert rows[0][1] == "must stop"  # within the protective distance SSM alone cannot move
    for dist, only, b, _ in rows:
        if only != "must stop":
            assert float(b) <= float(only) + 1e-9  # PFL never makes SSM slower
    k_min, finished = (float(x) for x in re.search(r"override min ([\d.]+) at t = [\d.]+ s, motion finished after "
                                                  r"([\d.]+) s", out).groups())
    assert 0.0 < k_min < 0.6 and finished > kin
    assert os.path.getsize(tmp_path / "replay" / "override.png") > 10_000
