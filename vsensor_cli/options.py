"""Argument types and the option groups the ``vsensor`` commands share (robot, safety spec, path tolerance,
separation model, the HTML report)."""

from __future__ import annotations

import argparse
import math
import sys

from .common import CONTACTS
from .inputs import BUILT_IN_ROBOTS, SPEC_KEYS


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump), exit status 2."""

    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        sys.exit(2)


def _number(text, what):
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{what} must be a finite number, got {text!r}")
    return v


def positive(text):
    v = _number(text, "value")
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


def nonnegative(text):
    v = _number(text, "value")
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


def _number_list(text, positive_only: bool):
    parts = [p.strip() for p in str(text).split(",") if p.strip()]
    if not parts:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of numbers, got {text!r}")
    out = []
    for p in parts:
        v = _number(p, "every value")
        if (v <= 0) if positive_only else (v < 0):
            raise argparse.ArgumentTypeError(f"every value must be {'> 0' if positive_only else '>= 0'}, "
                                             f"got {p!r} in {text!r}")
        out.append(v)
    return out


def fraction(text):
    v = _number(text, "a fraction")
    if not 0.0 <= v < 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1), got {text!r}")
    return v


def positive_list(text):
    return _number_list(text, positive_only=True)


def nonnegative_list(text):
    return _number_list(text, positive_only=False)


def xyz(text):
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"expected x,y,z in m, got {text!r}")
    return [_number(p, "every coordinate") for p in parts]


#: Highest --rate [Hz]: a bound on input (the check and the output grow with the rate), above the rate at
#: which a robot controller takes trajectory points.
MAX_RATE = 10_000.0


def rate_hz(text):
    v = positive(text)
    if v > MAX_RATE:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_RATE:g} Hz, got {text!r}")
    return v


def _int_at_least(text, minimum, what):
    try:
        v = int(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
    if v < minimum:
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
    return v


def grid_int(text):
    return _int_at_least(text, 3, "an integer >= 3")


def jobs_int(text):
    """``--jobs``: an integer >= 0 or ``auto`` (0 and auto: one worker per CPU core)."""
    if str(text).strip().lower() == "auto":
        return 0
    return _int_at_least(text, 0, "an integer >= 0 or auto")


SEPARATION_OPTIONS = (("human_speed", "--human-speed", "M_PER_S", "human approach speed v_h [m/s] (default 1.6, ISO 13855)"),
                      ("reaction_time", "--reaction-time", "S", "reaction time T_r [s] (default 0.7, assumed)"),
                      ("deceleration", "--deceleration", "M_PER_S2", "braking deceleration a [m/s^2], > 0 "
                                                                    "(default 1.0, assumed)"),
                      ("intrusion_distance", "--intrusion-distance", "M", "intrusion distance C [m] (default 1.2, "
                                                                          "ISO 13855 at H = 0)"),
                      ("sensor_uncertainty", "--sensor-uncertainty", "M", "Z_d [m] (default 0.1, assumed)"),
                      ("robot_uncertainty", "--robot-uncertainty", "M", "Z_r [m] (default 0.02, assumed)"))


def spec_options(p):
    """The safety spec (``--spec`` and the options over it) and the robot options."""
    g = p.add_argument_group("safety spec (options override --spec)")
    g.add_argument("--spec", metavar="FILE", help="YAML/JSON spec file with keys " + ", ".join(SPEC_KEYS))
    g.add_argument("--sites", metavar="A,B,C",
                   help="contact sites and link segments to protect, by name (default: every link segment of the "
                        "robot, every point of each, or its sites if it has no link segments; replay: its sites)")
    g.add_argument("--body-region", dest="body_region", metavar="NAME[,NAME]",
                   help="body-region preset(s) every site may hit, or 'all' (default forehead)")
    g.add_argument("--contact", choices=CONTACTS,
                   help="free body part with its ISO Table A.3 mass (transient) or clamped (quasi-static, default)")
    g.add_argument("--limits", choices=CONTACTS, help="ISO/TS 15066 limit set (default: same as --contact)")
    g.add_argument("--margin", type=fraction, metavar="FRACTION",
                   help="safety margin in [0, 1): certify against (1 - FRACTION) x the ISO/TS 15066 force and pressure "
                        "limits (default 0: the standard's values)")
    g.add_argument("--damping", type=nonnegative, metavar="S_PER_M",
                   help="Hunt-Crossley damping factor d [s/m] of the body tissue (default 0: elastic, the presets' "
                        "value); a damped tissue is planned through a conservative surrogate of its largest safe "
                        "speed and checked with the exact damped model")
    g.add_argument("--mode", choices=("worst", "velocity", "fixed"),
                   help="collision direction: worst (default, conservative), velocity, or fixed (needs --human-position)")
    g.add_argument("--human-position", dest="human_position", metavar="X,Y,Z",
                   help="person's world position [m] for --mode fixed")
    robot_options(p)
    cover_options(p)


def cover_options(p):
    """The report's cover block: what the assessment is of and who made it (also keys of ``--spec``)."""
    g = p.add_argument_group("report cover (the sign-off document; also keys of --spec)")
    for name, words in (("cell", "the robot cell's name or identifier"),
                        ("application", "the collaborative application"),
                        ("task", "the task or robot program this motion belongs to"),
                        ("assessor", "who prepared the assessment"), ("revision", "the document's revision")):
        g.add_argument(f"--{name}", dest=name, metavar="TEXT", help=words)


