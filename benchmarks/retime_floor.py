"""Where the retime's time goes, and the floor under it (prints figures; issue 4's 3x target).

Case: the UR5 paper scenario of ``planner_speed.py`` (sites A, B, C, forehead, N = 1000 grid points).
Interleaved rounds, medians, every figure also as a multiple of one plain TOPP-RA run (joint velocity
and acceleration limits only, same path and grid):

- the whole ``retime`` (kinematic-only TOPP-RA for the reported T_kin, safe TOPP-RA, exact check at
  every grid point and dense sample);
- its two TOPP-RA runs alone (``planner.time_optimal`` without and with the final safety bound);
- the pinocchio calls the exact check needs at the grid points and dense samples (``computeMinverse``
  and one LOCAL ``getJointJacobian`` per parent joint of the sites), in a Python loop;
- ``computeMinverse`` alone in that loop.

With ``--compiled`` it also builds ``_dynamics_loop.cpp`` (the same pinocchio calls in a C++ loop,
header-only pinocchio, about a minute with g++ here) into a temporary folder, checks it returns the
same numbers as the Python loop, and times it, and the whole ``retime`` with it in place of the
Python loop. The compiled loop is a measurement for a design decision, not part of the library.

Run: ``python benchmarks/retime_floor.py [--compiled] [--rounds 9]``.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import sysconfig
from importlib import metadata
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import toppra as ta

import planner
import planner_speed
import robots

_kin = sys.modules["robots.kinematics"]  # robots.site_energy's pinocchio pass, swapped for --compiled


def _parents(robot, names):
    return tuple(sorted({robot.model.frames[robot.frame_id(robot.site(n).frame)].parentJoint for n in names}))


def _python_loop(robot, q, parents):
    model, data = robot.model, robot.data
    for qk in q:
        pin.computeMinverse(model, data, qk)
        for j in parents:
            pin.getJointJacobian(model, data, j, pin.LOCAL)


def _minverse_loop(robot, q):
    model, data = robot.model, robot.data
    for qk in q:
        pin.computeMinverse(model, data, qk)


def _build(workdir: Path) -> Path:
    """Compile ``_dynamics_loop.cpp`` against the pinocchio, boost and Eigen headers of this environment."""
    gxx = shutil.which("g++")
    if gxx is None:
        raise RuntimeError("g++ not found")
    prefix = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"
    targets = prefix / "lib" / "cmake" / "pinocchio" / "pinocchioTargets.cmake"
    if not targets.is_file():
        raise RuntimeError(f"pinocchio's CMake targets not found at {targets}")
    text = targets.read_text()
    # the compile definitions pinocchio's headers need (its CMake target pinocchio_headers)
    m = re.search(r"pinocchio_headers PROPERTIES\s+INTERFACE_COMPILE_DEFINITIONS \"([^\"]*)\"", text)
    defines = m.group(1).split(";") if m else []
    eigen = next((p for p in (prefix / "include" / "eigen3",
                              Path(sysconfig.get_paths()["purelib"]) / "casadi" / "include" / "eigen3")
                  if (p / "Eigen" / "Core").is_file()), None)
    if eigen is None:
        raise RuntimeError("no Eigen headers found (cmeel-eigen or casadi's)")
    out = workdir / "libdynamics_loop.so"
    cmd = [gxx, "-O3", "-DNDEBUG", "-std=c++17", "-shared", "-fPIC", *[f"-D{d}" for d in defines],
           f"-I{prefix / 'include'}", f"-I{eigen}", str(Path(__file__).with_name("_dynamics_loop.cpp")),
           "-o", str(out), f"-L{prefix / 'lib'}", "-lboost_serialization", f"-Wl,-rpath,{prefix / 'lib'}"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError("g++ failed:\n" + done.stderr[-2000:])
    return out


class _Compiled:
    """The C++ loop of ``_dynamics_loop.cpp`` for one robot, with ``_local_arrays``'s signature."""

    def __init__(self, lib_path: Path, robot):
        lib = ctypes.CDLL(str(lib_path))
        lib.vs_load.restype = ctypes.c_void_p
        lib.vs_load.argtypes = [ctypes.c_char_p]
        lib.vs_free.argtypes = [ctypes.c_void_p]
        lib.vs_batch.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p,
                                 ctypes.c_void_p, ctypes.c_void_p]
        self.lib, self.robot = lib, robot
        self.handle = lib.vs_load(robot.model.saveToString().encode())
        self.python = _kin._local_arrays

    def __call__(self, robot, q, parents):
        if robot is not self.robot:
            return self.python(robot, q, parents)
        q = np.ascontiguousarray(q, dtype=float)
        n, nv = q.shape[0], robot.model.nv
        par = np.asarray(parents, dtype=np.int32)
        minv, jl = np.empty((n, nv, nv)), np.empty((len(parents), n, 6, nv))
        self.lib.vs_batch(self.handle, n, q.ctypes.data, par.size, par.ctypes.data, minv.ctypes.data, jl.ctypes.data)
        return jl, minv


