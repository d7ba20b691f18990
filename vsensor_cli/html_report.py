"""The safety report as one self-contained HTML file: what was checked, against which limits, under which
assumptions, with what result, and the figures.

One file per robot program, for the people who sign a collaborative cell off (a risk assessment under ISO 10218-2
and ISO/TS 15066): the verdict first, then per hazard the site, body region, ISO/TS 15066 area, contact, body mass,
the limits in the standard's units (N, N/cm^2), the margin, the energy budget and the worst ratios with where they
occur; the joint limits; the path corridor when there is one; every assumption and source the certificate records
and what the certificate does not promise; the inputs with their SHA-256; the figures embedded as PNG data URIs.
The file needs no network and no other file to open: no scripts, no external style sheets, fonts or images. A
print style sheet lays it out on A4 pages (print to PDF from the browser).

:func:`retime_report`, :func:`check_report` and :func:`replay_report` build the text of a report of a retiming
(:class:`planner.RetimeResult`), of a checked timed trajectory (:func:`planner.certify_samples`) and of a speed and
separation monitoring replay (:func:`planner.ssm.replay`); :func:`write_retime_report`, :func:`write_check_report`
and :func:`write_replay_report` render the figures and write the file atomically (:func:`write_html`: a failure
never leaves a partial file). ``vsensor report`` writes ``report.html`` next to its figures, ``vsensor check
--html FILE`` and ``vsensor replay --html FILE`` write theirs where told.

Machine-readable marks: every certificate entry is a table row ``data-entry="<kind>-<index>"`` whose cells hold
each field of the entry as ``data-field`` / ``data-value`` (the SI value, ``repr`` of a float); every leaf of the
certificate's settings is a row ``data-key`` (its JSON pointer) / ``data-value`` (its JSON) of the appendix, a long
array summarised with the SHA-256 of its JSON (``data-sha256``).
"""

from __future__ import annotations

import base64
import dataclasses
import datetime
import hashlib
import html
import json
import math
import os
import platform
import re
from dataclasses import dataclass

import numpy as np

__all__ = ["Cover", "NOT_PROMISED", "PASSED_MEANS", "ReportInputs", "check_report", "replay_report", "retime_report",
           "write_check_report", "write_html", "write_replay_report", "write_retime_report"]

#: What a passed certificate says (README, "What the certificate means — and what it does not promise").
PASSED_MEANS = (
    'A passed certificate says: along this geometric path, with this timing, at every instant of the motion, a '
    'hypothetical collision of every point of each covered link segment (by default every link segment of the robot, '
    "robot.links: the centre line of each link's cylinder) and of each listed site with each listed body region — in "
    'the worst direction across the link (or the chosen mode), on a limb with the link both across it and lying along'
    " it, with the modelled effective mass of the robot at that point (motor armature included) and the body part's "
    'ISO/TS 15066 Table A.3 mass (or clamped) — would stay at or below the chosen Table A.2 force and pressure limits'
    " (less the spec's margin) according to the one-layer nonlinear contact model with an undamped two-mass "
    'collision. The exact model is evaluated at the checked instants (at least 10 samples per TOPP-RA grid interval, '
    "every 1 ms controller tick, and more where the bound asks), and between them an upper bound holds (each hazard's"
    ' bound_ratio, gap and scope: "every instant"; with damped tissue the bound is of the speed ratio v / v_max(μ)). '
    'And that every joint stays within its position, velocity and acceleration limits at every '
    'instant of the motion (the exact largest values over every piece of the trajectory, on both sides of every '
    'junction), and within its torque limits, when given, at the checked instants. Each entry records the region (and'
    ' on a limb the orientation), masses, limits, the energy budget E*, the worst ratios and where they occur; the '
    "settings record the model used, the robot's motor inertia (armature_kg_m2) and where its parameters come from, "
    'assumptions marked (robot_sources; a payload added with robots.with_payload is listed there).')

#: What the certificate does not promise (README, the same section), one item each.
NOT_PROMISED = (
    "that the model's parameters are right for a real person: the forehead tissue law is calibrated to the "
    "standard, not measured; the UR5 motor inertia is an estimate (deliberately high); λ = π/2 was measured for "
    "cylinders only;",
    "anything about points of the robot, tools, payloads or body regions that are not covered (only the listed "
    "sites and link segments are; a payload counts only when it is on the robot model, a tool hits only where it "
    "has a site), or clamping geometries the two-mass model does not describe; a link lying along a limb is a line "
    "over the whole overlap, so a partial overlap where only the limb's end (elbow, shoulder) lies on the link is "
    "not modelled;",
    "between the checked instants: joint torques or a position-dependent joint speed limit (the FR3's) (their "
    "entries say what they cover), or the peak force and pressure that speed and separation monitoring's contact "
    "model computes (its speed ratio is bounded there, and keeps the contact within v_PFL by the construction of "
    "v_allow); nor that the robot tracks the trajectory exactly (controller error, payload changes, stopping "
    "behaviour are outside it);",
    "without a jerk limit (jerk_limit, --jerk-limit, --controller franka), that the controller accepts the timing's "
    "jerk: TOPP-RA's constant-acceleration segments switch the acceleration at once, and a controller that limits "
    "jerk (libfranka does, for the Panda and the FR3, whose jerk limits the certificate records) smooths those "
    "switches and so runs a slightly different timing; and for a controller's commands, what the controller does "
    "beyond the facts the certificate records of it (settings.controller.not_covered: libfranka's low-pass filter and "
    "rate limiter, servoj's lookahead filter and gain, the tracking);",
    "freedom from collisions with the cell: with a path tolerance the motion keeps within it of the waypoints' "
    "polyline at the checked instants, but whether that corridor is clear is the motion planner's promise;",
    "for planner.ssm: anything about people outside the zones given, or a separation model (reaction time, "
    "deceleration, intrusion distance, uncertainties) other than the one recorded; the defaults marked assumed above "
    "must be replaced by the measured figures of the actual sensor and robot;",
    "compliance with ISO/TS 15066: the standard asks for the limits to be verified by measurement on the real "
    "application. This is a design-stage prediction that tells you where and how fast to move before you measure, "
    "not a substitute for the measurement.")

_PA_PER_N_CM2 = 1e4

#: Arrays with more numbers than this are summarised in the appendix (their size, first and last values, SHA-256).
LONG_ARRAY = 48

_ASSUMED = re.compile(r"\b(ASSUMED|[Aa]ssumed|[Ee]stimates?|[Ee]stimated|not measured)\b")

CSS = """
:root { --ok: #17602c; --bad: #a8180c; --muted: #4a4a4a; }
html { background: #fff; }
body { font-family: "DejaVu Sans", "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif; font-size: 10pt;
  line-height: 1.4; color: #111; max-width: 1180px; margin: 1.2em auto 3em; padding: 0 1.2em; }
h1 { font-size: 1.55em; margin: 0 0 0.15em; }
h2 { font-size: 1.22em; border-bottom: 1px solid #bbb; padding-bottom: 0.15em; margin: 1.7em 0 0.5em; }
h3 { font-size: 1.03em; margin: 1.2em 0 0.3em; }
p { margin: 0.35em 0 0.6em; }
.subtitle { color: var(--muted); margin-bottom: 1em; }
.verdict { border: 2px solid; border-radius: 6px; padding: 0.6em 1em; margin: 1em 0; }
.verdict.passed { border-color: var(--ok); background: #eef7f0; }
.verdict.failed { border-color: var(--bad); background: #fcefed; }
.verdict .word { font-size: 1.45em; font-weight: bold; letter-spacing: 0.04em; }
.verdict.passed .word { color: var(--ok); }
.verdict.failed .word { color: var(--bad); }
table { border-collapse: collapse; margin: 0.4em 0 1em; font-size: 0.88em; }
th, td { border: 1px solid #b5b5b5; padding: 0.18em 0.45em; text-align: left; vertical-align: top; }
thead th { background: #ececec; }
tbody th { background: #f6f6f6; font-weight: normal; }
td.num { text-align: right; white-space: nowrap; font-variant-numeric: tabular-nums; }
.pass { color: var(--ok); font-weight: bold; }
.fail { color: var(--bad); font-weight: bold; }
mark { background: #ffec99; padding: 0 0.1em; }
figure { margin: 1.2em 0; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: var(--muted); margin-top: 0.3em; }
code, .mono { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: 0.86em; }
.note { color: var(--muted); font-size: 0.92em; }
.appendix td, .appendix th { font-size: 0.84em; }
.appendix td.value { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; word-break: break-word; }
nav ol { margin: 0.3em 0 0 1.2em; padding: 0; columns: 2; }
.blank { color: #8a8a8a; font-style: italic; }
table.cover { width: 100%; font-size: 0.95em; }
table.cover th { width: 24%; }
table.signoff { width: 100%; }
table.signoff td { height: 2.4em; width: 26%; }
ul.columns { columns: 2; margin: 0.2em 0 0.6em 1.2em; padding: 0; font-size: 0.9em; }
#standing li[data-status="non-conservative"] { color: var(--bad); }
footer { margin-top: 2.5em; color: var(--muted); font-size: 0.85em; border-top: 1px solid #ccc; padding-top: 0.4em; }
@media print {
  body { max-width: none; margin: 0; padding: 0; font-size: 8.6pt; }
  nav { display: none; }
  h2 { break-after: avoid; page-break-after: avoid; }
  h3 { break-after: avoid; page-break-after: avoid; }
  .verdict, figure, tr, #sign-off { break-inside: avoid; page-break-inside: avoid; }
  header h1 { margin-top: 0; }
  #figures { break-before: page; page-break-before: always; }
  figure + figure { break-before: page; page-break-before: always; }
  figure img { max-height: 225mm; width: auto; max-width: 100%; border: none; }
  table { font-size: 0.92em; }
  * { -webkit-print-color-adjust: exact; print-color-adjust: exact; }
}
"""


# ------------------------------------------------------------------------------------------------ inputs


