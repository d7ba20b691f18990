"""What holding the collision limits at every instant and every point of the links costs.

The PFL check bounds the transferable energy between consecutive checked instants and over whole link segments
(:mod:`robots.bounds`, :mod:`robots.targets`); the engine halves an interval whose bound exceeds the limit and slows
the motion where it still does. Before, the same limits were judged at the checked instants only. This script
reports

* **the bound's cost** on the cycle-time suite (``benchmarks/cycle_time.py``: UR5/UR3 paths x forehead, hand, chest,
  upper arm, sites A, B, C, grid 250): ``T_bound / T_sampled - 1`` (median, 90th percentile, max), the retime's
  time with each, and how often the sampled certificate's own trajectory is over its limit somewhere between its
  instants by the bound (the sampled retime cannot tell);
* **whole-link coverage on the 7-axis arms** (the Panda and the iiwa 14, ``cycle_time.arm_paths``, four regions):
  the default (every link segment, every point) against every built-in site (points every ~5 cm), both with the
  bound: the cycle-time cost of covering the segments, and how far the sites-only certificate's trajectory goes over
  the budget at points of the segments (the exact worst point, :func:`robots.worst_energy`, at every 1 ms);
* **damped tissue**: the cost of the damped bound between the checked instants (d = 1 and 3 s/m, a free forehead and
  a clamped hand, every link segment) against judging the damped limit at the checked instants only;
* **speed**: the retime with its certificate against plain TOPP-RA on the paper scenario (UR5, sites A, B, C,
  forehead, N = 1000), medians of interleaved runs (``benchmarks/planner_speed.py``); and the same with every link
  segment covered.

The "sampled" variant is the engine with the PFL bound between instants switched off (patched in this script only:
the library has one way).

Run: ``python benchmarks/every_point.py [--random N] [--random-ur3 N] [--random-arm N] [--damped-arm N] [--workers N]``
(``make bench``); writes ``benchmarks/results/every_point.md`` and ``.json``.
"""

from __future__ import annotations

import argparse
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

import cycle_time as ct  # noqa: E402
from _timing import timed_pair  # noqa: E402
import planner  # noqa: E402
import robots  # noqa: E402
from planner import pfl  # noqa: E402
from planner_speed import _interleaved, _plain_toppra  # noqa: E402
from vsensor_speed import machine  # noqa: E402

warnings.filterwarnings("ignore", message="the spline through the", category=UserWarning)
warnings.filterwarnings("ignore", category=RuntimeWarning)

RESULTS = ct.RESULTS
GRID = 250


def _no_between(self, points, energy, speed, mass, entries):
    return None, tuple(entries)


def sampled_only(rob, wp, spec, grid):
    """The retime as it was: the PFL limits at the checked instants only."""
    with mock.patch.object(pfl.PFLConstraint, "_between", _no_between):
        return planner.retime(rob, wp, spec, gridpoints=grid)


def bound_of(rob, trajectory, constraints) -> float:
    """The largest PFL ratio of a trajectory with the bound between its checked instants (no halving)."""
    cert = planner.certify(rob, trajectory, constraints)
    return max(h.ratio for h in cert.hazards)


def retimed_both(rob, wp, spec, row):
    """Retime judged at the checked instants only and with the bound, timed interleaved, into ``row`` (durations,
    times, the sampled trajectory's bound); None (and ``row["error"]``) when refused."""
    try:
        row["seconds_sampled"], old, row["seconds_bound"], new = timed_pair(
            lambda: sampled_only(rob, wp, spec, GRID), lambda: planner.retime(rob, wp, spec, gridpoints=GRID))
    except ValueError as exc:
        row["error"] = f"retime: {exc}"
        return None
    row["T_sampled"], row["T_bound"] = old.duration, new.duration
    row["bound_ratio_of_sampled"] = bound_of(rob, old.trajectory, old.constraints)
    return old, new


