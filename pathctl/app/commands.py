"""What each ``pathctl`` command does, once its arguments are parsed (:mod:`pathctl.app.cli`).

Each ``cmd_*`` takes the parsed namespace and returns the exit status; a :class:`Interrupted`
carries the number of the signal that ended a run.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from pathctl.exceptions import PathctlError
from pathctl.files import (
    OutputSet,
    check_output_file,
    check_writable,
    file_name,
    write_text_atomic,
)
from pathctl.frames import FRAME_LABELS, FRAME_VARIANTS, make_frame
from pathctl.frames.orientation import frame_quaternions, trajectory_length
from pathctl.interrupts import last_signal, received
from pathctl.paths import Helix
from pathctl.sim.summary_text import summary_text


@contextlib.contextmanager
def _matplotlib_folder() -> Iterator[None]:
    """A config folder for matplotlib in the plot child when the default one is not writable.

    Matplotlib then makes a temporary folder that it removes at exit, but the forked child ends
    with ``os._exit`` (past atexit), which would leave a ``/tmp/matplotlib-*`` folder per run; this
    one is made here and removed when the block ends."""
    default = os.environ.get("MPLCONFIGDIR") or str(
        Path(os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config") / "matplotlib"
    )
    probe = Path(default)
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if os.access(probe, os.W_OK):
        yield
        return
    folder = tempfile.mkdtemp(prefix="pathctl-matplotlib-")
    before = os.environ.get("MPLCONFIGDIR")
    os.environ["MPLCONFIGDIR"] = folder
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("MPLCONFIGDIR", None)
        else:
            os.environ["MPLCONFIGDIR"] = before
        shutil.rmtree(folder, ignore_errors=True)


def _import_plots() -> None:
    import pathctl.viz.plots  # noqa: F401  (matplotlib: half a second, done while the run runs)


def _plot_jobs(folder: Path, parts: int = 2):
    """The run's plots in ``parts`` shares, one job each (drawn side by side by the worker)."""

    def share(part: int):
        def job(results_file: str) -> None:
            from pathctl.sim.results import Results
            from pathctl.viz.plots import plot_run

            plot_run(Results.load(results_file), folder, part, parts)

        return job

    return [share(k) for k in range(parts)]


def cmd_run(args: argparse.Namespace) -> int:
    """``pathctl run``: simulate a scenario and write its files together (exit 1 if it stopped early)."""
    from pathctl.app.background import Background
    from pathctl.app.scenario import Scenario
    from pathctl.sim import RunInterrupted

    scenario = Scenario.load(args.scenario, args.set)
    out = Path(args.out) if args.out else Path("pathctl-out") / file_name(scenario.name, "name")
    print(f"scenario {scenario.name}: {scenario.config.get('description', '').strip()}")
    late: list[str] = []  # outputs that failed after the run was saved
    # The run's files are staged and moved into `out` together once all are written: a run that
    # fails or is interrupted leaves the previous run's files as they were.
    with OutputSet(out) as files, contextlib.ExitStack() as stack:
        # The plots are drawn by a forked child that imports matplotlib during the run and draws
        # while this process writes animation.html (the files are the same if it cannot).
        plots = None
        if not args.no_plots:
            stack.enter_context(_matplotlib_folder())
            plots = stack.enter_context(Background(_import_plots, *_plot_jobs(files.staging)))
        try:
            results = scenario.run(progress=not args.no_progress)
        except RunInterrupted as stop:
            partial = stop.results.save(out / "interrupted-results.npz")
            print(
                f"pathctl: {stop.results.reason}; what was computed is in {partial}, the"
                " folder's previous results are untouched",
                file=sys.stderr,
            )
            raise Interrupted(int(last_signal())) from None
        try:  # what was computed is kept first
            saved = results.save(files.path("results.npz"))
            write_text_atomic(files.path("summary.json"), json.dumps(results.summary(), indent=2))
        except OSError as exc:
            raise PathctlError(
                f"cannot write the run's files into {out}: {exc.strerror or exc}; the folder's"
                " previous results are untouched"
            ) from exc
        try:
            print(summary_text(results))
            if plots is not None:
                plots.submit(str(saved))
            if not args.no_html:
                try:
                    from pathctl.app.scene import write_html

                    write_html(results, files.path("animation.html"))
                except (PathctlError, OSError, ValueError, RuntimeError) as exc:
                    late.append(f"animation.html ({_reason(exc)})")
            if plots is not None:
                try:
                    plots.join()
                except (PathctlError, OSError, ValueError, RuntimeError) as exc:
                    late.append(f"the plots ({_reason(exc)})")
        except KeyboardInterrupt:  # a signal while the plots and the page are made: the run is
            received()  # kept (its results and summary, complete), the unfinished files are not
            files.commit(["results.npz", "summary.json"])
            print(
                f"pathctl: interrupted while writing the plots and the page; the run is saved in"
                f" {out / 'results.npz'}",
                file=sys.stderr,
            )
            raise Interrupted(int(last_signal())) from None
        staged = sorted(p.name for p in files.staging.iterdir())
    print(f"results written to {out / 'results.npz'}")
    pngs = [n for n in staged if n.endswith(".png")]
    if pngs:
        print("plots written to " + ", ".join(str(out / n) for n in pngs))
    if "animation.html" in staged:
        print(f"3-D playback written to {out / 'animation.html'} (open it in a browser)")
    if late:
        raise PathctlError(
            "the run is saved in " + str(out / "results.npz") + ", but these could not be"
            " written: " + "; ".join(late)
        )
    if results.status != "completed":
        print(f"pathctl: the run stopped early: {results.reason}", file=sys.stderr)
        return 1
    return 0


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError):
        return str(exc.strerror or exc)
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