def file_sha256(path) -> str:
    """SHA-256 [hex] of a file's bytes."""
    from .io import readable

    h = hashlib.sha256()
    with open(readable(path), "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass(frozen=True)
class Cover:
    """What a report is about, for its cover block and running header (each optional: a blank is left to fill in).

    Attributes
    ----------
    cell : str
        The robot cell (its name or identifier).
    application : str
        The collaborative application (e.g. "screwing station, hand guided loading").
    task : str
        The task or robot program this motion is part of.
    assessor : str
        Who prepared the assessment.
    revision : str
        The document's revision.
    """

    cell: str | None = None
    application: str | None = None
    task: str | None = None
    assessor: str | None = None
    revision: str | None = None

    FIELDS = ("cell", "application", "task", "assessor", "revision")


@dataclass(frozen=True)
class ReportInputs:
    """What a report was made from, named in its "Inputs" section.

    Attributes
    ----------
    files : tuple of (role, path)
        Input (and written) files, e.g. ``("path", "path.csv")``, ``("spec", "spec.yaml")``; each is listed with its
        size and SHA-256 (hashed when the report is built).
    command : str, optional
        The command line that made the report.
    created : datetime.datetime, optional
        Date and time of the report (default: now, UTC).
    cover : Cover, optional
        The cell, application, task, assessor and revision the report's cover block names.
    """

    files: tuple = ()
    command: str | None = None
    created: datetime.datetime | None = None
    cover: Cover | None = None


def _versions() -> list:
    from importlib import metadata

    out = []
    for dist, label in (("vsensor", "vsensor"), ("numpy", "numpy"), ("scipy", "scipy"), ("pin", "pinocchio"),
                        ("toppra", "toppra"), ("matplotlib", "matplotlib")):
        try:
            out.append((label, metadata.version(dist)))
        except metadata.PackageNotFoundError:
            out.append((label, "not installed as a package"))
    out.append(("Python", platform.python_version()))
    return out


def package_version() -> str:
    """The installed version of the ``vsensor`` distribution (importlib.metadata)."""
    return dict(_versions())["vsensor"]


# ------------------------------------------------------------------------------------------- formatting


def esc(text) -> str:
    return html.escape(str(text), quote=True)


def _value_attr(value) -> str:
    """``data-value`` of a field: ``repr`` of a float (``inf``, ``nan``), the string, ``null``, ``true``/``false``."""
    if value is None:
        return "null"
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def num(x, fmt=".4g", none="—") -> str:
    """A number as text: ∞ for inf, — for None or NaN."""
    if x is None:
        return none
    x = float(x)
    if math.isnan(x):
        return none
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    return format(x, fmt)


def span(field_name, value, text=None, cls=None) -> str:
    """A ``<span>`` holding one entry field: shown as ``text``, its SI value in ``data-value``."""
    c = f' class="{cls}"' if cls else ""
    shown = esc(_value_attr(value) if text is None else text)
    return f'<span data-field="{esc(field_name)}" data-value="{esc(_value_attr(value))}"{c}>{shown}</span>'


def verdict_span(passed: bool) -> str:
    return span("passed", bool(passed), "pass" if passed else "FAIL", "pass" if passed else "fail")


def mark_assumed(text) -> str:
    """Escaped text with "assumed", "estimate", "not measured" marked."""
    return _ASSUMED.sub(lambda m: f"<mark>{m.group(0)}</mark>", esc(text))


def _table(head, rows, cls=None, row_attrs=None) -> str:
    """``head``: header cells (already HTML); ``rows``: lists of cells (HTML, a ``(html, "num")`` pair for a number)."""
    c = f' class="{cls}"' if cls else ""
    out = [f"<table{c}>", "<thead><tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr></thead>", "<tbody>"]
    for i, row in enumerate(rows):
        attrs = row_attrs[i] if row_attrs else ""
        cells = []
        for cell in row:
            if isinstance(cell, tuple):
                cells.append(f'<td class="{cell[1]}">{cell[0]}</td>')
            else:
                cells.append(f"<td>{cell}</td>")
        out.append(f"<tr{attrs}>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def _kv_table(rows, cls=None) -> str:
    """Two-column table: (label HTML, value HTML) rows."""
    c = f' class="{cls}"' if cls else ""
    body = "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows)
    return f"<table{c}><tbody>{body}</tbody></table>"


_SHAPE = re.compile(r"^(\w+)\((.*)\)$")


def shape_text(text) -> str:
    """A shape or tissue law's ``repr`` in words, lengths in mm, moduli in kPa (the ``repr`` if it does not parse)."""
    m = _SHAPE.match(str(text).strip())
    if not m:
        return str(text)
    name, args = m.group(1), m.group(2)
    parts = []
    for item in filter(None, (a.strip() for a in args.split(","))):
        key, _, value = item.partition("=")
        try:
            v = float(value)
        except ValueError:
            parts.append(item)
            continue
        if key == "length" and math.isinf(v):
            parts.append("no length bound (the surface bounds the contact)")
        elif key in ("radius", "length", "edge_radius", "thickness", "width"):
            parts.append(f"{key.replace('_', ' ')} {num(v * 1e3, '.4g')} mm")
        elif key in ("mu", "E"):
            parts.append(f"{'μ' if key == 'mu' else 'E'} = {num(v / 1e3, '.4g')} kPa")
        elif key == "angle":
            parts.append(f"angle {num(v, '.4g')}")
        else:
            parts.append(f"{key.replace('_', ' ')} {num(v, '.4g')}")
    words = {"NeoHookean": "neo-Hookean", "Cylinder": "cylinder", "Sphere": "sphere", "Flat": "flat",
             "Edge": "rounded edge", "Linear": "linear", "Ogden": "Ogden", "Tabulated": "tabulated"}
    return words.get(name, name) + (", " + ", ".join(parts) if parts else "")


def jsonable(obj):
    from .io import jsonable as _jsonable

    return _jsonable(obj)


def _pointer(parts) -> str:
    return "/" + "/".join(str(p).replace("~", "~0").replace("/", "~1") for p in parts) if parts else ""


def _leaves(obj, parts=()):
    """(pointer parts, value) of every leaf of a JSON-like value: dicts, and lists holding a dict, are walked; any
    other value (a scalar, a list of scalars or of lists) is a leaf."""
    if isinstance(obj, dict):
        if not obj:
            yield parts, obj
        for k, v in obj.items():
            yield from _leaves(v, parts + (k,))
    elif isinstance(obj, list) and any(isinstance(v, dict) for v in obj):
        for i, v in enumerate(obj):
            yield from _leaves(v, parts + (i,))
    else:
        yield parts, obj


def _numeric(obj) -> bool:
    """A (nested) list of numbers only."""
    if isinstance(obj, list):
        return all(_numeric(v) for v in obj)
    return isinstance(obj, (int, float)) and not isinstance(obj, bool)


def _count(obj) -> int:
    return sum(_count(v) for v in obj) if isinstance(obj, list) else 1


def settings_json(value) -> str:
    """The JSON of a settings value as the appendix records it (``data-value``, and hashed for long arrays)."""
    return json.dumps(value, sort_keys=False, separators=(",", ":"), allow_nan=False)


def _leaf_text(value) -> str:
    if isinstance(value, str):
        return mark_assumed(value)
    if isinstance(value, list) and _numeric(value) and _count(value) > LONG_ARRAY:
        shape = []
        v = value
        while isinstance(v, list):
            shape.append(len(v))
            v = v[0] if v else None
        flat = np.asarray(value, float).ravel()
        return (f"array of {' × '.join(map(str, shape))} numbers, from {num(flat[0], '.6g')} to {num(flat[-1], '.6g')}"
                f" (SHA-256 of its JSON: <code>{hashlib.sha256(settings_json(value).encode()).hexdigest()}</code>)")
    return esc(settings_json(value))


def same_as_top(data: dict, key: str) -> bool:
    """``data[key]`` is a dict whose every entry the top level also has, equal: the settings of the first power and
    force limiting constraint, which a certificate gives at its top level too (:func:`planner.certificate_settings`)."""
    sub = data.get(key)
    return isinstance(sub, dict) and bool(sub) and all(k in data and data[k] == v for k, v in sub.items())


def settings_rows(settings: dict) -> tuple:
    """The appendix rows of a settings dict: (readable key, html of the value, row attributes). A sub-dict repeated
    at the top level (:func:`same_as_top`) is one row ``data-same-as=""`` naming its keys."""
    data = jsonable(settings)
    rows = []
    repeated = [k for k in data if same_as_top(data, k)]
    for parts, value in _leaves({k: v for k, v in data.items() if k not in repeated}):
        pointer = _pointer(parts)
        attrs = f' data-key="{esc(pointer)}"'
        if isinstance(value, list) and _numeric(value) and _count(value) > LONG_ARRAY:
            attrs += f' data-sha256="{hashlib.sha256(settings_json(value).encode()).hexdigest()}"'
        else:
            attrs += f' data-value="{esc(settings_json(value))}"'
        rows.append((" › ".join(map(str, parts)), _leaf_text(value), attrs))
    for k in repeated:
        rows.append((k, esc(f"the same entries as {', '.join(data[k])} above (recorded twice by the certificate: at "
                            "the top level and under this key)"), f' data-key="{esc(_pointer((k,)))}" data-same-as=""'))
    return tuple(rows)


def _settings_appendix(settings: dict, heading="Appendix: the certificate's settings, complete") -> str:
    rows = settings_rows(settings)
    body = "".join(f'<tr{attrs}><th>{esc(p)}</th><td class="value">{v}</td></tr>' for p, v, attrs in rows)
    return (f'<section id="settings" class="appendix"><h2>{esc(heading)}</h2>'
            "<p class=\"note\">Every entry the settings record, as recorded (SI units). The sections above present the "
            "same values in the standard's units.</p>"
            f"<table><thead><tr><th>setting</th><th>value</th></tr></thead><tbody>{body}</tbody></table></section>")


# ---------------------------------------------------------------------------------------------- entries


def _iso_area(hazard) -> str:
    """The ISO/TS 15066 Table A.2 area of a resolved hazard, with its body region."""
    if hazard is None:
        return "—"
    import vsensor as vs

    area = getattr(hazard.region, "iso_area", None)
    if not area:
        return "—"
    try:
        region = vs.iso.limits(area).region
    except Exception:  # a custom region's area may not be a table key
        return esc(area)
    return f"{esc(area)} <span class=\"note\">({esc(region.replace('_', ' '))})</span>"


def _match_hazards(entries, hazards):
    """The resolved :class:`planner.spec.Hazard` of each certificate entry (None where there is none)."""
    table = {}
    for h in hazards or ():
        table.setdefault((h.site, h.region.name, h.orientation), h)
    return [table.get((e.site, e.body_region, e.orientation)) for e in entries]


def _hazard_tables(entries, hazards, limit_set) -> str:
    matched = _match_hazards(entries, hazards)
    attrs = [f' data-entry="pfl-{i}"' for i in range(len(entries))]
    rows = []
    for e, h in zip(entries, matched):
        iso_force = e.force_limit / (1.0 - e.margin) if e.margin < 1 else math.inf
        iso_pressure = e.pressure_limit / (1.0 - e.margin) if e.margin < 1 else math.inf
        less = (f" <span class=\"note\">(ISO {num(iso_force, '.4g')} less {100 * e.margin:g} %)</span>"
                if e.margin else "")
        less_p = (f" <span class=\"note\">(ISO {num(iso_pressure / _PA_PER_N_CM2, '.4g')} less {100 * e.margin:g} %)"
                  "</span>" if e.margin else "")
        clamped = math.isinf(e.human_mass)
        region = span("body_region", e.body_region) + (
            " " + span("orientation", e.orientation, f"({e.orientation})") if e.orientation else
            span("orientation", None, ""))
        rows.append([span("site", e.site), region, _iso_area(h), esc(limit_set or "—"),
                     "clamped" if clamped else "free",
                     (span("human_mass", e.human_mass, "∞ (clamped)" if clamped else num(e.human_mass, ".4g")), "num"),
                     (span("force_limit", e.force_limit, num(e.force_limit, ".4g")) + less, "num"),
                     (span("pressure_limit", e.pressure_limit, num(e.pressure_limit / _PA_PER_N_CM2, ".4g")) + less_p,
                      "num"),
                     (span("margin", e.margin, f"{100 * e.margin:g} %"), "num"),
                     (span("energy_budget", e.energy_budget, num(e.energy_budget, ".4g")), "num"),
                     (span("damping", e.damping, num(e.damping, ".3g") if e.damping else "0 (elastic)"), "num")])
    defs = _table(["site", "body region", "ISO/TS 15066 area (Table A.2)", "limit set", "contact", "M<sub>h</sub> [kg]",
                   "force limit [N]", "pressure limit [N/cm²]", "margin", "E* [J]", "tissue damping [s/m]"], rows,
                  row_attrs=attrs)
    rows = []
    for e in entries:
        binding = "force" if e.force_ratio >= e.pressure_ratio else "pressure"
        check = (span("speed_ratio", None, "energy budget (undamped)") if e.speed_ratio is None else
                 "damped: v / v<sub>max</sub> " + span("speed_ratio", e.speed_ratio, num(e.speed_ratio, ".4f")))
        rows.append([span("site", e.site), esc(e.label),
                     (span("force_ratio", e.force_ratio, num(e.force_ratio, ".4f")), "num"),
                     (span("pressure_ratio", e.pressure_ratio, num(e.pressure_ratio, ".4f")), "num"),
                     binding,
                     (span("worst_gamma", e.worst_gamma, num(e.worst_gamma, ".3f")), "num"),
                     (span("worst_time", e.worst_time, num(e.worst_time, ".3f")), "num"),
                     (span("worst_effective_mass", e.worst_effective_mass, num(e.worst_effective_mass, ".4g")), "num"),
                     (span("worst_speed", e.worst_speed, num(e.worst_speed, ".4g")), "num"),
                     (span("bound_ratio", e.bound_ratio, "—" if e.bound_ratio is None else num(e.bound_ratio, ".4f")),
                      "num"),
                     (span("gap", e.gap, "—" if e.gap is None else num(e.gap, ".2g")), "num"),
                     span("scope", e.scope), check, verdict_span(e.passed)])
    results = _table(["site", "body region", "peak force / limit", "peak pressure / limit", "binding",
                      "at γ", "at t [s]", "effective mass there [kg]", "normal speed there [m/s]",
                      "bound / limit, every instant", "largest gap", "covers", "check", "result"],
                     rows, row_attrs=attrs)
    return (f"<h3>What each hazard is checked against</h3>{defs}"
            "<p class=\"note\">M<sub>h</sub>: the body part's mass, ISO/TS 15066 Table A.3 (free, transient contact) "
            "or ∞ (clamped, quasi-static contact). The limits are those checked: Table A.2 less the margin. E*: the "
            "largest energy a collision may transfer and keep both limits (exact contact model).</p>"
            f"<h3>Result per hazard: the worst checked instant, and a bound over every instant</h3>{results}"
            "<p class=\"note\">Ratios are of the predicted peak to the limit checked (≤ 1 passes), the worst over every "
            "checked instant; γ is the normalised position along the path (for a checked trajectory: the fraction of "
            "its duration) and t the time of that instant, where the robot's effective mass and normal speed at the "
            "site are those given (for a whole link segment: at its worst point, in the worst direction). "
            "<i>Bound / limit, every instant</i>: an upper bound of the ratio at every instant between the checked ones "
            "and at every point of a link segment, from the joint motion's exact bounds and the robot's geometry and "
            "inertia (robots.bounds); <i>largest gap</i>: the most it exceeds the larger of the two checked instants "
            "around it (for damped tissue, of the speed ratio v / v_max(μ)). <i>Covers</i>: every instant, or the "
            "checked instants only where no bound is derived (a joint the bounds are not derived for, or a direction "
            "in which the robot's effective mass has no bound).</p>")


_JOINT_UNITS = {"velocity": "rad/s", "acceleration": "rad/s²", "jerk": "rad/s³", "torque": "N m"}


def _joint_table(entries) -> str:
    rows, attrs = [], []
    for i, e in enumerate(entries):
        unit = _JOINT_UNITS.get(e.limit, "")
        rows.append([span("limit", e.limit), span("joint", e.joint),
                     (span("worst_ratio", e.worst_ratio, num(e.worst_ratio, ".4f")), "num"),
                     (span("worst_value", e.worst_value, num(e.worst_value, ".5g")) + f" {unit}", "num"),
                     (span("limit_value", e.limit_value, num(e.limit_value, ".5g")) + f" {unit}", "num"),
                     (span("worst_gamma", e.worst_gamma, num(e.worst_gamma, ".3f")), "num"),
                     (span("worst_time", e.worst_time, num(e.worst_time, ".3f")), "num"),
                     span("scope", getattr(e, "scope", "checked samples")), verdict_span(e.passed)])
        attrs.append(f' data-entry="joint_limits-{i}"')
    return _table(["limit", "worst joint", "|value| / limit", "value there", "limit", "at γ", "at t [s]", "over",
                   "result"], rows, row_attrs=attrs)


def _path_table(entries) -> str:
    rows, attrs = [], []
    for i, e in enumerate(entries):
        rows.append([(span("tolerance", e.tolerance, num(e.tolerance, ".4g")), "num"),
                     (span("max_deviation", e.max_deviation, num(e.max_deviation, ".4g")), "num"),
                     (num(e.ratio, ".4f"), "num"),
                     (span("gamma", e.gamma, num(e.gamma, ".3f")), "num"),
                     (span("time", e.time, num(e.time, ".3f", none="— (grid point)")), "num"),
                     (span("samples", e.samples, str(e.samples)), "num"), verdict_span(e.passed)])
        attrs.append(f' data-entry="path-{i}"')
    return _table(["tolerance [rad]", "largest deviation [rad]", "deviation / tolerance", "at γ", "at t [s]",
                   "samples checked", "result"], rows, row_attrs=attrs)


def _generic_table(kind, entries) -> str:
    """Any other entry kind (e.g. speed and separation zones): every field of its dataclass, as recorded (SI)."""
    names = [f.name for f in dataclasses.fields(entries[0])]
    rows, attrs = [], []
    for i, e in enumerate(entries):
        cells = []
        for n in names:
            v = getattr(e, n)
            if n == "passed":
                cells.append(verdict_span(v))
            elif isinstance(v, (float, int)) and not isinstance(v, bool):
                cells.append((span(n, v, num(v, ".4g")), "num"))
            else:
                cells.append(span(n, v, "—" if v is None else str(v)))
        rows.append(cells)
        attrs.append(f' data-entry="{esc(kind)}-{i}"')
    return _table([esc(n.replace("_", " ")) for n in names], rows, row_attrs=attrs)


_ZONE_UNITS = ("speed ratio: closing speed / v_allow(d); distances [m], speeds [m/s]; force and pressure ratios of the "
               "contact the site would make if it braked as modelled")


def _entries_sections(cert, hazards, limit_set) -> str:
    out = []
    pfl = cert.of("pfl")
    if pfl:
        out.append(f'<section id="hazards"><h2>Power and force limiting: every hazard</h2>'
                   f"{_hazard_tables(pfl, hazards, limit_set)}</section>")
    jl = cert.of("joint_limits")
    if jl:
        out.append('<section id="joint-limits"><h2>Joint limits</h2>'
                   "<p>The robot's own joint velocity and acceleration limits over every instant of the motion (the exact "
                   "largest value over every piece of the trajectory, both sides of every junction) and, when given, "
                   f"its torque limits at the checked instants.</p>{_joint_table(jl)}</section>")
    path = cert.of("path")
    if path:
        out.append('<section id="corridor"><h2>Path corridor</h2><p>Every checked configuration within the path '
                   "tolerance (largest joint difference) of the polyline through the waypoints.</p>"
                   f"{_path_table(path)}</section>")
    known = {"pfl", "joint_limits", "path"}
    for kind in dict.fromkeys(e.kind for e in cert.entries):
        if kind in known:
            continue
        title = {"ssm": "Speed and separation monitoring: every (site, zone)",
                 "stream": "The commands as the controller checks them"}.get(kind, f"Entries: {kind}")
        note = (f'<p class="note">{esc(_ZONE_UNITS)}.</p>' if kind == "ssm" else
                '<p class="note">Backward differences of the commanded positions over one controller period '
                "(velocity [rad/s], acceleration [rad/s^2], jerk [rad/s^3]) against the controller's limits less its "
                "margin, and rest at both ends.</p>" if kind == "stream" else "")
        out.append(f'<section id="entries-{esc(kind)}"><h2>{esc(title)}</h2>{note}'
                   f"{_generic_table(kind, cert.of(kind))}</section>")
    return "\n".join(out)


# --------------------------------------------------------------------------------------------- verdict


def _where(e) -> str:
    if e.kind == "pfl":
        what = "force" if e.force_ratio >= e.pressure_ratio else "pressure"
        return (f"{what} at site <strong>{esc(e.site)}</strong> on <strong>{esc(e.label)}</strong>, "
                f"γ = {num(e.worst_gamma, '.3f')}, t = {num(e.worst_time, '.3f')} s")
    if e.kind == "joint_limits":
        return (f"the {esc(e.limit)} of joint <strong>{esc(e.joint)}</strong>, γ = {num(e.worst_gamma, '.3f')}, "
                f"t = {num(e.worst_time, '.3f')} s")
    if e.kind == "path":
        return f"the path corridor, γ = {num(e.gamma, '.3f')}"
    if e.kind == "ssm":
        return f"site <strong>{esc(e.site)}</strong> and zone <strong>{esc(e.zone)}</strong>, t = {num(e.worst_time, '.3f')} s"
    return esc(e.kind)


#: The order a verdict gives the kinds of check in: the collision result first.
_KIND_ORDER = ("pfl", "ssm", "path", "joint_limits")
_KIND_WORDS = {"pfl": "collision (power and force limiting)", "joint_limits": "joint limits",
               "path": "path corridor", "ssm": "speed and separation monitoring"}
#: A ratio at or above this is reported as at its limit (the retime times the motion to touch the binding limit).
AT_LIMIT = 0.999


def _failed_line(e) -> str:
    """One entry that is not within its limit, in the report's words."""
    if e.kind == "pfl":
        what = "force" if e.force_ratio >= e.pressure_ratio else "pressure"
        line = (f"site {e.site} on {e.label}: the predicted peak {what} is {num(e.sampled_ratio, '.4f')} × its limit "
                f"at t = {num(e.worst_time, '.3f')} s (γ = {num(e.worst_gamma, '.3f')})")
        if e.bound_ratio is not None and e.bound_ratio > max(1.0, e.sampled_ratio):
            line += f"; between the checked instants it may reach {num(e.bound_ratio, '.4f')} ×"
        return line
    if e.kind == "joint_limits":
        return (f"joint {e.joint}: its {e.limit} is {num(e.worst_ratio, '.4f')} × its limit at "
                f"t = {num(e.worst_time, '.3f')} s")
    if e.kind == "path":
        return (f"the path leaves its corridor: {num(e.ratio, '.4f')} × the tolerance at γ = {num(e.gamma, '.3f')}")
    return e.summary()


def _kinds(cert) -> list:
    kinds = list(dict.fromkeys(e.kind for e in cert.entries))
    return sorted(kinds, key=lambda k: _KIND_ORDER.index(k) if k in _KIND_ORDER else len(_KIND_ORDER))


def standing_list(assumptions) -> str:
    """The inputs a verdict rests on (:func:`vsensor_cli.standing.assess`), one item each, most serious first."""
    if not assumptions:
        return ('<div id="standing"><p><strong>This verdict rests on</strong> no input that is assumed, estimated, '
                "defaulted or not conservative.</p></div>")
    items = "".join(f'<li data-assumption="{esc(a.key)}" data-status="{esc(a.status)}"><strong>{esc(a.status)}'
                    f"</strong>: {esc(a.text)}</li>" for a in assumptions)
    bad = sum(a.status == "non-conservative" for a in assumptions)
    head = (f"<p><strong>This verdict rests on</strong> {len(assumptions)} input"
            f"{'' if len(assumptions) == 1 else 's'} that {'is' if len(assumptions) == 1 else 'are'} assumed, "
            "estimated, defaulted or not conservative"
            + (f' — <strong class="fail">{bad} of them not conservative: the verdict may be optimistic</strong>'
               if bad else "") + ":</p>")
    return f'<div id="standing" data-non-conservative="{bad}">{head}<ul>{items}</ul></div>'


def _verdict(cert, what: str, facts, assumptions=(), coverage="") -> str:
    passed = bool(cert.passed)
    cls = "passed" if passed else "failed"
    word = "PASSED" if passed else "FAILED"
    lines = [f'<section id="verdict" class="verdict {cls}" data-passed="{"true" if passed else "false"}">',
             f'<p><span class="word">{word}</span> — {esc(what)}</p>']
    kinds = _kinds(cert)
    if kinds:
        items = []
        for kind in kinds:
            w = max(cert.of(kind), key=lambda e: e.ratio)
            near = (' <span class="note">(at its limit: the motion is timed to touch it, with no reserve beyond '
                    "the margin)</span>" if AT_LIMIT <= w.ratio <= 1.0 else "")
            items.append(f'<li data-kind="{esc(kind)}" data-worst-ratio="{esc(repr(float(w.ratio)))}">'
                         f"{esc(_KIND_WORDS.get(kind, kind))}: worst ratio to its limit "
                         f"<strong>{num(w.ratio, '.4f')}</strong>, {_where(w)}{near}</li>")
        lead = max(cert.of(kinds[0]), key=lambda e: e.ratio)
        lines.append(f'<ul class="results" data-worst-ratio="{esc(repr(float(cert.worst().ratio)))}" '
                     f'data-lead="{esc(kinds[0])}" data-lead-ratio="{esc(repr(float(lead.ratio)))}">'
                     + "".join(items) + "</ul>")
    failed = [e for e in cert.entries if not e.passed]
    if failed:
        lines.append('<p>Not within its limit:</p><ul class="failed">'
                     + "".join(f"<li>{esc(_failed_line(e))}</li>" for e in failed) + "</ul>")
    lines.append(standing_list(assumptions))
    lines.append(coverage)
    lines.append(_kv_table(facts))
    lines.append("</section>")
    return "\n".join(lines)


def coverage_section(hazards, limit_set) -> str:
    """Which ISO/TS 15066 Table A.2 body areas the check covered, and why each other one was not checked (each a
    ``data-area`` span with its ``data-reason``: ``contact``, Table A.2 gives no limits for the contact type; ``spec``,
    the spec does not list it)."""
    import vsensor as vs

    if not hazards:
        return ""
    checked = list(dict.fromkeys(getattr(h.region, "iso_area", None) for h in hazards))
    groups = {"contact": [], "spec": []}
    for number, area in enumerate(vs.iso.BODY_AREAS, 1):
        if area in checked:
            continue
        try:
            allowed = vs.regions.allows(vs.regions.body_region(area), limit_set) if limit_set else True
        except ValueError:
            allowed = True
        reason = "spec" if allowed else "contact"
        groups[reason].append(f'<span data-area="{esc(area)}" data-reason="{reason}">{number} '
                              f"{esc(area.replace('_', ' '))}</span>")
    n = len([a for a in checked if a in vs.iso.BODY_AREAS])
    parts = [f"<strong>Coverage</strong>: {n} of the {len(vs.iso.BODY_AREAS)} ISO/TS 15066 Table A.2 body areas "
             f"checked ({esc(', '.join(a.replace('_', ' ') for a in checked if a))})."]
    if groups["contact"]:
        parts.append(f"Not checked, Table A.2 giving no {esc(limit_set)} limits there (the contact is not permitted): "
                     + ", ".join(groups["contact"]) + ".")
    if groups["spec"]:
        parts.append("Not checked, not in the spec: " + ", ".join(groups["spec"]) + ".")
    return f'<div id="coverage" data-checked="{n}"><p>' + " ".join(parts) + "</p></div>"


# ----------------------------------------------------------------------------------------- assumptions


def _robot_assumptions(robot, settings) -> str:
    names = list(getattr(robot, "joint_names", ())) if robot is not None else []
    arm = list(settings.get("armature_kg_m2", []))
    jl = settings.get("joint_limits") or {}
    if isinstance(jl, list):
        jl = jl[0] if jl else {}
    if len(names) != len(arm):
        names = [f"joint {i + 1}" for i in range(len(arm))]
    position = settings.get("position_limits_rad")
    if position is None and robot is not None and hasattr(robot, "position_limits"):
        position = [[float(a) if math.isfinite(a) else None for a in row] for row in np.asarray(robot.position_limits)]
    rows = []
    for i, n in enumerate(names):
        def pick(key):
            v = jl.get(key)
            return num(v[i], ".4g") if isinstance(v, list) and i < len(v) else "—"

        if isinstance(position, list) and i < len(position):
            lo, hi = position[i]
            limits = ("none (continuous joint)" if lo is None and hi is None else
                      f"{num(lo, '.4g')} … {num(hi, '.4g')}")
        else:
            limits = "—"
        rows.append([esc(n), (esc(limits), "num"), (num(arm[i], ".4g"), "num"), (pick("velocity_limit"), "num"),
                     (pick("acceleration_limit"), "num"), (pick("torque_limit"), "num")])
    joints = _table(["joint", "position limits [rad]", "motor (reflected) inertia [kg m²]", "velocity limit [rad/s]",
                     "acceleration limit [rad/s²]", "torque limit [N m]"], rows)
    rated = settings.get("rated_payload_kg")
    facts = [("robot", esc(settings.get("robot", "—"))),
             ("parameters and their sources", mark_assumed(settings.get("robot_sources", "—"))),
             ("payload on the model", f"{num(settings.get('payload_kg', 0.0), '.4g')} kg (rated payload: "
                                      f"{'unknown' if rated is None else num(rated, '.4g') + ' kg'})")]
    if jl:
        facts.append(("joint-limit check tolerance", f"relative {num(jl.get('tolerance'), '.3g')}"))
    pv = settings.get("position_velocity")
    if isinstance(pv, dict):
        facts.append(("position-dependent joint velocity limits",
                      esc(f"min(cap, max(0, -c + sqrt(k (q_upper - q)))) - {pv.get('tolerance_rad_s')} rad/s towards "
                          f"the upper limit, mirrored towards the lower one, checked at every sample; cap "
                          f"{pv.get('cap_rad_s')} rad/s, c {pv.get('c_rad_s')} rad/s, k {pv.get('k_rad_s2')} rad/s², "
                          f"q_upper {pv.get('q_upper_rad')} rad, q_lower {pv.get('q_lower_rad')} rad "
                          f"({pv.get('source')})")))
    jerk = settings.get("jerk_limit_rad_s3")
    bounded = (settings.get("joint_limits") or {}).get("jerk_limit") if isinstance(settings.get("joint_limits"),
                                                                                     dict) else None
    if jerk is not None:
        facts.append(("joint jerk limits of the controller", esc(
            f"{[float(f'{j:.7g}') for j in jerk]} rad/s³ " + (
                f"(the timing is jerk-limited to {[float(f'{j:.7g}') for j in bounded]} rad/s³, over every instant)"
                if bounded is not None else "(recorded; this timing does not bound jerk)"))))
    elif bounded is not None:
        facts.append(("joint jerk limits", esc(f"{[float(f'{j:.7g}') for j in bounded]} rad/s³, given by the user: the "
                                               f"timing is jerk-limited over every instant")))
    assumed = settings.get("robot_assumptions") or []
    if assumed:
        facts.append(("robot parameters <mark>assumed</mark>", "<br>".join(
            esc(f"{a.get('parameter')}: {a.get('value')} {a.get('unit')} ({a.get('reason')})") for a in assumed)))
    return (f"<h3>Robot model</h3>{_kv_table(facts)}{joints}"
            "<p class=\"note\">The motor (reflected) inertia counts in the effective mass: an under-estimate makes the "
            "certificate not conservative; where it is assumed it errs high.</p>")


def _region_assumptions(settings, hazards) -> str:
    pfl = settings.get("pfl")
    pfl = pfl if isinstance(pfl, dict) else (pfl[0] if isinstance(pfl, list) and pfl else settings)
    models = pfl.get("models") or {}
    rows, sources = [], {}
    for label, m in models.items():
        rows.append([esc(label), esc(shape_text(m.get("impactor", "—"))), esc(shape_text(m.get("surface", "—"))),
                     esc(m.get("orientation") or "—"),
                     (num(1e3 * m["tissue_thickness_m"], ".4g") if m.get("tissue_thickness_m") is not None else "—",
                      "num"),
                     esc(shape_text(m.get("tissue_law", "—"))),
                     (num(m.get("tissue_damping_s_per_m"), ".3g"), "num"),
                     (num(m.get("shape_factor"), ".5g"), "num"), esc(m.get("check", "—"))])
        region = label.rpartition("/")[2].split(" (")[0]
        sources.setdefault(region, m.get("region_source", "—"))
    table = _table(["hazard (site/region)", "impactor (robot site)", "body surface", "orientation",
                    "tissue thickness [mm]", "tissue law", "tissue damping [s/m]", "shape factor λ", "check"], rows)
    src = _kv_table([(esc(r), mark_assumed(s)) for r, s in sources.items()])
    return (f"<h3>Contact model: impactor, body region, tissue</h3>{table}"
            f"<h3>Body regions: geometry, mass, limits and tissue calibration, with their sources</h3>{src}")


def _spec_assumptions(settings) -> str:
    pfl = settings.get("pfl")
    pfl = pfl if isinstance(pfl, dict) else (pfl[0] if isinstance(pfl, list) and pfl else settings)
    contact = pfl.get("contact")
    facts = [("contact", esc(f"{contact}: " + ("free body part with its ISO/TS 15066 Table A.3 mass"
                                               if contact == "transient" else "clamped (M_h = ∞)")
                             if contact else "—")),
             ("limit set", esc(f"{pfl.get('limits', '—')} (ISO/TS 15066:2016 Annex A, Table A.2)")),
             ("margin", esc(f"{100 * float(pfl.get('margin') or 0.0):g} % off both limits")),
             ("collision direction", esc(pfl.get("mode", "—"))),
             ("person's position (fixed direction)", esc(pfl.get("human_position_m") or "—")),
             ("tissue damping (spec)", esc(f"{pfl.get('damping_s_per_m')} s/m" if pfl.get("damping_s_per_m")
                                           else "none given: the body regions' own tissue (presets: elastic)"))]
    return f"<h3>Safety spec</h3>{_kv_table(facts)}"


def _solver_assumptions(settings) -> str:
    pfl = settings.get("pfl")
    pfl = pfl if isinstance(pfl, dict) else (pfl[0] if isinstance(pfl, list) and pfl else settings)
    facts = [("solver", esc(pfl.get("solver", "—"))),
             ("planner's energy margin", esc(f"the TOPP-RA bound keeps the transferable energy at (1 − "
                                             f"{settings.get('energy_margin', '—')}) × E*; the certificate checks the "
                                             "limits themselves")),
             ("ISO/TS 15066 values", "ISO/TS 15066:2016 Annex A, Tables A.2 (limits) and A.3 (masses, K) via public "
                                     "reproductions, cross-checked (vsensor.iso)")]
    for label, m in (pfl.get("models") or {}).items():
        if m.get("check_error_bound") is not None:
            facts.append((esc(f"{label}: damped check error bound"),
                          esc(f"v_max may be up to {m['check_error_bound']:.3g} (relative) below the exact value "
                              "(never above)")))
        if m.get("surrogate"):
            facts.append((esc(f"{label}: planning surrogate"), esc(settings_json(jsonable(m["surrogate"])))))
    return f"<h3>Solver and its error bound</h3>{_kv_table(facts)}"


_SAMPLING_WORDS = {"samples_per_interval": "samples per TOPP-RA grid interval", "rate_hz": "check rate [Hz]",
                   "interpolation": "interpolation between the samples", "note": "note",
                   "gridpoints": "TOPP-RA grid points", "output_rate_hz": "output sample rate [Hz]",
                   "path_tolerance_rad": "path tolerance [rad]"}


def interpolation_used(settings) -> str:
    """The interpolation a certificate's settings record, of the one path it checked: the planned trajectory's
    general text (a spline through the waypoints, or with a path tolerance the blended polyline) made the one used."""
    text = str(settings.get("interpolation", "—"))
    import planner.engine as engine

    if text == getattr(engine, "TOPPRA_INTERPOLATION", None):
        corridor = isinstance(settings.get("path"), dict) or settings.get("path_tolerance_rad") is not None
        path = ("the waypoints' polyline with circular corner blends within the path tolerance (planner.blend)"
                if corridor else "a toppra cubic spline through the waypoints")
        return (f"the geometric path q(s), {path}, at s(t) with constant sddot per TOPP-RA grid interval (toppra "
                "ParametrizeConstAccel)")
    return text


def _sampling_assumptions(settings) -> str:
    facts = [(esc(words), esc(interpolation_used(settings) if key == "interpolation" else settings[key]))
             for key, words in _SAMPLING_WORDS.items() if key in settings]
    corridor = settings.get("path")
    if isinstance(corridor, dict):
        facts.append(("path corridor", esc(f"tolerance {corridor.get('tolerance_rad')} rad; "
                                           f"{corridor.get('distance', '')}")))
    return f"<h3>Sampling and interpolation</h3>{_kv_table(facts)}" if facts else ""


def _ssm_assumptions(settings) -> str:
    ssm = settings.get("ssm")
    if not ssm:
        return ""
    items = ssm if isinstance(ssm, list) else [ssm]
    parts = []
    for s in items:
        sep = s.get("separation", {})
        parts.append(_kv_table([(esc(k), esc(v)) for k, v in sep.items()]
                               + [("contact allowed (PFL)", esc(s.get("pfl"))), ("zones", esc(s.get("zones"))),
                                  ("direction", esc(s.get("direction")))]))
    return "<h3>Speed and separation monitoring</h3>" + "".join(parts)


def _limits_section(extra_items=()) -> str:
    items = "".join(f"<li>{esc(t)}</li>" for t in (*NOT_PROMISED, *extra_items))
    return ('<section id="limitations"><h2>What the certificate says — and what it does not promise</h2>'
            f"<p>{esc(PASSED_MEANS)}</p><p>It does <strong>not</strong> promise:</p><ul>{items}</ul></section>")


def _inputs_section(inputs: ReportInputs | None, robot_name: str, created) -> str:
    inputs = inputs or ReportInputs()
    rows, attrs = [], []
    for role, path in inputs.files:
        if path is None:
            continue
        p = os.fspath(path)
        try:
            from .io import readable

            size, digest = os.path.getsize(readable(p)), file_sha256(p)
        except OSError as exc:
            size, digest = None, f"not readable: {exc.strerror or exc}"
        rows.append([esc(role), f"<code>{esc(os.path.basename(p))}</code><br><span class=\"note\">"
                                f"{esc(os.path.abspath(p))}</span>",
                     (esc("—" if size is None else f"{size} B"), "num"), f"<code>{esc(digest)}</code>"])
        attrs.append(f' data-file="{esc(role)}" data-sha256="{esc(digest)}"')
    files = _table(["role", "file", "size", "SHA-256"], rows, row_attrs=attrs) if rows else \
        "<p>No input files (the report was made from objects in memory).</p>"
    versions = _versions()
    facts = [("robot", esc(robot_name)), ("created", f'<span data-created="{esc(created.isoformat())}">'
                                                     f"{esc(created.strftime('%Y-%m-%d %H:%M:%S %Z'))}</span>"),
             ("software", '<span data-version="' + esc(dict(versions)["vsensor"]) + '">'
              + esc(", ".join(f"{k} {v}" for k, v in versions)) + "</span>")]
    if inputs.command:
        facts.append(("command", f"<code>{esc(inputs.command)}</code>"))
    return f'<section id="inputs"><h2>Inputs</h2>{files}{_kv_table(facts)}</section>'


# --------------------------------------------------------------------------------------------- figures


@dataclass(frozen=True)
class Figure:
    """A figure of the report: its PNG bytes (or None when it could not be made) and its caption."""

    name: str
    caption: str
    png: bytes | None = None


def figure_from_file(path, caption: str) -> Figure:
    from .io import readable

    try:
        with open(readable(path), "rb") as fh:
            return Figure(os.path.basename(path), caption, fh.read())
    except OSError:
        return Figure(os.path.basename(os.fspath(path)), caption, None)


def _figures_section(figures) -> str:
    figures = list(figures)
    if not figures:
        return '<section id="figures"><h2>Figures</h2><p>No figures were made for this report.</p></section>'
    out = ['<section id="figures"><h2>Figures</h2>']
    for k, f in enumerate(figures, 1):
        if f.png is None:
            out.append(f'<p class="fail">Fig. {k} ({esc(f.name)}) was not written and is missing from this report.</p>')
            continue
        if not f.png.startswith(b"\x89PNG\r\n\x1a\n"):
            raise ValueError(f"figure {f.name!r} is not a PNG image")
        data = base64.b64encode(f.png).decode("ascii")
        out.append(f'<figure id="fig-{k}" data-name="{esc(f.name)}"><img src="data:image/png;base64,{data}" '
                   f'alt="{esc(f.caption)}"><figcaption><strong>Fig. {k}</strong> ({esc(f.name)}). {esc(f.caption)}'
                   "</figcaption></figure>")
    out.append("</section>")
    return "\n".join(out)


PROFILES_CAPTION = ("Collision quantities along the path, as in Shin et al. (2019) Fig. 6: (a) the robot's effective "
                    "mass at each site (log axis; above 10 t, a direction the robot's structure blocks, drawn at 10 t "
                    "and marked), (b) the site's speed along the collision normal, (c) the predicted peak force, "
                    "(d) the predicted peak pressure, (e) the larger of peak force / limit and peak pressure / limit, "
                    "the largest value marked and named. {columns} One colour per site (for many sites one colour "
                    "scale along the arm, its bar naming the links, and the worst sites named), one line style per body "
                    "region; black lines are the limits checked, each labelled. Each column has its own scale: the "
                    "force and pressure panels run from 0 to 1.15 × the larger of the highest limit and the highest "
                    "curve, so that a site at its limit is seen at its limit. The curves are evaluated at 600 instants "
                    "evenly spread in time; the tables give the certificate's dense check.")
POSTURES_CAPTION = ("The robot at three positions along the path, with the contact sites (as in Shin et al. (2019) "
                    "Fig. 5); the grey line is the tool's path over the whole motion.")
REPLAY_CAPTION = ("The replay against the human track: (a) the separation d and the protective separation distance S_p "
                  "(ISO/TS 15066 clause 5.5.4, with the PFL-safe contact speed when contact is allowed) of the site "
                  "and tracked point with the least d − S_p at each tick, and the closest separation of any site "
                  "and point; (b) the speed override allowed by the separation condition, aimed at, and applied; "
                  "(c) the progress along the trajectory. Red shading: ticks where the separation allows no motion "
                  "at all (the robot must stop); the legend says how many there were, also when none.")

_CAPTIONS = {"profiles.png": PROFILES_CAPTION.format(columns="Left: before retiming (the time-optimal motion under "
                                                             "the joint limits alone); right: after safety "
                                                             "retiming."),
             "postures.png": POSTURES_CAPTION, "override.png": REPLAY_CAPTION}


# ----------------------------------------------------------------------------------------------- pages


def _css_string(text) -> str:
    """``text`` as a CSS string literal (for the print header's ``content``)."""
    t = " ".join(str(text).split()).replace("\\", "\\\\").replace('"', '\\"')
    return f'"{t}"'


#: The printed page's margins [mm] (left, top, right, bottom): the running header and the page numbers sit in them.
#: A browser prints with them by default (its "default" margins are the page's CSS ones); a tool that sets its own
#: margins (Qt WebEngine's printToPdf) should pass these.
PRINT_MARGINS_MM = (12.0, 18.0, 12.0, 17.0)


def print_css(header: str, header_right: str, footer: str) -> str:
    """The print layout's running header and page numbers (CSS page-margin boxes): ``header`` top left,
    ``header_right`` top right, ``footer`` bottom left, "page N of M" bottom right."""
    left, top, right, bottom = PRINT_MARGINS_MM
    return (f"@page {{ size: A4; margin: {top:g}mm {right:g}mm {bottom:g}mm {left:g}mm;\n"
            f"  @top-left {{ content: {_css_string(header)}; font-size: 7.5pt; color: #444; }}\n"
            f"  @top-right {{ content: {_css_string(header_right)}; font-size: 7.5pt; color: #444; }}\n"
            f"  @bottom-left {{ content: {_css_string(footer)}; font-size: 7.5pt; color: #444; }}\n"
            '  @bottom-right { content: "page " counter(page) " of " counter(pages); font-size: 7.5pt; color: #444; }\n'
            "}\n")


def _page(title, subtitle, body_sections, nav, *, running=None) -> str:
    """The document: ``running`` is ``(header, header_right, footer)`` of the printed pages (default: the title)."""
    toc = "".join(f'<li><a href="#{esc(a)}">{esc(t)}</a></li>' for a, t in nav)
    header, right, footer = running or (title, "", f"vsensor {package_version()}")
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<meta name=\"generator\" content=\"vsensor {esc(package_version())}\">\n"
            f"<title>{esc(title)}</title>\n<style>{CSS}{print_css(header, right, footer)}</style>\n</head>\n<body>\n"
            f"<header><h1>{esc(title)}</h1><p class=\"subtitle\">{subtitle}</p></header>\n"
            f"<nav><strong>Contents</strong><ol>{toc}</ol></nav>\n"
            + "\n".join(s for s in body_sections if s)
            + "\n<footer>Made by vsensor, a virtual collision sensor and ISO/TS 15066 safety retiming (Shin, Kim, Seo "
              "and Rhim, Sensors 2019, 19(19), 4328). A design-stage prediction: the limits are to be verified by "
              "measurement on the real application.</footer>\n</body>\n</html>\n")


_COVER_WORDS = {"cell": ("robot cell", "--cell"), "application": ("application", "--application"),
                "task": ("task", "--task"), "assessor": ("prepared by (assessor)", "--assessor"),
                "revision": ("revision", "--revision")}


def cover_section(cover, subject: str, robot_name: str, created, document: str) -> str:
    """The cover block: what the report is about (cell, application, task, robot, program), who prepared it,
    revision and date; a field not given is left blank to fill in by hand."""
    cover = cover or Cover()
    rows = []
    for key in ("cell", "application", "task"):
        value = getattr(cover, key)
        rows.append((esc(_COVER_WORDS[key][0]), f'<span data-cover="{key}">{esc(value)}</span>' if value else
                     f'<span data-cover="{key}" class="blank">not given ({esc(_COVER_WORDS[key][1])})</span>'))
    rows += [("robot", esc(robot_name)), ("subject", esc(subject)), ("document", esc(document))]
    for key in ("assessor", "revision"):
        value = getattr(cover, key)
        rows.append((esc(_COVER_WORDS[key][0]), f'<span data-cover="{key}">{esc(value)}</span>' if value else
                     f'<span data-cover="{key}" class="blank">not given ({esc(_COVER_WORDS[key][1])})</span>'))
    rows.append(("date", f'<span data-cover="date">{esc(created.strftime("%Y-%m-%d"))}</span>'))
    return '<section id="cover"><table class="cover"><tbody>' + "".join(
        f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows) + "</tbody></table></section>"


def signoff_section(cover) -> str:
    """The sign-off table: prepared, reviewed, approved, each with name, signature and date to fill in."""
    cover = cover or Cover()
    rows = "".join(f'<tr data-signoff="{role}"><th>{esc(words)}</th><td>{esc(name or "")}</td><td></td><td></td>'
                   "</tr>" for role, words, name in (("prepared", "prepared by", cover.assessor),
                                                     ("reviewed", "reviewed by", None),
                                                     ("approved", "approved by", None)))
    return ('<section id="sign-off"><h2>Sign-off</h2><table class="signoff"><thead><tr><th></th><th>name</th>'
            f"<th>signature</th><th>date</th></tr></thead><tbody>{rows}</tbody></table>"
            '<p class="note">Signing confirms that the verdict above, with the inputs it rests on, was reviewed for '
            "this cell and application; the limits are still to be verified by measurement on the real application "
            "(ISO/TS 15066).</p></section>")


def _created(inputs):
    c = inputs.created if inputs is not None and inputs.created is not None else None
    return c or datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0)


