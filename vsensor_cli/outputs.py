"""What the commands write and print: certificates as JSON, the per-site lines of a verdict, and the figures
and HTML report of a retiming or a check."""

from __future__ import annotations

import importlib
import os

from .common import PROG, CliError, fmt_ratio, progress

def load_report_writer():
    try:
        mod = importlib.import_module("vsensor_cli.report")
    except ModuleNotFoundError as exc:
        if exc.name in ("vsensor_cli.report", None) or "vsensor_cli.report" in str(exc):
            raise CliError("figures are not available: the module vsensor_cli.report is missing") from None
        raise CliError(f"figures are not available: vsensor_cli.report needs {exc.name!r} ({exc})") from None
    fn = getattr(mod, "write_report", None)
    if not callable(fn):
        raise CliError("figures are not available: vsensor_cli.report has no write_report(robot, result, spec, out_dir)")
    return fn


def check_report_dir(out_dir, what="report folder"):
    """Refuse a report folder that cannot be created or written into, before any work is done or any file
    written."""
    from .io import check_folder

    try:
        check_folder(out_dir, what)
    except ValueError as exc:
        raise CliError(str(exc)) from None


REPORT_NAME = "report.html"


def check_html_path(path):
    """Refuse an ``--html`` file name that cannot be written, before any work is done. Its folder is created when
    missing, as ``--out-dir``'s is, if that folder's own parent exists."""
    if path is None:
        return
    from .io import check_writable

    if os.path.splitext(path)[1].lower() not in (".html", ".htm"):
        raise CliError(f"--html {path!r}: the report is an HTML file; use a .html file name")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder) and os.path.isdir(os.path.dirname(folder)):
        check_report_dir(folder, f"--html {path!r}: the folder")
        return
    check_writable(path)


def cover_of(args):
    """The report's cover block (:class:`vsensor_cli.html_report.Cover`) from ``--cell``, ``--application``,
    ``--task``, ``--assessor``, ``--revision`` over the same keys of ``--spec``."""
    from .html_report import Cover

    values = dict(getattr(args, "spec_extra", None) or {})
    for key in Cover.FIELDS:
        v = getattr(args, key, None)
        if v is not None:
            values[key] = v
    return Cover(**{k: (None if values.get(k) in (None, "") else str(values[k])) for k in Cover.FIELDS})


def report_inputs(args, *extra):
    """What a report was made from: the input files of ``args`` (path, spec, URDF robot, human track) and ``extra``
    (role, path) pairs, and the command line."""
    import shlex

    from .html_report import ReportInputs

    files = [("path" if args.command in ("retime", "report") else "trajectory", args.path if isinstance(args.path, str)
              else args.path[0])]
    if getattr(args, "human", None):
        files.append(("human track", args.human))
    if getattr(args, "spec", None):
        files.append(("spec", args.spec))
    if getattr(args, "robot", None) and os.path.isfile(args.robot):
        files.append(("robot (URDF)", args.robot))
    files += [e for e in extra if e[1]]
    argv = getattr(args, "argv", None)
    return ReportInputs(files=tuple(files), command=None if argv is None else shlex.join([PROG, *argv]),
                        cover=cover_of(args))


def report_settings(settings, spec, grid=None, path_tolerance=None, **more):
    """A certificate's settings with what the command line adds (as in the certificate JSON files)."""
    out = {**settings, **({} if grid is None else {"gridpoints": grid}),
           "spec": {"sites": spec.sites, "body_region": spec.body_region, "contact": spec.contact,
                    "limits": spec.limit_set, "margin": spec.margin, "mode": spec.mode,
                    "human_position": spec.human_position, "damping_s_per_m": spec.damping}, **more}
    if path_tolerance is not None:
        out["path_tolerance_rad"] = path_tolerance
    return out