class Interrupted(Exception):
    """A run ended by Ctrl-C or a termination signal (its number)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = int(signum)


def cmd_plot(args: argparse.Namespace) -> int:
    """``pathctl plot``: redraw a results file's plots and print its summary."""
    from pathctl.sim.results import Results
    from pathctl.viz.plots import plot_run

    results = Results.load(args.result)
    out = check_writable(Path(args.out) if args.out else Path(args.result).parent)
    print(summary_text(results))
    files = plot_run(results, out)
    print("plots written to " + ", ".join(str(f) for f in files))
    return 0


def cmd_robot(args: argparse.Namespace) -> int:
    """``pathctl robot``: a robot's card (joints, limits, masses, frames, suggestions)."""
    from pathctl.robot import load_robot
    from pathctl.robot.describe import BranchingModelError
    from pathctl.robot.loading import mimic_joints

    lock = list(args.lock or [])
    source = Path(args.robot)
    mimic = mimic_joints(source.resolve()) if source.suffix == ".urdf" and source.is_file() else []
    extra = [j for j in mimic if j not in lock]  # pathctl does not model mimic joints: locked
    settings = {"name": args.robot, "lock": (lock + extra) or None}
    try:
        robot = load_robot(**settings, frame=args.frame)
    except BranchingModelError:  # no frame implied: the card lists the candidates
        robot = load_robot(**settings, frame="universe")
    card = robot.describe()
    if args.json:
        print(json.dumps(card.as_dict(), indent=1))
        return 0
    print(card.text())
    if extra:
        print(f"mimic joints locked for this card: {', '.join(extra)} (give [robot] lock = them)")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """``pathctl export``: a results file's joint trajectory as CSV or a ROS 2 JointTrajectory."""
    from pathctl.sim.export import export
    from pathctl.sim.results import Results

    results = Results.load(args.result)
    suffix = ".csv" if args.format == "csv" else ".yaml"
    target = Path(args.out) if args.out else Path(args.result).with_name("trajectory" + suffix)
    target = check_output_file(target)
    if target.exists() and target.resolve() == Path(args.result).resolve():
        raise PathctlError(f"--out {target} is the results file itself; give another name")
    path = export(results, target, args.format, args.rate, checked=not args.unchecked)
    # written into a device or a pipe (--out /dev/stdout): the word goes to stderr, the stream
    # holds the trajectory alone
    stream = sys.stdout if path.is_file() else sys.stderr
    print(f"{args.format} trajectory written to {path}", file=stream)
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    """``pathctl view``: serve a results file's playback on 127.0.0.1, or write it as one HTML file."""
    from pathctl.app.scene import serve, write_html
    from pathctl.sim.results import Results

    if args.html:
        target = check_output_file(args.html)
        if target.suffix.lower() not in (".html", ".htm"):
            raise PathctlError(
                f"--html {args.html} does not end in .html: give the page a name such as"
                f" {Path(args.result).with_suffix('.html').name} (an existing file of another kind"
                " is never overwritten)"
            )
        if target.exists() and target.resolve() == Path(args.result).resolve():
            raise PathctlError(f"--html {args.html} is the results file itself; give another name")
    results = Results.load(args.result)
    if args.html:
        path = write_html(
            results, args.html, robot=args.robot, frame=args.frame, speed=args.speed, fps=args.fps
        )
        print(f"3-D playback written to {path}")
        return 0
    serve(
        results,
        robot=args.robot,
        frame=args.frame,
        speed=args.speed,
        fps=args.fps,
        open_browser=args.open,
        duration=args.seconds,
    )
    return 0