def _nav(extra=()):
    return [("cover", "Cover"), ("verdict", "Verdict"), ("sign-off", "Sign-off"), *extra, ("figures", "Figures"),
            ("assumptions", "Assumptions and sources"), ("limitations", "What the certificate does not promise"),
            ("inputs", "Inputs"), ("settings", "Appendix: settings")]


def _running(title_short, subject, cover, created):
    """The printed pages' running header (left, right) and footer."""
    cover = cover or Cover()
    left = f"{title_short} · {subject}" + (f" · rev. {cover.revision}" if cover.revision else "")
    right = cover.cell or ""
    footer = f"vsensor {package_version()} · {created.strftime('%Y-%m-%d')}"
    return left, right, footer


def _document_id(subject, created) -> str:
    return f"{subject}, {created.strftime('%Y-%m-%d %H:%M %Z')}"


def _certificate_page(title, what, subject, robot, cert, hazards, facts, figures, inputs, settings=None,
                      assumptions=None, spec=None) -> str:
    settings = cert.settings if settings is None else settings
    created = _created(inputs)
    cover = inputs.cover if inputs is not None else None
    pfl = settings.get("pfl")
    pfl = pfl if isinstance(pfl, dict) else (pfl[0] if isinstance(pfl, list) and pfl else settings)
    if assumptions is None:
        from .standing import assess

        assumptions = assess(robot, spec, hazards)
    extra = [(a, t) for a, t, kind in (("hazards", "Power and force limiting", "pfl"),
                                       ("joint-limits", "Joint limits", "joint_limits"),
                                       ("corridor", "Path corridor", "path")) if cert.of(kind)]
    extra += [(f"entries-{k}", "Speed and separation monitoring" if k == "ssm" else k)
              for k in dict.fromkeys(e.kind for e in cert.entries) if k not in ("pfl", "joint_limits", "path")]
    section = ('<section id="assumptions"><h2>Assumptions and sources</h2>'
               "<p>Everything the certificate assumes, with where each value comes from; "
               "<mark>assumed</mark> and <mark>estimated</mark> values are marked.</p>"
               + _robot_assumptions(robot, settings)
               + (_region_assumptions(settings, hazards) + _spec_assumptions(settings) + _solver_assumptions(settings)
                  if cert.of("pfl") or "models" in pfl else "")
               + _sampling_assumptions(settings) + _ssm_assumptions(settings) + "</section>")
    robot_name = settings.get("robot", getattr(robot, "name", "—"))
    subtitle = (f"{esc(subject)} · robot {esc(robot_name)} · "
                f"{esc(created.strftime('%Y-%m-%d %H:%M %Z'))} · vsensor {esc(package_version())}")
    coverage = coverage_section(hazards, pfl.get("limits")) if cert.of("pfl") else ""
    return _page(title, subtitle,
                 [cover_section(cover, subject, robot_name, created, _document_id(subject, created)),
                  _verdict(cert, what, facts, assumptions, coverage), signoff_section(cover),
                  _entries_sections(cert, hazards, pfl.get("limits")),
                  _figures_section(figures), section, _limits_section(),
                  _inputs_section(inputs, robot_name, created),
                  _settings_appendix(settings)], _nav(extra),
                 running=_running("Safety report", subject, cover, created))