def run_report(fn, robot, result, spec, out_dir, *, inputs=None, certificate=None, settings=None, assumptions=None):
    """The figures (``fn``, :func:`vsensor_cli.report.write_report`) and the HTML report of a retiming in ``out_dir``;
    returns the written files, the report last."""
    check_report_dir(out_dir)
    from .html_report import write_retime_report
    from .io import make_dirs

    make_dirs(out_dir)

    with progress(f"writing figures and {REPORT_NAME} to {out_dir}"):
        try:
            return write_retime_report(robot, result, spec, out_dir, inputs=inputs, figure_writer=fn,
                                       certificate=certificate, settings=settings, name=REPORT_NAME,
                                       assumptions=assumptions)
        except (ValueError, OSError):
            raise
        except Exception as exc:
            raise CliError(f"writing the report failed: {type(exc).__name__}: {exc}") from None


def print_report_files(files, out_dir):
    figures = [f for f in files if not f.endswith(REPORT_NAME)]
    print(f"wrote figures to {out_dir}" + (f": {', '.join(map(os.path.basename, figures))}" if figures else ""))
    print(f"wrote {os.path.join(out_dir, REPORT_NAME)} (the safety report: one self-contained file, figures "
          f"embedded; open it in a browser, print it to PDF from there)")


def site_lines(cert):
    w = max([10] + [len(s) + 1 for s in cert.sites])
    margin = max([h.margin for h in cert.hazards] + [0.0])
    lines = [f"  margin: {100 * margin:g} % (ratios to {'the ISO/TS 15066 limits' if margin == 0 else f'{1 - margin:g} x the ISO/TS 15066 limits'}); "
             f"worst body region per site"]
    damped = sorted({h.damping for h in cert.hazards if h.damping > 0})
    if damped:
        worst = max(h.speed_ratio for h in cert.hazards if h.speed_ratio is not None)
        lines.append(f"  tissue damping: {', '.join(f'{d:g}' for d in damped)} s/m (Hunt-Crossley; exact damped check, "
                     f"worst normal speed / largest safe speed {worst:.4f})")
    rw = max([10] + [len(h.label) for h in cert.hazards])
    lines.append(f"  {'site':<{w}} {'region':<{rw}} {'force/limit':>11} {'pressure/limit':>14} {'worst at t [s]':>14} "
                 f"{'every instant':>13}  ok")
    for site, h in cert.sites.items():
        every = fmt_ratio(h.bound_ratio) if h.bound_ratio is not None else "not bounded"
        lines.append(f"  {site:<{w}} {h.label:<{rw}} {fmt_ratio(h.force_ratio):>11} "
                     f"{fmt_ratio(h.pressure_ratio):>14} {h.worst_time:>14.3f} {every:>13}  {'yes' if h.passed else 'NO'}")
    if any(h.bound_ratio is not None for h in cert.sites.values()):
        lines.append("  every instant: a bound of the larger ratio at every instant between the checked ones (and every "
                     "point of a link segment)" + ("; for damped tissue of the speed ratio" if damped else ""))
    for e in cert.joint_limits:
        lines.append(f"  joint {e.limit} / limit: {fmt_ratio(e.worst_ratio)} ({e.joint} at t = {e.worst_time:.3f} s)  "
                     f"{'yes' if e.passed else 'NO'}")
    for e in cert.of("stream"):
        if e.quantity == "rest":
            lines.append(f"  commands at rest at {'both ends' if e.ticks else 'the end'}: largest difference "
                         f"{e.worst_value:.3g}  {'yes' if e.passed else 'NO'}")
        else:
            lines.append(f"  command {e.quantity} (backward differences) / limit: {fmt_ratio(e.worst_ratio)} ({e.joint} "
                         f"at t = {e.worst_time:.3f} s)  {'yes' if e.passed else 'NO'}")
    for e in corridor_entries(cert):
        lines.append(f"  path within {e.tolerance:g} rad of the waypoints' polyline: deviation / tolerance "
                     f"{fmt_ratio(e.ratio)} (at gamma = {e.gamma:.3f})  {'yes' if e.passed else 'NO'}")
    return lines