def cmd_scenarios(args: argparse.Namespace) -> int:
    """``pathctl scenarios``: list the shipped scenarios, or every key with ``--keys``."""
    from pathctl.app.scenario import SCENARIO_DIR, Scenario, scenario_names

    if args.keys:
        from pathctl.app.docgen import scenario_reference

        print(scenario_reference())
        return 0

    for name in scenario_names():
        desc = " ".join(str(Scenario.load(name).config.get("description", "")).split())
        print(f"{name:<28s} {desc}")
    print(f"\n(files in {SCENARIO_DIR}; copy one to start your own)")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``pathctl reproduce``: the paper's Section 5, every figure and Table 1, with a report."""
    from pathctl.app.reproduce import reproduce, reproduce_group

    if args.group:
        figures = reproduce_group(
            args.group, args.out, duration=args.duration, progress=not args.no_progress
        )
        for path in figures.values():
            print(path)
        return 0
    result = reproduce(
        args.out,
        duration=args.duration,
        progress=not args.no_progress,
        map_size=args.map_size,
        animations=not args.no_html,
    )
    n = result["numbers"]
    failed = [r["feature"] for r in n["table1"] if not r["confirmed"]]
    print(f"{len(n['runs'])} runs, {len(result['figures'])} figures in {n['wall_time']:.1f} s")
    print(f"report: {result['report']}")
    print(
        "Table 1: "
        + ("every row confirmed" if not failed else "not confirmed: " + ", ".join(failed))
    )
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """``pathctl compare``: the comparison tables of the docs, printed and written as .md and .json."""
    from pathctl.app import compare as cmp

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tables = {
        "pose": (cmp.compare, cmp.markdown),
        "formulations": (cmp.formulation_table, cmp.formulation_markdown),
        "degrees": (cmp.degree_table, cmp.degree_markdown),
        "paces": (cmp.pace_table, cmp.pace_markdown),
        "plants": (cmp.plant_table, cmp.plant_markdown),
    }
    for name in [args.only] if args.only else [t for t in tables if t != "plants"]:
        run, render = tables[name]
        rows = run(args.duration)
        text = render(rows)
        print(f"\n{name}:\n{cmp.plain(text)}")
        write_text_atomic(out / f"{name}.md", text + "\n")
        write_text_atomic(out / f"{name}.json", json.dumps(rows, indent=2))
    print(f"\ntables written to {out}/")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """``pathctl sweep``: a grid of scenario variants into one resumable CSV table."""
    from pathctl.app.sweep import SUCCESS_RULE, parse_params, sweep

    params = parse_params(args.param)
    if args.out is None:
        args.out = str(Path("pathctl-out") / "sweep" / f"{Path(args.scenario).stem}.csv")
    table = sweep(
        args.scenario,
        params,
        args.out,
        seeds=args.seeds,
        fixed=args.set,
        workers=args.workers,
        scheduler=args.dask,
        limit=args.limit,
        progress=not args.no_progress,
    )
    done = [row for row in table if row["status"] != "failed"]
    ok = sum(row["success"] == "True" for row in done)
    failed = len(table) - len(done)
    print(
        f"{len(table)} runs in {args.out}: {len(done)} ran ({ok} met the success criterion:"
        f" {SUCCESS_RULE}), {failed} failed to run"
    )
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    """``pathctl study``: the robustness study (noise, rate, torque limit, mass mismatch)."""
    from pathctl.app.study import markdown, study

    summary = study(
        args.out,
        duration=args.duration,
        seeds=args.seeds,
        workers=args.workers,
        scheduler=args.dask,
        progress=not args.no_progress,
    )
    print(markdown(summary))
    print(f"study written to {args.out}/ (study.csv, study.md, study.json, study.png)")
    return 0