def _what_checked(cert) -> str:
    n_pfl, n_jl = len(cert.of("pfl")), len(cert.of("joint_limits"))
    parts = []
    if n_pfl:
        parts.append(f"{n_pfl} hazards (site, body region) against the ISO/TS 15066 force and pressure limits")
    if n_jl:
        parts.append(f"{n_jl} joint limits")
    if cert.of("path"):
        parts.append("the path corridor")
    if cert.of("ssm"):
        parts.append(f"{len(cert.of('ssm'))} (site, zone) separation checks")
    return (" and ".join([", ".join(parts[:-1]), parts[-1]]) if len(parts) > 1 else (parts[0] if parts else
                                                                                    "nothing")) + \
        f", at {cert.samples} instants"


def retime_report(robot, result, spec, *, certificate=None, figures=(), inputs: ReportInputs | None = None,
                  settings=None, subject=None, assumptions=None) -> str:
    """The HTML text of the safety report of a retiming.

    Parameters
    ----------
    robot : robots.Robot
    result : planner.RetimeResult
    spec : planner.SafetySpec
        The spec of the retiming (its hazards are named in the report).
    certificate : planner.Certificate, optional
        The certificate the report is about; default ``result.certificate`` (the dense check of the planned
        trajectory). ``vsensor retime --report`` passes that of the written samples: the report's durations and
        instants are then those of the written samples, the planned ones labelled as such.
    figures : sequence of Figure
    inputs : ReportInputs, optional
    settings : dict, optional
        The settings to record (default the certificate's), e.g. with the command line's additions
        (``time_scale``, ``output_rate_hz`` of written samples).
    subject : str, optional
        What the report is about, for its subtitle (default: the path's file name, else "a retimed path").
    assumptions : sequence of vsensor_cli.standing.Assumption, optional
        What the verdict rests on (default :func:`vsensor_cli.standing.assess` of the robot and spec).

    Returns
    -------
    str
    """
    cert = result.certificate if certificate is None else certificate
    if cert is None:
        raise ValueError("the result has no certificate to report")
    kinematic = result.kinematic_duration
    written = certificate is not None and certificate is not result.certificate
    extra = settings or {}
    scale = extra.get("time_scale") if written else None
    facts = [("checked", esc(_what_checked(cert)))]
    if scale is not None:
        rate = extra.get("output_rate_hz")
        duration = result.duration * scale
        facts += [("duration of the written trajectory",
                   f'<span data-fact="duration" data-value="{esc(repr(float(duration)))}">{num(duration, ".4g")} s'
                   f"</span>" + esc(f" ({num(100 * (duration / kinematic - 1.0), '+.1f')} % on the kinematic-only "
                                    "duration)")),
                  ("written samples", esc((f"at {rate:g} Hz, " if rate else "")
                                          + (f"the planned timing slowed by {100 * (scale - 1):.3g} % so that their "
                                             "interpolation passes" if scale > 1 else "the planned timing as it is")
                                          + f"; interpolated as {cert.settings.get('interpolation', '—')}")),
                  ("planned (TOPP-RA) duration", esc(f"{num(result.duration, '.4g')} s, {result.iterations} TOPP-RA "
                                                     "run(s); its own certificate: "
                                                     f"{'passed' if result.certificate.passed else 'FAILED'}, worst "
                                                     f"ratio {num(result.certificate.worst().ratio, '.4f')}"))]
    else:
        facts += [("safe duration",
                   f'<span data-fact="duration" data-value="{esc(repr(float(result.duration)))}">'
                   f"{num(result.duration, '.4g')} s</span>"
                   + esc(f" ({num(100 * result.cycle_time_loss, '+.1f')} % on the kinematic-only duration)")),
                  ("TOPP-RA runs", esc(result.iterations))]
        if written:
            facts.append(("planned trajectory's own certificate",
                          esc(f"{'passed' if result.certificate.passed else 'FAILED'}, worst ratio "
                              f"{num(result.certificate.worst().ratio, '.4f')}")))
    facts.insert(1, ("kinematic-only duration", f"{num(kinematic, '.4g')} s (the joint limits alone)"))
    subject = subject or _subject(inputs, "a retimed path")
    what = ("every checked instant of the retimed motion is within every limit listed below" if cert.passed else
            "the retimed motion exceeds a limit listed below")
    return _certificate_page("Safety report: power and force limiting (ISO/TS 15066)", what, subject, robot, cert,
                             tuple(result.hazards), facts, figures, inputs, settings, assumptions, spec)