def _rounds(fns: dict, rounds: int) -> dict:
    """Median wall time [s] of each function, called in turn ``rounds`` times after one warm-up each."""
    for f in fns.values():
        f()
    times = {k: [] for k in fns}
    for _ in range(rounds):
        for k, f in fns.items():
            t0 = time.perf_counter()
            f()
            times[k].append(time.perf_counter() - t0)
    return {k: statistics.median(v) for k, v in times.items()}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--compiled", action="store_true", help="also build and time the C++ loop (needs g++)")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--gridpoints", type=int, default=1000)
    ap.add_argument("--out", metavar="FILE.md", help="also write the figures to this Markdown file")
    args = ap.parse_args(argv)
    ta.setup_logging("WARNING")
    n = args.gridpoints
    robot, waypoints, spec = planner_speed.setup(3)
    res = planner.retime(robot, waypoints, spec, gridpoints=n)
    traj = res.trajectory
    t = planner.sample_times(traj)
    s, _, _ = traj.path_state(t)
    rest = np.ones(t.size, dtype=bool)
    rest[np.searchsorted(t, traj.times)] = False  # the check reuses the grid points' kinematics
    q_all = np.ascontiguousarray(np.vstack([traj.path(traj.gridpoints), traj.path(s[rest])]))
    n_cfg = q_all.shape[0]  # configurations the exact check evaluates: grid points + other dense samples
    parents = _parents(robot, spec.sites)

    fns = {
        "plain TOPP-RA": planner_speed._plain_toppra(robot, waypoints, n),
        "retime + certificate": lambda: planner.retime(robot, waypoints, spec, gridpoints=n),
        "TOPP-RA kinematic-only (T_kin)": lambda: planner.time_optimal(robot, waypoints, gridpoints=n),
        "TOPP-RA with the safety bound": lambda: planner.time_optimal(robot, waypoints, gridpoints=n,
                                                                      x_upper=res.x_upper),
        f"pinocchio calls, Python loop ({n_cfg} configurations)": lambda: _python_loop(robot, q_all, parents),
        "  of which computeMinverse": lambda: _minverse_loop(robot, q_all),
    }
    compiled = None
    if args.compiled:
        work = Path(tempfile.mkdtemp(prefix="vsensor-floor-"))
        try:
            t0 = time.perf_counter()
            compiled = _Compiled(_build(work), robot)
            print(f"built _dynamics_loop.cpp in {time.perf_counter() - t0:.0f} s")
        except RuntimeError as exc:
            print(f"--compiled unavailable: {exc}")
        if compiled is not None:
            jl_c, mi_c = compiled(robot, q_all, parents)
            jl_p, mi_p = _kin._local_arrays(robot, q_all, parents)
            err = max(float(np.max(np.abs(jl_c - jl_p))), float(np.max(np.abs(mi_c - mi_p)) / np.max(np.abs(mi_p))))
            print(f"compiled loop vs Python loop: largest difference {err:.1e}")
            fns["pinocchio calls, C++ loop (same calls)"] = lambda: compiled(robot, q_all, parents)

            def retime_compiled():
                _kin._local_arrays = compiled
                try:
                    return planner.retime(robot, waypoints, spec, gridpoints=n)
                finally:
                    _kin._local_arrays = compiled.python

            res_c = retime_compiled()
            if res_c.duration != res.duration:
                raise RuntimeError(f"compiled retime differs: {res_c.duration} vs {res.duration}")
            fns["retime + certificate, C++ loop in place"] = retime_compiled

    load = os.getloadavg()[0]
    med = _rounds(fns, args.rounds)
    base = med["plain TOPP-RA"]
    lines = [f"UR5 paper scenario, sites A, B, C, N = {n}, {t.size} dense samples ({t.size - traj.gridpoints.size} "
             f"besides the grid points), medians of {args.rounds} interleaved rounds (load average {load:.2f} at "
             f"the start)", "", "| part | time | x plain TOPP-RA |", "|---|---|---|"]
    width = max(len(k) for k in med)
    for k, v in med.items():
        print(f"{k:<{width}} {v * 1e3:8.1f} ms {v / base:6.2f}x")
        lines.append(f"| {k.strip()} | {v * 1e3:.1f} ms | {v / base:.2f} |")
    two = med["TOPP-RA kinematic-only (T_kin)"] + med["TOPP-RA with the safety bound"]
    py = med[f"pinocchio calls, Python loop ({n_cfg} configurations)"]
    derived = [f"floor, two TOPP-RA runs + the pinocchio calls (Python loop): {(two + py) / base:.2f}x"]
    if compiled is not None:
        cc = med["pinocchio calls, C++ loop (same calls)"]
        derived.append(f"floor, two TOPP-RA runs + the pinocchio calls (C++ loop): {(two + cc) / base:.2f}x")
    derived.append(f"retime without its kinematic-only run (T_kin computed on demand): "
                   f"{(med['retime + certificate'] - med['TOPP-RA kinematic-only (T_kin)']) / base:.2f}x")
    for line in derived:
        print(line)
    if args.out:
        head = (f"# Where the retime's time goes\n\nProduced by `python benchmarks/retime_floor.py"
                f"{' --compiled' if args.compiled else ''}` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} "
                f"({platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
                f"{platform.python_version()}, pinocchio {pin.__version__}, toppra {metadata.version('toppra')}).\n\n")
        tmp = Path(args.out).with_suffix(".md.part")
        tmp.write_text(head + "\n".join(lines) + "\n\n" + "".join(f"- {d}\n" for d in derived))
        tmp.replace(args.out)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