def frames_report(
    a: float,
    b: float,
    s_max: float,
    out: Path,
    *,
    html: bool = True,
    view: bool = False,
    seconds: float | None = None,
) -> dict[str, float]:
    """Frames of the helix (eq. 57) over s in [0, s_max]: figures, quaternion lengths, and a
    meshcat scene of the triads (frames.html, or served live with ``view``)."""
    from pathctl.viz.plots import plot_frames_3d, plot_quaternions
    from pathctl.viz.static import recording_visualizer, static_html
    from pathctl.viz.viewer import frames_scene, hold, meshcat_server

    helix = Helix(a, b)
    frames = {FRAME_LABELS[v]: make_frame(v, helix, span=(0.0, s_max)) for v in FRAME_VARIANTS}
    s = np.linspace(0.0, s_max, max(2, int(s_max * 1000) + 1))
    lengths = {label: trajectory_length(frame_quaternions(f, s)) for label, f in frames.items()}
    out.mkdir(parents=True, exist_ok=True)
    plot_frames_3d(frames, np.linspace(0.0, s_max, 2001), out / "frames_3d.png")
    plot_quaternions(frames, s, out / "frames_quaternions.png")
    print(f"helix a = {a:g} m, b = {b:g} m, s in [0, {s_max:g}] m")
    print("length of the frame's quaternion trajectory (Section 5.4):")
    for label, length in lengths.items():
        print(f"  {label:<38s} {length:.4f}")
    print(f"figures written to {out}/frames_3d.png and {out}/frames_quaternions.png")
    if html:
        vis = recording_visualizer()
        frames_scene(vis, frames, np.linspace(0.0, s_max, 1501))
        write_text_atomic(out / "frames.html", static_html(vis))
        print(f"3-D frames written to {out}/frames.html")
    if view:
        with meshcat_server() as vis:
            frames_scene(vis, frames, np.linspace(0.0, s_max, 1501))
            hold(vis, "the four frames along the helix", duration=seconds)
    return lengths


def path_joins(scenario: str) -> str:
    """The joins of a scenario's path and their continuity, as the table ``pathctl frames --path``
    prints."""
    from pathctl.app.scenario import Scenario

    curve = Scenario.load(scenario).make_curve()
    joins = curve.continuity()
    lines = [
        f"{curve!r}: {len(joins)} joins",
        "s (m)         continuity  turn (rad)  curvature jump (1/m)",
    ]
    lines += [
        f"{s:<13.6g} G{level:<10d} {turn:<11.3g} {jump:.4g}" for s, level, turn, jump in joins
    ]
    return "\n".join(lines)


def cmd_frames(args: argparse.Namespace) -> int:
    """``pathctl frames``: the four frames along the helix, their quaternions and a 3-D scene; with
    ``--path``, the continuity of a scenario's path per join."""
    if args.path is not None:
        print(path_joins(args.path))
        return 0
    frames_report(
        args.a,
        args.b,
        args.s_max,
        Path(args.out),
        html=not args.no_html,
        view=args.view,
        seconds=args.seconds,
    )
    return 0