def check_report(robot, certificate, spec, *, figures=(), inputs: ReportInputs | None = None, duration=None,
                 settings=None, subject=None, assumptions=None) -> str:
    """The HTML text of the safety report of a checked timed trajectory (:func:`planner.certify_samples`)."""
    import planner

    hazards = planner.resolve(spec, robot)
    facts = [("checked", esc(_what_checked(certificate))),
             ("interpolation", esc(certificate.settings.get("interpolation", "—")))]
    if duration is not None:
        facts.insert(1, ("duration", f'<span data-fact="duration" data-value="{esc(repr(float(duration)))}">'
                                     f"{num(duration, '.4g')} s</span>"))
    subject = subject or _subject(inputs, "a timed trajectory")
    what = ("every checked instant of the trajectory is within every limit listed below" if certificate.passed else
            "the trajectory exceeds a limit listed below")
    return _certificate_page("Safety report: check of a timed trajectory (ISO/TS 15066)", what, subject, robot,
                             certificate, hazards, facts, figures, inputs, settings, assumptions, spec)


def _subject(inputs, default):
    for role, path in (inputs.files if inputs else ()):
        if path is not None and role in ("path", "trajectory"):
            return f"robot program {os.path.basename(os.fspath(path))}"
    return default


# ----------------------------------------------------------------------------------------------- replay

