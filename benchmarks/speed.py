"""Speed of the exact model and of the certified retime, against the paper's method and plain toppra.

1. Exact peak evaluation (forehead preset, UR5 37.5 mm link cylinder): the energy method (vectorised)
   against the paper's time-stepping method implemented here (fixed-step RK4 from 0.2 ms to 20 ms,
   n = 30 elements) and against an adaptive ``scipy.integrate.solve_ivp`` (DOP853) time domain, in
   queries per second (:func:`vsensor_speed.measure`).
2. Retime with certification against plain toppra (joint velocity and acceleration only) on the same
   path and grid, both timed in this run, as a ratio; scaling with the grid (100, 1000, 10 000 points)
   and the number of sites (3, 20) (:func:`planner_speed.measure`).
3. Peak memory of the largest case (N = 10 000, 3 sites), in a fresh process: ``tracemalloc`` peak of the
   Python-visible allocations during the retime (numpy arrays included; pinocchio's and toppra's C/C++
   allocations are not traced) and the process's peak resident set size (Linux ``/proc/self/status``
   ``VmHWM``, KiB; not ``ru_maxrss``, which a spawned child inherits from its parent) after the imports and
   path set-up and after the retime.

Every timing is the median of several runs (see the ``repeat`` columns). Writes
``benchmarks/results/speed.md`` and ``.json``.

Run: ``python benchmarks/speed.py`` (``make bench``).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import planner_speed  # noqa: E402
import vsensor_speed  # noqa: E402

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
PAPER_MATLAB_S = 0.59  # s per peak, the paper (MATLAB, Intel i7-7700), Sec. 4


def _vm_hwm_kib():
    """Peak resident set size of this process's current address space [KiB] (Linux /proc/self/status VmHWM).

    Unlike ``resource.getrusage(RUSAGE_SELF).ru_maxrss``, which Linux carries over from the parent through
    fork and exec (so a child started by a large parent reports the parent's peak), VmHWM starts afresh at exec.
    """
    try:
        with open("/proc/self/status") as fh:
            return int(next(line.split()[1] for line in fh if line.startswith("VmHWM:")))
    except (OSError, StopIteration):
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def _memory_child(queue, n, n_sites, trace):
    import tracemalloc

    import toppra

    toppra.setup_logging("WARNING")
    from planner import retime

    rob, waypoints, spec = planner_speed.setup(n_sites)
    setup_kib = _vm_hwm_kib()
    if trace:
        tracemalloc.start()
    res = retime(rob, waypoints, spec, gridpoints=n)
    peak = tracemalloc.get_traced_memory()[1] if trace else None
    tracemalloc.stop()
    queue.put({"setup_kib": setup_kib, "after_kib": _vm_hwm_kib(), "tracemalloc_peak_bytes": peak,
               "samples": int(res.certificate.samples)})


def memory(n=10000, n_sites=3) -> dict:
    """Peak memory of one retime, each figure from a fresh (spawned) process.

    ``vm_hwm_*``: measured without tracemalloc (its bookkeeping would inflate the RSS);
    ``tracemalloc_peak_bytes``: from a second process with tracemalloc on.
    """
    ctx = mp.get_context("spawn")
    out = {"N": n, "sites": n_sites}
    for trace in (False, True):
        q = ctx.Queue()
        p = ctx.Process(target=_memory_child, args=(q, n, n_sites, trace))
        p.start()
        r = q.get(timeout=600)
        p.join()
        if trace:
            out["tracemalloc_peak_bytes"] = r["tracemalloc_peak_bytes"]
        else:
            out.update(vm_hwm_setup_kib=r["setup_kib"], vm_hwm_after_kib=r["after_kib"], samples=r["samples"])
    return out


def write_markdown(path, meta, peak, plan, mem):
    e = peak["energy"]
    n_big = max(e)
    q_energy = n_big / e[n_big]
    L = ["# Speed: exact model and certified retime\n",
         f"Produced by `python benchmarks/speed.py` on {meta['date']} ({meta['machine']}); medians of repeated "
         "runs; this machine is shared (other work may run at the same time: load average "
         f"{meta['load_average_1_5_15_min_at_start'][0]:.2f} at the start), so figures vary by up to about 2x between "
         "runs; ratios measured in the same run vary less.\n",
         "## Exact peak evaluation (forehead preset, 37.5 mm cylinder, M_h = 4.4 kg)\n",
         "| method | time | queries/s | time per query vs the energy method's (1 000 000 vectorised) |",
         "|---|---|---|---|"]
    for n, t in sorted(e.items()):
        L.append(f"| energy method (this project), {n:,} queries vectorised | {t * 1e3:.2f} ms | {n / t:,.0f} | 1 |")
    L.append(f"| adaptive time domain, scipy `solve_ivp` DOP853, 1 query | {peak['adaptive_s'] * 1e3:.1f} ms | "
             f"{1 / peak['adaptive_s']:,.0f} | {q_energy * peak['adaptive_s']:,.0f}x slower |")
    L.append(f"| paper's method (RK4 0.2 ms to 20 ms, n = 30), 1 query | {peak['paper_one_s'] * 1e3:.0f} ms | "
             f"{1 / peak['paper_one_s']:,.1f} | {q_energy * peak['paper_one_s']:,.0f}x slower |")
    L.append(f"| paper's method, 100 queries vectorised | {peak['paper_100_s']:.2f} s | {100 / peak['paper_100_s']:,.0f} | "
             f"{q_energy * peak['paper_100_s'] / 100:,.0f}x slower |")
    L.append(f"| paper (MATLAB, i7-7700), 1 query, as published | {PAPER_MATLAB_S * 1e3:.0f} ms | "
             f"{1 / PAPER_MATLAB_S:.1f} | (other machine) |")
    L.append("")
    L.append(f"One-off per-contact precomputation (force and energy table, {peak['table_depths']} depths): "
             f"{peak['table_s'] * 1e3:.0f} ms; `max_safe_speed` for 100 000 masses: "
             f"{peak['max_safe_speed_100k_s'] * 1e3:.1f} ms.\n")
    L.append("## Retime with certification vs plain toppra (UR5 paper scenario, forehead)\n")
    L.append("Same path and grid; plain toppra = TOPP-RA with the joint velocity and acceleration constraints "
             "only; retime = bound + TOPP-RA + dense exact re-check (>= 10 samples per interval and 1 kHz) + "
             "tightening until certified.\n")
    L.append("| N | sites | runs | plain toppra | retime + certify | ratio | TOPP-RA runs | dense samples |")
    L.append("|---|---|---|---|---|---|---|---|")
    for r in plan:
        L.append(f"| {r['N']:,} | {r['sites']} | {r['repeat']} | {r['plain_toppra_s'] * 1e3:.1f} ms | "
                 f"{r['retime_s'] * 1e3:.1f} ms | **{r['ratio']:.1f}x** | {r['iterations']} | {r['samples']:,} |")
    r1000 = next(r for r in plan if r["N"] == 1000 and r["sites"] == 3)
    verdict = "meets" if r1000["ratio"] <= 3 else "misses"
    L.append("")
    L.append(f"At N = 1000 with 3 sites the retime takes {r1000['ratio']:.1f}x plain toppra: it **{verdict}** the "
             "3x target. The retime always costs more than plain toppra (it runs TOPP-RA at least once with the "
             "safety bound, which costs about as much, and evaluates the exact model and the joint limits at every "
             "dense sample; the kinematic-only run is made only when its duration is read), so on speed alone plain "
             "toppra wins; it does not give a safe motion. The ratio moves with the load of this shared machine "
             "(TOPP-RA and pinocchio slow down differently): see retime_floor.md for the breakdown.\n")
    L.append(f"## Peak memory, largest case (N = {mem['N']:,}, {mem['sites']} sites, {mem['samples']:,} dense samples)\n")
    L.append(f"- `tracemalloc` peak during the retime (its own process; Python and numpy allocations; C/C++ allocations of "
             f"pinocchio and toppra are not traced): **{mem['tracemalloc_peak_bytes'] / 2**20:.1f} MiB**")
    L.append(f"- peak resident set size of the whole process (Linux `/proc/self/status` VmHWM, fresh spawned "
             f"process, tracemalloc off): {mem['vm_hwm_setup_kib'] / 1024:.0f} MiB after the imports and path set-up, "
             f"**{mem['vm_hwm_after_kib'] / 1024:.0f} MiB** after the retime "
             f"(+{(mem['vm_hwm_after_kib'] - mem['vm_hwm_setup_kib']) / 1024:.0f} MiB)\n")
    with open(path, "w") as fh:
        fh.write("\n".join(L))


def main() -> None:
    t0 = time.perf_counter()
    meta = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": vsensor_speed.machine(),
            "load_average_1_5_15_min_at_start": list(os.getloadavg())}
    print(f"machine: {meta['machine']}\n\n# exact peak evaluation", flush=True)
    peak = vsensor_speed.measure()
    print("\n# retime with certification vs plain toppra", flush=True)
    plan = planner_speed.measure()
    print("\n# peak memory of the largest case (fresh process)", flush=True)
    mem = memory()
    print(mem)
    meta["wall_s"] = time.perf_counter() - t0
    os.makedirs(RESULTS, exist_ok=True)
    with open(os.path.join(RESULTS, "speed.json"), "w") as fh:
        json.dump({"meta": meta, "peak": {**peak, "energy": {str(k): v for k, v in peak["energy"].items()}},
                   "paper_matlab_s": PAPER_MATLAB_S, "retime": plan, "memory": mem}, fh, indent=1)
    write_markdown(os.path.join(RESULTS, "speed.md"), meta, peak, plan, mem)
    print(f"\nwrote {RESULTS}/speed.md and speed.json ({meta['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