def evaluate(args) -> dict:
    rname, pname, wp, region = args
    rob = ct.robot(rname)
    row = {"robot": rname, "path": pname, "region": region}
    both = retimed_both(rob, wp, ct.spec_for(region), row)
    if both is None:
        return row
    old, new = both
    row["iterations_sampled"], row["iterations_bound"] = old.iterations, new.iterations
    row["refinements"] = int(new.certificate.settings.get("refinements", 0))
    row["sampled_ratio_of_sampled"] = max(h.sampled_ratio for h in old.certificate.hazards)
    row["bound_ratio"] = max(h.ratio for h in new.certificate.hazards)
    row["gap_max"] = max(h.gap for h in new.certificate.hazards if h.gap is not None)
    return row


def segment_worst(rob, trajectory, spec_segments) -> float:
    """Largest energy / E* over every link segment's exact worst point, every 1 ms of ``trajectory``."""
    t = np.arange(0.0, trajectory.duration, 1e-3)
    q, qd = trajectory(t), trajectory.velocity(t)
    hazards = planner.resolve(spec_segments, rob)
    e = pfl.hazard_energy(rob, hazards, q, qd, "worst")[0]
    return float(np.max(e / np.array([h.energy_budget for h in hazards])[None, :]))


def evaluate_arm(args) -> dict:
    rname, pname, wp, region = args
    rob = ct.robot(rname)
    seg_spec = ct.spec_for(region, sites=robots.segment_names(rob))
    site_spec = ct.spec_for(region, sites=tuple(rob.sites))
    row = {"robot": rname, "path": pname, "region": region, "segments": len(robots.segment_names(rob)),
           "sites": len(rob.sites)}
    try:
        t0 = time.perf_counter()
        seg = planner.retime(rob, wp, seg_spec, gridpoints=GRID)
        row["seconds_segments"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        sit = planner.retime(rob, wp, site_spec, gridpoints=GRID)
        row["seconds_sites"] = time.perf_counter() - t0
    except ValueError as exc:
        row["error"] = f"retime: {exc}"
        return row
    row["T_segments"], row["T_sites"] = seg.duration, sit.duration
    row["segments_energy_ratio_of_sites"] = segment_worst(rob, sit.trajectory, seg_spec)
    return row


#: Damped tissue cases: Hunt-Crossley factors [s/m] (no published value for the presets: chosen to span a weak and a
#: strong damping) and (region, contact) pairs, on the UR5 paper line and pick and place and the Panda's first paths.
DAMPINGS = (1.0, 3.0)
DAMPED_REGIONS = (("forehead", "transient", "quasi-static"), ("hand", "quasi-static", None))  # (region, contact, limits)


def damped_cases(n_arm: int) -> list:
    ur5 = ct.robot("ur5")
    paths = [("ur5", "paper line", robots.cartesian_line(ur5, ct.Q0, ct.Q1, n=50).q),
             ("ur5", "pick and place", ct.pick_and_place(ur5))]
    paths += [(r, p, wp) for r, p, wp, _ in ct.arm_paths(n_arm, ("panda",))]
    return [(r, p, wp, reg, contact, lim, d) for r, p, wp in paths for reg, contact, lim in DAMPED_REGIONS
            for d in DAMPINGS]


def evaluate_damped(args) -> dict:
    """A damped retime (every link segment, the default) with the bound between instants and judged at the checked
    instants only."""
    rname, pname, wp, region, contact, limit_set, d = args
    rob = ct.robot(rname)
    spec = planner.SafetySpec(body_region=region, contact=contact, limit_set=limit_set, damping=d)
    row = {"robot": rname, "path": pname, "region": region, "contact": contact, "damping": d}
    both = retimed_both(rob, wp, spec, row)
    if both is None:
        return row
    new = both[1]
    row["speed_ratio"] = max(h.speed_ratio for h in new.certificate.hazards)
    row["bound_ratio"] = max(h.bound_ratio for h in new.certificate.hazards)
    return row


def summarise_damped(rows) -> dict:
    out = {}
    for contact in sorted({r["contact"] for r in rows}):
        ok = [r for r in rows if r["contact"] == contact and "error" not in r]
        if not ok:
            continue
        cost = [r["T_bound"] / r["T_sampled"] - 1.0 for r in ok]
        out[contact] = {"cases": len([r for r in rows if r["contact"] == contact]), "evaluated": len(ok),
                        "cost_median": statistics.median(cost), "cost_max": max(cost), "cost_min": min(cost),
                        "sampled_over": sum(1 for r in ok if r["bound_ratio_of_sampled"] > 1.0),
                        "sampled_over_worst": max(r["bound_ratio_of_sampled"] for r in ok),
                        "seconds_bound_median": statistics.median([r["seconds_bound"] for r in ok]),
                        "seconds_sampled_median": statistics.median([r["seconds_sampled"] for r in ok])}
    return out


def speed() -> list:
    rob = robots.ur5()
    wp = robots.cartesian_line(rob, ct.Q0, ct.Q1, n=50).q
    out = []
    for label, sites in (("sites A, B, C (the paper)", ("A", "B", "C")),
                         ("every link segment", robots.segment_names(rob))):
        spec = planner.SafetySpec(sites=tuple(sites), body_region="forehead", contact="transient",
                                  limit_set="quasi-static")
        plain = _plain_toppra(rob, wp, 1000)
        holder = {}

        def safe():
            holder["r"] = planner.retime(rob, wp, spec, gridpoints=1000)
            return holder["r"]

        t_plain, t_safe, res = _interleaved(plain, safe, 5)
        with mock.patch.object(pfl.PFLConstraint, "_between", _no_between):
            _, t_sampled, res_s = _interleaved(plain, lambda: planner.retime(rob, wp, spec, gridpoints=1000), 3)
        out.append({"case": label, "plain_s": t_plain, "retime_s": t_safe, "ratio": t_safe / t_plain,
                    "sampled_retime_s": t_sampled, "sampled_ratio": t_sampled / t_plain,
                    "T": res.duration, "T_sampled": res_s.duration, "samples": res.certificate.samples,
                    "refinements": int(res.certificate.settings.get("refinements", 0)),
                    "iterations": res.iterations})
    return out


def _q(x, p):
    return float(np.percentile(x, p)) if len(x) else math.nan


def summarise(rows) -> dict:
    ok = [r for r in rows if "error" not in r]
    cost = [r["T_bound"] / r["T_sampled"] - 1.0 for r in ok]
    over = [r for r in ok if r["bound_ratio_of_sampled"] > 1.0]
    tr = [r["seconds_bound"] / r["seconds_sampled"] for r in ok]
    return {"cases": len(rows), "evaluated": len(ok), "errors": [r["error"] for r in rows if "error" in r],
            "cost_median": statistics.median(cost), "cost_p90": _q(cost, 90), "cost_max": max(cost),
            "cost_min": min(cost), "sampled_over_by_bound": len(over),
            "sampled_over_worst": max((r["bound_ratio_of_sampled"] for r in over), default=None),
            "bound_worst_ratio": max(r["bound_ratio"] for r in ok),
            "gap_max": max(r["gap_max"] for r in ok),
            "time_ratio_median": statistics.median(tr), "time_ratio_max": max(tr),
            "seconds_bound_median": statistics.median([r["seconds_bound"] for r in ok]),
            "seconds_sampled_median": statistics.median([r["seconds_sampled"] for r in ok])}


def summarise_arms(rows) -> dict:
    out = {}
    for name in sorted({r["robot"] for r in rows}):
        ok = [r for r in rows if r["robot"] == name and "error" not in r]
        if not ok:
            continue
        cost = [r["T_segments"] / r["T_sites"] - 1.0 for r in ok]
        over = [r["segments_energy_ratio_of_sites"] for r in ok]
        out[name] = {"cases": len([r for r in rows if r["robot"] == name]), "evaluated": len(ok),
                     "segments": ok[0]["segments"], "sites": ok[0]["sites"],
                     "cost_median": statistics.median(cost), "cost_max": max(cost), "cost_min": min(cost),
                     "sites_over": sum(1 for x in over if x > 1.0), "sites_over_median": statistics.median(over),
                     "sites_over_max": max(over),
                     "seconds_segments_median": statistics.median([r["seconds_segments"] for r in ok]),
                     "seconds_sites_median": statistics.median([r["seconds_sites"] for r in ok])}
    return out


def write_markdown(path, meta, s, arms, damped, sp):
    pct = lambda x: f"{100 * x:.2f} %"  # noqa: E731
    lines = [
        "# Collision limits at every instant and every point, against at the checked instants", "",
        f"`python benchmarks/every_point.py` — {meta['machine']}, {meta['date']} ({meta['seconds']:.0f} s).", "",
        "## The bound between checked instants: cycle-time suite", "",
        f"The cycle-time suite (`benchmarks/cycle_time.py`: {s['cases']} cases, {s['evaluated']} evaluated), sites "
        f"A, B, C, TOPP-RA grid {GRID}, each retimed twice: the PFL limits bounded over every instant (the library) "
        "and judged at the checked instants only (before).", "",
        "| | value |", "|---|---|",
        f"| cycle-time cost, median | {pct(s['cost_median'])} |",
        f"| cycle-time cost, 90th percentile | {pct(s['cost_p90'])} |",
        f"| cycle-time cost, max (min) | {pct(s['cost_max'])} ({pct(s['cost_min'])}) |",
        f"| sampled certificates over their limit between their instants, by the bound | "
        f"{s['sampled_over_by_bound']} of {s['evaluated']}"
        + (f" (worst {s['sampled_over_worst']:.6f} x)" if s['sampled_over_by_bound'] else "") + " |",
        f"| every-instant certificates, worst ratio (bound included) | {s['bound_worst_ratio']:.7f} |",
        f"| largest gap, bound over the larger checked end (ratio) | {s['gap_max']:.3g} |",
        f"| retime time, bound / sampled (median, max) | {s['time_ratio_median']:.2f} x, {s['time_ratio_max']:.2f} x |",
        f"| retime time, median (bound, sampled) | {s['seconds_bound_median']:.3f} s, "
        f"{s['seconds_sampled_median']:.3f} s |", ""]
    if s["errors"]:
        lines += [f"Not evaluated: {len(s['errors'])} ({'; '.join(sorted(set(s['errors']))[:3])}).", ""]
    lines += ["## Whole link segments on the 7-axis arms", "",
              "Each random path (`cycle_time.arm_paths`) x forehead, hand, chest, upper arm, retimed covering every "
              "link segment (every point, the default) and covering every built-in site (points every ~5 cm), both "
              "with the bound. *Over*: the sites-only certificate's trajectory, its largest energy / E* over every "
              "point of the segments (exact worst point and direction) every 1 ms.", "",
              "| robot | cases | segments / sites | cost of the segments, median (min, max) | sites-only over the "
              "budget somewhere | its worst energy / E* (median, max) | retime time, median (segments, sites) |",
              "|---|---|---|---|---|---|---|"]
    for name, a in arms.items():
        lines.append(f"| {name} | {a['evaluated']} of {a['cases']} | {a['segments']} / {a['sites']} | "
                     f"{pct(a['cost_median'])} ({pct(a['cost_min'])}, {pct(a['cost_max'])}) | {a['sites_over']} | "
                     f"{a['sites_over_median']:.4f}, {a['sites_over_max']:.4f} | {a['seconds_segments_median']:.2f} s, "
                     f"{a['seconds_sites_median']:.2f} s |")
    lines += ["", "## Damped tissue", "",
              f"Hunt-Crossley damping d = {', '.join(f'{d:g}' for d in DAMPINGS)} s/m on "
              f"{', '.join(f'{r} ({c})' for r, c, _ in DAMPED_REGIONS)}, every link segment, the UR5 paper line and pick "
              "and place and the Panda's random paths; each retimed with the damped bound between the checked "
              "instants (speed ratio v / v_max(mu) from the energy, speed and reduced-mass bounds) and judged at the "
              "checked instants only. *Over*: the sampled certificate's trajectory, by the bound (1 = within).", "",
              "| contact | cases | cost of the bound, median (min, max) | sampled over, by the bound (worst) | "
              "retime time, median (bound, sampled) |", "|---|---|---|---|---|"]
    for contact, a in damped.items():
        lines.append(f"| {contact} | {a['evaluated']} of {a['cases']} | {pct(a['cost_median'])} "
                     f"({pct(a['cost_min'])}, {pct(a['cost_max'])}) | {a['sampled_over']} "
                     f"({a['sampled_over_worst']:.4f}) | {a['seconds_bound_median']:.2f} s, "
                     f"{a['seconds_sampled_median']:.2f} s |")
    lines += ["", "## Speed: retime with its certificate against plain TOPP-RA", "",
              "The UR5 paper scenario (tool on a straight line, forehead, free contact, quasi-static limits), N = "
              "1000, medians of interleaved runs (`benchmarks/planner_speed.py`'s plain TOPP-RA: joint velocity and "
              "acceleration only). Goal: the retime with the bound within 2x plain TOPP-RA.", "",
              "| coverage | plain TOPP-RA | retime, bound | ratio | retime, sampled only | ratio | T bound [s] | "
              "T sampled [s] | halvings | TOPP-RA runs |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in sp:
        lines.append(f"| {r['case']} | {1e3 * r['plain_s']:.1f} ms | {1e3 * r['retime_s']:.1f} ms | "
                     f"**{r['ratio']:.2f}x** | {1e3 * r['sampled_retime_s']:.1f} ms | {r['sampled_ratio']:.2f}x | "
                     f"{r['T']:.4f} | {r['T_sampled']:.4f} | {r['refinements']} | {r['iterations']} |")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=50)
    ap.add_argument("--random-ur3", type=int, default=20)
    ap.add_argument("--random-arm", type=int, default=6)
    ap.add_argument("--damped-arm", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    t0 = time.time()
    sp = speed()  # first, on a machine as quiet as it gets
    cases = [(r, p, wp, reg) for r, p, wp in ct.paths(args.random, args.random_ur3) for reg in ct.REGIONS]
    arm_cases = [(r, p, wp, reg) for r, p, wp, _ in ct.arm_paths(args.random_arm, ("panda", "iiwa14"))
                 for reg in ct.REGIONS]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(evaluate, cases, chunksize=2))
        arm_rows = list(pool.map(evaluate_arm, arm_cases, chunksize=1))
        damped_rows = list(pool.map(evaluate_damped, damped_cases(args.damped_arm), chunksize=1))
    s = summarise(rows)
    arms = summarise_arms(arm_rows)
    damped = summarise_damped(damped_rows)
    meta = {"machine": machine(), "date": time.strftime("%Y-%m-%d"), "seconds": time.time() - t0, "grid": GRID}
    os.makedirs(RESULTS, exist_ok=True)
    with open(os.path.join(RESULTS, "every_point.json"), "w") as fh:
        json.dump({"meta": meta, "summary": s, "arms": arms, "damped": damped, "speed": sp, "rows": rows,
                   "arm_rows": arm_rows, "damped_rows": damped_rows}, fh, indent=1, default=float)
    write_markdown(os.path.join(RESULTS, "every_point.md"), meta, s, arms, damped, sp)
    print(open(os.path.join(RESULTS, "every_point.md")).read())


if __name__ == "__main__":
    main()