#: Where each default of the separation model comes from (planner.ssm.separation).
SEPARATION_SOURCES = {
    "human_speed": ("human approach speed v_h", "m/s", "ISO/TS 15066:2016 clause 5.5.4, from ISO 13855 (K = 1600 mm/s)"),
    "reaction_time": ("reaction time T_r", "s", "ASSUMED: the slow end of the 0.08–0.68 s sensor responses Shin et al. "
                                                "(2019) Sec. 4.1 quote, rounded up; not measured"),
    "deceleration": ("braking deceleration a", "m/s²", "ASSUMED: deliberately modest, not measured; replace by "
                                                       "measured stopping data"),
    "intrusion_distance": ("intrusion distance C", "m", "ISO 13855:2010 clause 6.3 at H = 0 (C = 1200 mm − 0.4 H, the "
                                                        "largest)"),
    "sensor_uncertainty": ("position uncertainty of the person Z_d", "m", "ASSUMED: generous for a 3D sensor; use the "
                                                                          "sensor's data-sheet value"),
    "robot_uncertainty": ("position uncertainty of the robot Z_r", "m", "ASSUMED: tracking and model error; use your "
                                                                        "own figure"),
}


def replay_settings(robot, spec, separation, *, pfl: bool, rate: float, interpolation: str, track_frames: int,
                    track_points: int) -> dict:
    """What a replay assumed, as its report records it (the replay has no certificate of its own)."""
    import planner
    from planner.ssm import separation as sep_mod

    model = sep_mod.separation_model(separation)
    hazards = planner.resolve(spec, robot)
    return {"robot": robot.name, "armature_kg_m2": np.asarray(robot.model.armature).tolist(),
            "payload_kg": float(robot.payload_mass), "rated_payload_kg": robot.rated_payload,
            "robot_sources": robot.sources, "separation": model.summary(), "pfl": bool(pfl), "rate_hz": float(rate),
            "interpolation": interpolation,
            "track": {"frames": int(track_frames), "points": int(track_points),
                      "between_frames": "the person is at the latest frame at or before the tick (the first frame "
                                        "before the track starts, the last after it ends)"},
            "override": "speed_override for the person anywhere within v_h (longest frame interval + 1/rate) of the "
                        "latest frame, ramped within the joint velocity and acceleration limits",
            "spec": {"sites": spec.sites, "body_region": spec.body_region, "contact": spec.contact,
                     "limits": spec.limit_set, "margin": spec.margin},
            "joint_limits": {"velocity_limit": np.asarray(robot.velocity_limit).tolist(),
                             "acceleration_limit": np.asarray(robot.acceleration_limit).tolist()},
            "models": {f"{h.site}/{h.label}": {"human_mass_kg": h.human_mass, "force_limit_N": h.force_limit,
                                               "pressure_limit_Pa": h.pressure_limit, "energy_budget_J": h.energy_budget,
                                               "region_source": h.region.source} for h in hazards}}


