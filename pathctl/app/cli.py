"""The ``pathctl`` command line: its parser (each option written once) and :func:`main`.

What each command does is in :mod:`pathctl.app.commands`.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from pathctl import __version__
from pathctl.app import commands
from pathctl.exceptions import PathctlError, native_message, one_line
from pathctl.interrupts import ctrl_c_on_termination, last_signal, received


def _number(kind: type, lo: float, what: str, strict: bool = True) -> Callable[[str], Any]:
    """An argparse type: a finite number of ``kind`` above ``lo`` (or at least, if not strict)."""

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
        finite = value == value and value not in (float("inf"), float("-inf"))
        if not finite or not (value > lo if strict else value >= lo):
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}")
        return value

    return parse


POSITIVE_INT = _number(int, 0, "a whole number >= 1")
POSITIVE_FLOAT = _number(float, 0.0, "a positive number")
COUNT = _number(int, 0, "a whole number >= 0", strict=False)


def _overrides(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help=help + "; repeatable",
    )


def _out(p: argparse.ArgumentParser, default: str | None, help: str | None = None) -> None:
    p.add_argument("--out", default=default, help=help or f"output folder (default {default})")


def _progress(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _duration(p: argparse.ArgumentParser, default: float | None, help: str) -> None:
    p.add_argument("--duration", type=POSITIVE_FLOAT, default=default, help=help)


def _pool(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=POSITIVE_INT, help="local processes (default: all cores)")
    p.add_argument("--dask", metavar="ADDRESS", help="a Dask scheduler address, or 'local'")


def _seeds(p: argparse.ArgumentParser, default: int, per: str) -> None:
    p.add_argument(
        "--seeds", type=POSITIVE_INT, default=default, help=f"seeds per {per} (default {default})"
    )


def _seconds(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument("--seconds", type=POSITIVE_FLOAT, help=help)


def _result(p: argparse.ArgumentParser) -> None:
    p.add_argument("result", help="results.npz written by `pathctl run`")


def _command(
    sub: argparse._SubParsersAction,
    name: str,
    func: Callable[[argparse.Namespace], int],
    help: str,
    description: str,
) -> argparse.ArgumentParser:
    p = sub.add_parser(name, help=help, description=description)
    p.set_defaults(func=func)
    return p


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command; the CLI reference in the docs is generated from it."""
    parser = argparse.ArgumentParser(
        prog="pathctl",
        description="Path following for robot manipulators (Dyba & Mazur): curves, local frames,"
        " orthogonal projection, cascaded and adaptive control.",
    )
    parser.add_argument("--version", action="version", version=f"pathctl {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = _command(
        sub,
        "run",
        commands.cmd_run,
        "simulate a scenario; writes results.npz, summary.json and plots",
        "Simulate a scenario (a shipped name or a TOML file; default: the paper's"
        " recommended case, RTR arm on the helix, Bishop frame, singularity moved off the path)."
        " Prints a summary and writes results.npz, summary.json and PNG plots of e_ξ, u and the"
        " singularity margin. Exit status 1 if the run stopped early (its record is kept).",
    )
    run.add_argument(
        "scenario",
        nargs="?",
        default="default",
        help="shipped scenario name (see `pathctl scenarios`) or path to a .toml file",
    )
    _overrides(
        run,
        "override a scenario key, value in TOML syntax, e.g. --set"
        " control.Kk=1.0 --set frame.variant='\"serret-frenet\"'",
    )
    _out(run, None, "output folder (default: pathctl-out/<scenario>)")
    run.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    run.add_argument(
        "--no-html",
        action="store_true",
        help="skip the 3-D playback (animation.html, a self-contained meshcat page)",
    )
    _progress(run)

    plot = _command(
        sub,
        "plot",
        commands.cmd_plot,
        "redraw the plots of a results file",
        "Redraw the PNG plots (and print the summary) of a results file written by `pathctl run`.",
    )
    _result(plot)
    _out(plot, None, "output folder (default: the results file's folder)")

    rob = _command(
        sub,
        "robot",
        commands.cmd_robot,
        "a robot's card: joints, limits, masses, frames, a guidance frame and a start",
        "Describe a robot before following a path with it: each joint's type and limits"
        " (position, velocity, effort; damping and friction), the bodies' masses, the joints"
        " locked at load (and a URDF's mimic joints, which pathctl does not model), the frames of"
        " the chain with a suggested guidance frame (the last one that is not a finger's, or the"
        " candidates when the model branches), and a start posture checked to run (not singular,"
        " holdable against gravity, clear of self-contact).",
    )
    rob.add_argument(
        "robot", metavar="NAME_OR_URDF", help="a URDF path, a shipped or an example-robot-data name"
    )
    rob.add_argument(
        "--frame", help="the guidance frame to load it with (default: the model's own)"
    )
    rob.add_argument("--lock", action="append", metavar="JOINT", help="a joint to lock; repeatable")
    rob.add_argument("--json", action="store_true", help="print the card as JSON")

    exp = _command(
        sub,
        "export",
        commands.cmd_export,
        "a run's joint trajectory as CSV or as a ROS 2 JointTrajectory (YAML or JSON)",
        "Write a results file's joint trajectory for another tool, resampled at --rate Hz (default:"
        " the record's instants): csv (t, then each joint's position, velocity, acceleration and"
        " effort in SI units) or jointtrajectory (the fields of a ROS 2"
        " trajectory_msgs/msg/JointTrajectory, YAML, or JSON when --out ends in .json; no ROS"
        " needed).",
    )
    _result(exp)
    exp.add_argument(
        "--format",
        choices=["csv", "jointtrajectory"],
        default="csv",
        help="csv (default) or jointtrajectory",
    )
    exp.add_argument("--rate", type=POSITIVE_FLOAT, help="resample at this rate, Hz")
    exp.add_argument(
        "--unchecked",
        action="store_true",
        help="write a run that stopped early or breaks its arm's limits (refused otherwise),"
        " with a warning per problem",
    )
    _out(exp, None, "the file to write (default: trajectory.csv or .yaml beside the results)")

    view = _command(
        sub,
        "view",
        commands.cmd_view,
        "play a run back in a meshcat viewer (browser), or write it as one HTML file",
        "Play a results file back in 3-D: the robot from its URDF, the path, the local"
        " frame at the virtual object (T red, first normal blue, second green), the guidance point,"
        " its trace and the projection segment p -> r(s). Without --html, a meshcat server starts"
        " on 127.0.0.1 (a free port), its URL is printed, and it runs until Ctrl-C; play, pause,"
        " scrub and loop with the page's animation controls.",
    )
    _result(view)
    view.add_argument(
        "--html",
        metavar="FILE",
        help="write a self-contained HTML file (no server or network needed)",
    )
    view.add_argument(
        "--robot",
        metavar="NAME_OR_URDF",
        help="the run's robot: checked against a scenario run's, required for a run made from"
        " Python (a URDF path, a shipped or an example-robot-data name)",
    )
    view.add_argument(
        "--frame", help="with --robot: its guidance frame (default: the one recorded, or the last)"
    )
    view.add_argument(
        "--speed", type=POSITIVE_FLOAT, default=1.0, help="playback speed factor (default 1)"
    )
    view.add_argument(
        "--fps", type=POSITIVE_INT, default=30, help="keyframes per second (default 30)"
    )
    view.add_argument("--open", action="store_true", help="also open the page in a web browser")
    _seconds(view, "stop the server after this many seconds")

    scen = _command(
        sub,
        "scenarios",
        commands.cmd_scenarios,
        "list the shipped scenarios",
        "List the scenarios shipped with pathctl (the paper's Section 5 cases, a"
        " straight line, panda) with their descriptions. Run one with `pathctl run NAME`; copy"
        " its TOML file (the folder is printed) to start your own.",
    )
    scen.add_argument(
        "--keys",
        action="store_true",
        help="print every section and key a scenario accepts (default, unit, accepted values)",
    )

    rep = _command(
        sub,
        "reproduce",
        commands.cmd_reproduce,
        "regenerate the paper's Section 5 (Figs. 5-20, Table 1) with a report",
        "Run the paper's ten Section-5 scenarios, draw Figs. 5-20 as PNG files, check"
        " Table 1 by running code, and write DIR/index.html pairing each figure with the paper's"
        " claim and the numbers pathctl measured (also DIR/numbers.json, DIR/runs/*.npz and"
        " their playbacks DIR/runs/*.html).",
    )
    _out(rep, "pathctl-out/reproduce")
    _duration(rep, None, "shorten every run to this many seconds")
    rep.add_argument(
        "--map-size",
        type=_number(int, 1, "a whole number >= 2"),
        default=100,
        help="Fig. 13 grid: N x N configurations (default 100)",
    )
    rep.add_argument(
        "--group",
        choices=["on-path", "off-path", "adaptive", "map", "frames"],
        help="draw one figure group only (5-9, 10-12 and 14, 15-17, 13, 18-20), no report",
    )
    rep.add_argument(
        "--no-html", action="store_true", help="skip the runs' 3-D playbacks (runs/*.html)"
    )
    _progress(rep)

    swp = _command(
        sub,
        "sweep",
        commands.cmd_sweep,
        "run a grid of scenario variants in parallel into one CSV table (resumable)",
        "Run SCENARIO for every combination of --param values (x --seeds, set as"
        " nonideal.seed) in parallel — a local process pool on all cores, or a Dask cluster with"
        " --dask ADDRESS ('local' for a two-worker local cluster) — and append each run's row to"
        " --out as it finishes. Started again on the same file, it skips the runs already there."
        " A run that fails is recorded with its reason.",
    )
    swp.add_argument("scenario", help="shipped scenario name or .toml file")
    swp.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="SECTION.KEY=V1,V2,...",
        help="a swept key and its values (TOML syntax; lists in brackets); repeatable",
    )
    _seeds(swp, 1, "combination")
    _overrides(swp, "a fixed override for every run")
    _out(swp, None, "the CSV table, appended to (default pathctl-out/sweep/<scenario>.csv)")
    _pool(swp)
    swp.add_argument("--limit", type=COUNT, help="run at most this many of the missing runs")
    _progress(swp)

    std = _command(
        sub,
        "study",
        commands.cmd_study,
        "the robustness study: noise, control rate, torque limit, mass mismatch",
        "Sweep noise on q, control rate, torque limit and plant mass mismatch for the"
        " computed-torque and adaptive controllers with Serret–Frenet and Bishop frames (RTR,"
        " helix), and write study.csv (resumable), study.md, study.json and study.png.",
    )
    _out(std, "pathctl-out/study")
    _duration(std, None, "seconds per run (default: the scenario's, 30)")
    _seeds(std, 2, "setting")
    _pool(std)
    _progress(std)

    cmp = _command(
        sub,
        "compare",
        commands.cmd_compare,
        "comparison tables: pose task SF vs Bishop, formulations, B-spline degrees, paces",
        "Regenerate the comparison tables of the docs: (pose) panda holding its tool"
        " relative to Serret–Frenet or Bishop references on a helix and a line-arc path; "
        "(formulations) off-path, on-path and non-orthogonal from four starts, two beyond the"
        " orthogonal formulations' reach; (degrees) the RTR arm on B-spline paths of degree 2-5;"
        " (paces) constant, trapezoid and toppra paces for the RTR on the helix and panda on the"
        " line-arc path; (plants, only with --only plants) every shipped scenario on Pinocchio's"
        " plant and on MuJoCo's. Each is printed and written as OUT/<table>.md and .json.",
    )
    _out(cmp, "pathctl-out/compare")
    _duration(cmp, None, "shorten the runs to this many seconds")
    cmp.add_argument(
        "--only",
        choices=["pose", "formulations", "degrees", "paces", "plants"],
        help="one table only (default: the first four; plants, every shipped scenario on"
        " Pinocchio and on MuJoCo, takes a few minutes and runs only when named)",
    )

    frames = _command(
        sub,
        "frames",
        commands.cmd_frames,
        "the Serret–Frenet and Bishop frames along the helix, as PNG figures",
        "Draw the four frame variants along the helix (Fig. 18), their quaternion"
        " trajectories (Figs. 19-20), print the trajectories' lengths (Section 5.4), and write"
        " frames.html: a meshcat scene with one copy of the path per frame, triads along it and"
        " one triad travelling along s (no robot).",
    )
    frames.add_argument(
        "--a", type=POSITIVE_FLOAT, default=1.0, help="helix radius a in m (default 1)"
    )
    frames.add_argument(
        "--b",
        type=_number(float, -1e300, "a finite number"),
        default=0.1,
        help="helix pitch b in m (default 0.1)",
    )
    frames.add_argument(
        "--s-max", type=POSITIVE_FLOAT, default=30.0, help="arc length in m (default 30)"
    )
    _out(frames, "pathctl-out/frames")
    frames.add_argument(
        "--path",
        metavar="SCENARIO",
        help="instead: the joins of this scenario's path, their continuity (G0 a corner, G1 the"
        " curvature jumps, G2 continuous) and the curvature jump, as a table",
    )
    frames.add_argument("--no-html", action="store_true", help="skip frames.html (meshcat scene)")
    frames.add_argument(
        "--view", action="store_true", help="serve the 3-D frames on 127.0.0.1 until Ctrl-C"
    )
    _seconds(frames, "with --view: stop after this many seconds")
    return parser