def corridor_entries(cert):
    """The path-corridor entries of a certificate (a retime with a path tolerance)."""
    return [e for e in cert.entries if e.kind == "path"]


def standing_lines(assumptions):
    """The lines ``vsensor retime`` / ``check`` print under the verdict: what it rests on."""
    if not assumptions:
        return ["  rests on no assumed, estimated, defaulted or non-conservative input"]
    bad = sum(a.status == "non-conservative" for a in assumptions)
    lines = [f"  rests on {len(assumptions)} input(s) that are assumed, estimated, defaulted or not conservative"
             + (f" ({bad} NOT CONSERVATIVE: the verdict may be optimistic)" if bad else "") + ":"]
    lines += [f"    {a.status}: {a.text}" for a in assumptions]
    return lines


def certificate_dict(cert, extra, assumptions=None):
    """A certificate as the JSON files hold it: the verdict, ``extra``, what the verdict rests on
    (``assumptions``: one dict per :class:`vsensor_cli.standing.Assumption`, and ``non_conservative``), every
    entry and the settings."""
    from dataclasses import asdict

    from .standing import as_dicts

    out = {"passed": bool(cert.passed), **extra}
    if assumptions is not None:
        out["non_conservative"] = any(a.status == "non-conservative" for a in assumptions)
        out["assumptions"] = as_dicts(assumptions)
    out.update({"samples": cert.samples,
           "hazards": [asdict(h) for h in cert.hazards], "joint_limits": [asdict(e) for e in cert.joint_limits]})
    corridor = corridor_entries(cert)
    if corridor:  # a path tolerance: the distance of every checked sample to the waypoints' polyline
        out["path_corridor"] = [asdict(e) for e in corridor]
    stream = cert.of("stream")
    if stream:  # a controller's commands: their backward differences as the controller forms them, rest at the ends
        out["stream"] = [asdict(e) for e in stream]
    out["settings"] = cert.settings
    return out


def print_summary(result, robot, assumptions=None, written=None):
    """What ``vsensor retime`` and ``report`` print: the durations, the verdict, what it rests on, per site.

    ``written``: ``(SampledOutput, rate [Hz], path or None)`` of the output samples; their certificate is then the
    verdict and their duration the safe one (the planned TOPP-RA timing labelled as such); else the planned
    trajectory's own certificate."""
    kin = result.kinematic_duration
    print(f"robot: {robot.name}")
    print(f"kinematic-only duration: {kin:.3f} s")
    if written is None:
        cert = result.certificate
        print(f"safe duration:           {result.duration:.3f} s  (cycle-time loss {100 * result.cycle_time_loss:+.1f} %)")
        print(f"certificate: {'PASSED' if cert.passed else 'FAILED'} ({cert.samples} samples, "
              f"{result.iterations} TOPP-RA run(s))")
    else:
        out, rate, path = written
        cert, duration = out.certificate, float(out.t[-1])
        what = f"the trajectory written to {path}" if path else "the output samples (not written: no --out)"
        print(f"safe duration:           {duration:.3f} s  ({what}, {rate:g} Hz; cycle-time loss "
              f"{100 * (duration / kin - 1.0):+.1f} %)")
        print(f"planned (TOPP-RA):       {result.duration:.3f} s  ({result.iterations} TOPP-RA run(s)"
              + (f"; the output slowed by {100 * (out.time_scale - 1):.3f} % so that its interpolation passes"
                 if out.time_scale > 1 else "") + ")")
        print(f"certificate: {'PASSED' if cert.passed else 'FAILED'} (of {'the written' if path else 'the output'} "
              f"samples as vsensor check interpolates them, {cert.settings['interpolation']}; {cert.samples} "
              f"instants)")
    if assumptions is not None:
        for line in standing_lines(assumptions):
            print(line)
    for line in site_lines(cert):
        print(line)