def separation_assumptions(model) -> tuple:
    """The separation model's terms at their assumed defaults (:data:`SEPARATION_SOURCES`), as verdict items."""
    from planner.ssm import separation as sep_mod

    from .standing import Assumption

    out = []
    for key, (words, unit, source) in SEPARATION_SOURCES.items():
        if key == "deceleration" and model.stopping is not None:
            continue
        value = getattr(model, key)
        if value == getattr(sep_mod.DEFAULT_SEPARATION, key) and "ASSUMED" in source:
            out.append(Assumption(f"separation_{key}", "assumed", f"{words} = {value:g} {unit}: {source}", value))
    return tuple(out)


def replay_report(robot, run, spec, separation=None, *, pfl: bool = True, sep=None, figures=(),
                  inputs: ReportInputs | None = None, nominal_duration: float | None = None, rate: float | None = None,
                  settings: dict | None = None, subject=None, assumptions=None) -> str:
    """The HTML text of the report of a speed and separation monitoring replay (:func:`planner.ssm.replay`)."""
    import planner
    from planner.ssm import separation as sep_mod

    model = sep_mod.separation_model(separation)
    created = _created(inputs)
    k, t = run.override, run.t
    stop = run.allowed <= 1e-12
    held, within = run.separation_held, run.within_limits
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    passed = run.passed
    cls, word = ("passed", "PASSED") if passed else ("failed", "FAILED")
    what = ("the trajectory finished and, at every controller tick, every closing speed was within the allowed speed "
            "for the latest frame and every joint within its limits" if passed else
            "the replay did not keep the separation condition and the joint limits at every tick, or did not finish")
    i = int(np.argmin(k))
    facts = [("finished", span("finished", bool(run.finished),
                               f"yes, after {num(t[-1], '.4g')} s" if run.finished else
                               f"NO: cut off at {num(run.time_limit, '.4g')} s")),
             ("nominal duration", f"{num(nominal_duration, '.4g')} s" if nominal_duration is not None else "—"),
             ("separation condition", span("separation_held", bool(held.all()),
                                           "held at every tick" if held.all() else
                                           f"NOT held at {int((~held).sum())} ticks")),
             ("joint limits", span("within_limits", bool(within.all()),
                                   "held at every tick" if within.all() else
                                   f"NOT held at {int((~within).sum())} ticks")),
             ("must stop", span("must_stop_ticks", int(stop.sum()),
                                f"{int(stop.sum())} ticks ({num(stop.sum() * dt, '.3g')} s) where the separation allows "
                                "no motion" if stop.any() else "at no tick")),
             ("speed override", f"min {num(k[i], '.4f')} at t = {num(t[i], '.3f')} s; below 1 at "
                                f"{num(100 * float(np.mean(k < 1.0)), '.1f')} % of {t.size} ticks"
                                + (f" at {num(rate, 'g')} Hz" if rate else ""))]
    hazards = planner.resolve(spec, robot)
    if assumptions is None:
        from .standing import assess

        assumptions = assess(robot, spec, hazards)
    assumptions = tuple(assumptions) + separation_assumptions(model)
    verdict = (f'<section id="verdict" class="verdict {cls}" data-passed="{"true" if passed else "false"}">'
               f'<p><span class="word">{word}</span> — {esc(what)}.</p>{standing_list(assumptions)}'
               f"{_kv_table(facts)}</section>")
    cover = inputs.cover if inputs is not None else None
    subject = subject or _subject(inputs, "a replayed trajectory")
    sections = [cover_section(cover, subject, robot.name, created, _document_id(subject, created)), verdict,
                signoff_section(cover)]
    if sep is not None:
        rows = [[esc(s), (num(d, ".4g"), "num"), (num(ins, ".3g"), "num"), (num(r, ".4f"), "num"),
                 verdict_span(r <= 1.0 + 1e-6)]
                for s, d, ins, r in zip(sep.sites, sep.site_closest, sep.site_inside, sep.site_ratio)]
        inside = ("contact is then allowed only at the PFL-safe speed" if pfl else "the robot must then stop")
        sections.append('<section id="separation"><h2>Separation per site</h2>'
                        + _table(["site", "closest separation [m]", "time inside S<sub>p</sub> [s]",
                                  "largest closing speed / allowed speed", "result"], rows)
                        + "<p class=\"note\">Separation: the distance of the site's surface from a tracked point of the "
                          "latest frame. S<sub>p</sub>: the protective separation distance of ISO/TS 15066 clause "
                          f"5.5.4 (stop before contact) at the site's closing speed under the applied override; "
                          f"{esc(inside)}. The allowed speed is v<sub>allow</sub>(d) of the separation model below "
                          "(≤ 1: the separation condition held).</p></section>")
    rows = [[esc(h.site), esc(h.label), ("∞ (clamped)" if math.isinf(h.human_mass) else num(h.human_mass, ".4g"), "num"),
             (num(h.force_limit, ".4g"), "num"), (num(h.pressure_limit / _PA_PER_N_CM2, ".4g"), "num"),
             (num(h.energy_budget, ".4g"), "num")] for h in hazards]
    contact = ("<p>Contact at the PFL-safe speed is allowed: the robot need only slow down to the speed at which a "
               "collision of each site with each body region below keeps its limits.</p>" if pfl else
               "<p>No contact allowed (SSM only): the robot must stop before it reaches the person; the body regions "
               "below are listed for reference.</p>")
    sections.append('<section id="hazards"><h2>Body regions the person may expose</h2>' + contact
                    + _table(["site", "body region", "M<sub>h</sub> [kg]", "force limit [N]", "pressure limit [N/cm²]",
                              "E* [J]"], rows) + "</section>")
    sections.append(_figures_section(figures))
    summary = model.summary()
    rows = []
    for key, (words, unit, source) in SEPARATION_SOURCES.items():
        value = getattr(model, key)
        default = getattr(sep_mod.DEFAULT_SEPARATION, key)
        if key == "deceleration" and model.stopping is not None:
            rows.append([esc(words), "measured stopping data", esc("given")])
            continue
        rows.append([esc(words), (f"{num(value, '.4g')} {esc(unit)}", "num"),
                     mark_assumed(source) if value == default else esc("given for this replay (default "
                                                                        f"{default:g} {unit}: {source})")])
    sep_table = _table(["term", "value", "source"], rows)
    if model.stopping is not None:
        sep_table += _kv_table([(esc(k), esc(v)) for k, v in summary.items() if k.startswith("stopping")])
    settings = settings or {}
    assumptions = ('<section id="assumptions"><h2>Assumptions and sources</h2>'
                   f"<h3>Separation model (ISO/TS 15066 clause 5.5.4)</h3>{sep_table}"
                   + _robot_assumptions(robot, {**settings, "robot": robot.name,
                                                "armature_kg_m2": np.asarray(robot.model.armature).tolist(),
                                                "robot_sources": robot.sources,
                                                "payload_kg": float(robot.payload_mass),
                                                "rated_payload_kg": robot.rated_payload})
                   + "<h3>Body regions and their sources</h3>"
                   + _kv_table([(esc(h.region.name), mark_assumed(h.region.source))
                                for h in {h.region.name: h for h in hazards}.values()])
                   + _kv_table([(esc(k), esc(settings[k])) for k in ("rate_hz", "interpolation", "override")
                                if k in settings])
                   + "</section>")
    sections += [assumptions, _limits_section(),
                 _inputs_section(inputs, robot.name, created),
                 _settings_appendix(settings, "Appendix: the replay's settings, complete")]
    subtitle = (f"{esc(subject)} · robot {esc(robot.name)} · {esc(created.strftime('%Y-%m-%d %H:%M %Z'))} · "
                f"vsensor {esc(package_version())}")
    nav = [("cover", "Cover"), ("verdict", "Verdict"), ("sign-off", "Sign-off")] + (
        [("separation", "Separation per site")] if sep is not None else []) + [
        ("hazards", "Body regions"), ("figures", "Figures"), ("assumptions", "Assumptions and sources"),
        ("limitations", "What the certificate does not promise"), ("inputs", "Inputs"), ("settings", "Appendix")]
    return _page("Safety report: speed and separation monitoring replay (ISO/TS 15066)", subtitle, sections, nav,
                 running=_running("Replay report", subject, cover, created))