def robot_options(p):
    """``--robot`` and what modifies it: URDF joints and tool frame, motor inertia, acceleration limits, link radii,
    payload, contact sites."""
    p.add_argument("--robot", default=None, metavar="|".join(BUILT_IN_ROBOTS) + "|FILE.urdf",
                   help="robot model: a built-in one (with its sourced motor inertia) or a URDF file (default ur5; "
                        "vsensor check: the robot of the certificate beside the file, else ur5)")
    p.add_argument("--locked-joints", dest="locked_joints", metavar="NAME[,NAME]",
                   help="URDF joints to hold at their neutral position and remove (e.g. gripper fingers)")
    p.add_argument("--tool-frame", dest="tool_frame", metavar="NAME",
                   help="the URDF's tool (flange) frame, where a payload is fixed (default: its last body frame)")
    p.add_argument("--armature", type=nonnegative_list, metavar="KG_M2[,...]",
                   help="reflected motor inertia [kg m^2] (gear ratio^2 x rotor inertia), one value or one per joint; "
                        "required for a URDF (0: the links' inertia alone, an under-estimate); default for a built-in "
                        "robot: its sourced value or stated estimate")
    p.add_argument("--acceleration-limit", dest="acceleration_limit", type=positive_list, metavar="RAD_S2[,...]",
                   help="joint acceleration limits [rad/s^2], one value or one per joint; required for a URDF (it has "
                        "none); for a built-in robot instead of its own (the UR arms' are not published: pi rad/s^2 is "
                        "assumed and the certificate records it)")
    p.add_argument("--link-radius", dest="link_radius", type=positive, metavar="M",
                   help="outer radius [m] of the URDF links whose collision geometry is a mesh (the others take the "
                        "bounding radius of their cylinders, capsules, spheres or boxes); required when there are any")
    p.add_argument("--payload", type=positive, metavar="KG",
                   help="payload on the tool frame (tool and workpiece) [kg]; needs --payload-radius")
    p.add_argument("--payload-com", dest="payload_com", type=xyz, metavar="X,Y,Z",
                   help="payload centre of mass in the tool frame [m] (default 0,0,0)")
    p.add_argument("--payload-radius", dest="payload_radius", type=nonnegative, metavar="M",
                   help="payload extent from its centre of mass [m]; its inertia is bounded above by mass x radius^2")
    p.add_argument("--site-spacing", dest="site_spacing", type=positive, metavar="M",
                   help="sample contact sites every M metres along the links (default: the robot's own sites; "
                        "0.05 m when it has none)")


def path_tolerance_option(p):
    p.add_argument("--path-tolerance", dest="path_tolerance", type=positive, metavar="RAD",
                   help="geometric path within RAD [rad] (infinity-norm in joint space) of the polyline through the "
                        "waypoints, corners blended: for planner waypoints (sparse, with corners) and for noisy or "
                        "over-dense samples (smoothed within RAD); > 0 (default: the spline through the waypoints)")


HTML_HELP = ("also write the safety report to FILE (.html): one self-contained file that opens without a network "
              "(figures embedded, no scripts): the verdict, every hazard with its ISO/TS 15066 limits [N, N/cm^2] and "
              "worst ratios, the joint limits, every assumption and source, what the check does not promise, the "
              "inputs with their SHA-256; print it to PDF from a browser. Written atomically, whatever the verdict")


def positions_only_option(p):
    p.add_argument("--positions-only", dest="positions_only", action="store_true",
                   help="use the position columns only: the velocities and accelerations are re-derived from them "
                        "(their not-a-knot cubic spline), e.g. for a file whose velocity or acceleration columns are "
                        "refused as contradicting its positions")


CONTROLLER_NAMES = ("franka", "ur", "ur-cb3", "ros2")


def controller_options(p):
    """``--controller`` and ``--jerk-limit``: the commands written for a robot controller, certified as it executes
    them, and the jerk-limited timing."""
    p.add_argument("--controller", choices=CONTROLLER_NAMES,
                   help="write the commands a robot controller takes, certified as it executes them: franka (libfranka: "
                        "positions every 1 ms, at rest at both ends, the stream's backward differences within "
                        "libfranka's velocity, acceleration and jerk limits less its 1e-3; a jerk-limited timing), ur "
                        "(servoj positions at the controller period: 500 Hz e-Series, 125 Hz for a CB3 robot; ur-cb3 "
                        "forces 125 Hz), ros2 (joint_trajectory_controller: positions, velocities and accelerations, "
                        "a quintic per segment, last point at rest; jerk-limited when the robot has a jerk limit or "
                        "--jerk-limit is given). Default: the samples at --rate, interpolated as a quintic")
    p.add_argument("--jerk-limit", dest="jerk_limit", type=positive_list, metavar="RAD_S3[,...]",
                   help="joint jerk limits [rad/s^3], one value or one per joint: the timing gets a continuous "
                        "acceleration with every joint jerk within them, at rest at both ends, never faster than the "
                        "jerk-free certified timing; instead of the robot's own (the Panda's and the FR3's, from "
                        "libfranka; Universal Robots and KUKA publish none)")