def _one_line_warning(message: Warning | str, category: type[Warning], *_: Any, **__: Any) -> str:
    """A warning as the command line prints it: one line, no source excerpt."""
    return f"pathctl: warning: {one_line(message)}\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pathctl ARGV``; the exit status: 0, 1 (a run stopped early), 2 (bad input or an
    unwritable output), 128 + the signal's number (interrupted)."""
    for stream in (sys.stdout, sys.stderr):  # a C-locale terminal gets escapes, not an error
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            reconfigure(errors="backslashreplace")
    args = build_parser().parse_args(argv)
    warnings.formatwarning = _one_line_warning
    with ctrl_c_on_termination():
        try:
            status = int(args.func(args))
            sys.stdout.flush()  # a reader that left shows here, inside the handlers below
            return status
        except PathctlError as exc:
            print(f"pathctl: error: {one_line(native_message(exc))}", file=sys.stderr)
            return 2
        except commands.Interrupted as exc:
            received()
            return 128 + exc.signum
        except KeyboardInterrupt:
            received()
            print(f"pathctl: interrupted ({last_signal().name})", file=sys.stderr)
            return 128 + int(last_signal())
        except BrokenPipeError:  # the reader left (pathctl robot panda | head): stop quietly
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 128 + signal.SIGPIPE
        except OSError as exc:  # a full disk, a folder that vanished...
            where = f" ({exc.filename})" if exc.filename else ""
            print(f"pathctl: error: {one_line(f'{exc.strerror or exc}{where}')}", file=sys.stderr)
            return 2


if __name__ == "__main__":
    raise SystemExit(main())