# ------------------------------------------------------------------------------------------------ write


def write_html(path, text: str) -> str:
    """Write ``text`` to ``path`` atomically (a temporary file in the same folder, then renamed): a failure leaves
    no partial file and an existing file untouched. Returns the absolute path."""
    from .io import atomic_file

    with atomic_file(path) as fh:
        fh.write(text)
    return os.path.abspath(os.fspath(path))


def write_retime_report(robot, result, spec, out_dir, *, inputs: ReportInputs | None = None, figure_writer=None,
                        certificate=None, settings=None, name: str = "report.html", assumptions=None) -> list:
    """Write the figures of a retiming and its HTML report into ``out_dir`` (created if missing).

    ``figure_writer(robot, result, spec, out_dir)`` (default :func:`vsensor_cli.report.write_report`) writes the
    PNGs; the report embeds each PNG it returns. Returns the paths of the figures and of the report (last).
    """
    from .io import make_dirs

    if figure_writer is None:
        from .report import write_report as figure_writer
    make_dirs(out_dir)
    files = list(figure_writer(robot, result, spec, out_dir) or [])
    figures = [figure_from_file(p, _CAPTIONS.get(os.path.basename(p), os.path.basename(p))) for p in files
               if str(p).lower().endswith(".png")]
    text = retime_report(robot, result, spec, certificate=certificate, figures=figures, inputs=inputs,
                         settings=settings, assumptions=assumptions)
    return files + [write_html(os.path.join(out_dir, name), text)]


def check_figures(robot, certificate, spec, spline, t0: float, t1: float) -> list:
    """The figures of a checked trajectory: its collision quantities and postures (rendered in memory)."""
    import planner

    from . import report

    hazards = planner.resolve(spec, robot)
    prof = report.sample_profiles(robot, spline, t0, t1, hazards, spec.mode, spec.human_position)
    regions = ", ".join(dict.fromkeys(h.label for h in hazards))
    title = (f"{robot.name}: the checked trajectory ({t1 - t0:.2f} s)\n{spec.contact} contact on {regions}, "
             f"{spec.limit_set} ISO/TS 15066 limits, {spec.mode} collision direction"
             + (f", {100 * spec.margin:g} % margin" if spec.margin else ""))
    samples = report.TimedSamples.of(spline, t0, t1)
    return [Figure("profiles.png", PROFILES_CAPTION.format(columns="The checked trajectory, against the fraction of "
                                                                   "its duration."),
                   report.png_bytes(report.profiles_figure(None, prof, title, margin=spec.margin,
                                                           xlabel=r"Fraction of the duration $\gamma$ [-]"))),
            Figure("postures.png", POSTURES_CAPTION.replace("positions along the path", "instants of the trajectory"),
                   report.png_bytes(report.postures_figure(robot, samples, sites=[h.site for h in hazards],
                                                           gamma_name="time fraction",
                                                           worst=report.worst_sites(prof))))]


def write_check_report(path, robot, certificate, spec, spline, t0: float, t1: float, *,
                       inputs: ReportInputs | None = None, settings=None, assumptions=None) -> str:
    """Render the figures of a checked trajectory and write its HTML report to ``path`` (atomically)."""
    figures = check_figures(robot, certificate, spec, spline, t0, t1)
    return write_html(path, check_report(robot, certificate, spec, figures=figures, inputs=inputs, duration=t1 - t0,
                                         settings=settings, assumptions=assumptions))


def write_replay_report(path, robot, run, spec, separation=None, *, pfl: bool = True, sep=None, figures=(),
                        inputs: ReportInputs | None = None, nominal_duration=None, rate=None, settings=None,
                        assumptions=None) -> str:
    """Write the HTML report of a replay to ``path`` (atomically); ``figures`` as :class:`Figure` or PNG paths."""
    figs = [f if isinstance(f, Figure) else figure_from_file(f, _CAPTIONS.get(os.path.basename(f), "")) for f in figures]
    return write_html(path, replay_report(robot, run, spec, separation, pfl=pfl, sep=sep, figures=figs, inputs=inputs,
                                          nominal_duration=nominal_duration, rate=rate, settings=settings,
                                          assumptions=assumptions))
