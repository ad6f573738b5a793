"""What a user who brings their own robot and path meets: files found relative to the scenario,
package:// meshes, gains that suit the arm, joint limits, the pace against the path, messages."""

from __future__ import annotations

import io
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from pathctl import PathFollower, Robot, simulate
from pathctl.app.build import make_plant
from pathctl.app.cli import build_parser, main
from pathctl.app.compare import cell_reason
from pathctl.app.scenario import Scenario
from pathctl.app.schema import RenamedKeyWarning
from pathctl.control import ComputedTorque, ComputedTorqueConfig, ConstantPace, KinematicConfig
from pathctl.control.gains import auto_damping, velocity_loop_rate
from pathctl.control.tasks import LimitBarrier
from pathctl.exceptions import InvalidParameterError, ProjectionError, UnknownNameError
from pathctl.frames import Bishop
from pathctl.paths import Line
from pathctl.robot.limits import LimitsConfig
from pathctl.sim import IntegratorConfig, RunConfig
from pathctl.sim.continuous import ProgressLines
from pathctl.sim.results import Results
from pathctl.sim.summary_text import summary_text
from tests.conftest import ARM4
from tests.helpers import write_scenario

CIRCLE = """
[robot]
name = "{urdf}"
frame = "tip"

[path]
type = "circle"
center = [0.3, 0.0, 0.7]
radius = 0.15

[control]
Kk = 1.0

[pace]
sdot = 0.05

[initial]
q = [0.0, 0.5, 1.0, 0.5]
window = [0.0, 0.95]

[simulation]
duration = {duration}
"""


def _scenario_folder(tmp_path: Path, duration: float = 2.0) -> Path:
    folder = tmp_path / "scenarios" / "mine"
    folder.mkdir(parents=True)
    shutil.copy(ARM4, folder / "arm4.urdf")
    (folder / "circle.toml").write_text(CIRCLE.format(urdf="arm4.urdf", duration=duration))
    return folder


# -- files -----------------------------------------------------------------------------------


def test_relative_paths_resolve_against_the_scenario_file(tmp_path, monkeypatch):
    folder = _scenario_folder(tmp_path)
    write_scenario(folder / "child.toml", extends="circle.toml", simulation={"duration": 1.0})
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    for ref in ("../scenarios/mine/circle.toml", "../scenarios/mine/child.toml"):
        built = Scenario.load(ref).build()
        assert built.robot.urdf == (folder / "arm4.urdf").resolve()
    # the CLI from another folder, then view from a third one
    assert main(["run", "../scenarios/mine/child.toml", "--out", "out", "--no-plots"]) == 0
    meta = Results.load(elsewhere / "out" / "results.npz").meta
    assert meta["urdf"] == str((folder / "arm4.urdf").resolve())
    assert meta["scenario"]["robot"]["name"] == str((folder / "arm4.urdf").resolve())
    assert len(meta["urdf_sha256"]) == 64
    third = tmp_path / "third"
    third.mkdir()
    monkeypatch.chdir(third)
    assert main(["view", str(elsewhere / "out" / "results.npz"), "--html", "v.html"]) == 0
    assert (third / "v.html").stat().st_size > 10_000


def test_waypoints_from_a_data_file_next_to_the_scenario(tmp_path, monkeypatch):
    folder = tmp_path / "w"
    folder.mkdir()
    np.savetxt(
        folder / "pts.csv",
        [[1.0, 0.0, 0.0], [0.8, 0.6, 0.1], [0.2, 1.0, 0.2], [-0.4, 0.9, 0.3]],
        delimiter=",",
    )
    write_scenario(
        folder / "s.toml",
        path={"type": "waypoints", "points": "pts.csv"},
        simulation={"duration": 1.0},
    )
    monkeypatch.chdir(tmp_path)
    curve = Scenario.load("w/s.toml").make_curve()
    assert np.allclose(curve(curve.s_min), [1.0, 0.0, 0.0])
    write_scenario(folder / "bad.toml", path={"type": "waypoints", "points": "none.csv"})
    with pytest.raises(InvalidParameterError, match="no data file at .*none.csv"):
        Scenario.load("w/bad.toml").make_curve()


def test_example_robot_data_urdf_by_path_finds_its_meshes():
    import example_robot_data

    share = Path(example_robot_data.__file__).resolve().parents[4] / "share"
    urdf = share / "example-robot-data" / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf"
    robot = Robot.from_urdf(urdf)
    assert robot.visual_model.ngeoms > 0  # package://example-robot-data/... found


def _mesh_package(root: Path) -> Path:
    """A URDF whose link is a package:// STL mesh, the package under root/pkgs/mypkg."""
    mesh = root / "pkgs" / "mypkg" / "meshes"
    mesh.mkdir(parents=True)
    (mesh / "tri.stl").write_text(
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\n"
        "endloop\nendfacet\nendsolid t\n"
    )
    text = ARM4.read_text().replace(
        '<cylinder radius="0.06" length="0.3"/>',
        '<mesh filename="package://mypkg/meshes/tri.stl"/>',
    )
    urdf = root / "robot" / "arm.urdf"
    urdf.parent.mkdir()
    urdf.write_text(text)
    return urdf


def test_package_dirs_key_and_ros_package_path(tmp_path, monkeypatch):
    urdf = _mesh_package(tmp_path)
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    from pathctl.exceptions import RobotModelError

    with pytest.raises(RobotModelError, match="visual geometry"):
        _ = Robot.from_urdf(urdf, "tip").visual_model
    # [robot] package_dirs, relative to the scenario file
    write_scenario(
        tmp_path / "robot" / "s.toml",
        robot={"name": "arm.urdf", "frame": "tip", "package_dirs": ["../pkgs"]},
    )
    assert Scenario.load(tmp_path / "robot" / "s.toml").make_robot().visual_model.ngeoms == 5
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "pkgs"))
    assert Robot.from_urdf(urdf, "tip").visual_model.ngeoms == 5


# -- gains and stiffness ----------------------------------------------------------------------


@pytest.mark.slow
def test_auto_damping_is_bandwidth_times_the_mass_matrix():
    panda = Robot.load("panda")
    q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    Kd = auto_damping(panda, q0, 20.0)
    M = panda.mass_matrix(q0)
    assert np.allclose(Kd, 20.0 * M)
    built = Scenario.load("panda-helix", ['control.Kd="auto"', "control.bandwidth=20.0"]).build()
    assert np.allclose(built.follower.dynamic.Kd, auto_damping(panda, built.follower.q0, 20.0))
    # every mode of M ė = -Kd e has the rate 20/s at q0 (scipy's generalised eigensolver), where
    # a scalar Kd = 20 is three orders of magnitude faster
    assert np.allclose(scipy.linalg.eigh(Kd, M, eigvals_only=True), 20.0)
    assert velocity_loop_rate(panda, q0, Kd) == pytest.approx(20.0)
    assert velocity_loop_rate(panda, q0, 20.0 * np.eye(7)) > 2000.0
    with pytest.raises(InvalidParameterError, match=r"bandwidth = -1.0 is out of range"):
        ComputedTorque(panda, ComputedTorqueConfig(Kd="auto", bandwidth=-1.0))


def test_auto_damping_keeps_a_coupled_arm_at_its_bandwidth():
    # xarm7 at the middle of its joint ranges (its card's start): its joints are so coupled that
    # a diagonal Kd = 20 diag(M) gives the velocity loop a rate near 2000/s, which a 1-kHz
    # controller cannot follow; 20 M gives 20/s in every mode
    xarm = Robot.load("xarm7")
    lo, hi = xarm.position_bounds()
    q0 = 0.5 * (lo + hi)
    M = xarm.mass_matrix(q0)
    assert velocity_loop_rate(xarm, q0, 20.0 * np.diag(np.diag(M))) > 1000.0
    assert velocity_loop_rate(xarm, q0, auto_damping(xarm, q0, 20.0)) == pytest.approx(20.0)


@pytest.mark.slow
def test_stiff_run_switches_to_an_implicit_method_and_agrees():
    # the idealized continuous run's integrator (a 1-kHz controller refuses this Kd)
    over = ["control.Kd=20.0", "simulation.duration=1.5", "simulation.loop=continuous"]
    guarded = Scenario.load("panda-helix", over).run()
    assert guarded.meta["method"] == "DOP853 -> LSODA"
    assert guarded.meta["method_switch"]["rhs_per_second"] > 5000
    assert "switched at t = " in summary_text(guarded)
    built = Scenario.load("panda-helix", over).build()
    plain = simulate(built.follower, built.run, built.integrator.replace(stiff_rate=None))
    assert plain.meta["rhs_evaluations"] > 2 * guarded.meta["rhs_evaluations"]
    assert np.allclose(guarded["q"][-1], plain["q"][-1], atol=1e-6)


def test_progress_lines_when_not_on_a_terminal():
    stream = io.StringIO()
    lines = ProgressLines(10.0, every=0.0, stream=stream)
    lines.update(2.5)
    lines.update(2.5)
    text = stream.getvalue().splitlines()
    assert text[-1].startswith("simulating: t = 5 of 10 s (50%)")


# -- joint limits ------------------------------------------------------------------------------


def test_start_outside_the_joint_limits_is_refused():
    with pytest.raises(InvalidParameterError, match=r"outside its joint limits: q3 = 3\.5"):
        Scenario.load("default", ["initial.q=[0.0, -0.8, 3.5]"]).build()


def _tight_elbow(tmp_path: Path) -> Robot:
    text = ARM4.read_text().replace('lower="-2.5" upper="2.5"', 'lower="-2.5" upper="1.7"')
    (tmp_path / "arm4_tight.urdf").write_text(text)
    return Robot.from_urdf(tmp_path / "arm4_tight.urdf", "tip")


def _line_run(robot: Robot, k_limits: float, limits=None, **run) -> Results:
    q0 = np.array([0.0, 0.3, 1.2, 0.6])
    line = Line(robot.position(q0), [-1.0, 0.0, -1.0], s_min=0.0, s_max=0.4)
    follower = PathFollower(
        robot,
        line,
        Bishop(line),
        pace=ConstantPace(0.04),
        dynamic=ComputedTorqueConfig(Kd=[2, 2, 1, 0.2]),
        kinematic=KinematicConfig(Kk=1.0, k_limits=k_limits),
        limits=limits,
        q0=q0,
    )
    return simulate(follower, RunConfig(duration=8.0, **run), IntegratorConfig(method="LSODA"))


@pytest.mark.slow
def test_limits_are_flagged_or_stop_the_run_and_the_barrier_keeps_them(tmp_path):
    robot = _tight_elbow(tmp_path)
    plain = _line_run(robot, 0.0)
    flagged = plain.summary()["joint_limit_violations"]
    assert set(flagged) == {"elbow"} and flagged["elbow"]["worst"] > 1.9
    assert "EXCEEDED: elbow reached" in summary_text(plain)
    stopped = _line_run(robot, 0.0, joint_limits="stop")
    assert stopped.status == "stopped" and "joint elbow reached" in stopped.reason
    assert stopped["q"][:, 2].max() < 1.71
    # the null-space barrier uses the redundancy: same path, elbow kept inside
    kept = _line_run(robot, 0.005)
    assert kept.status == "completed" and kept.summary()["joint_limit_violations"] == {}
    assert kept["q"][:, 2].max() < 1.7
    assert np.linalg.norm(kept["e_xi"][-1]) < 1e-5
    # with the arm's limits kept (the default) and no barrier: the pace yields at the limit, the
    # elbow comes to rest there (velocity damper), and the summary says how far the pace slowed
    held = _line_run(robot, 0.0, limits=LimitsConfig())
    assert held["q"][:, 2].max() < 1.7 + 0.01
    assert held["scale"].min() < 0.05
    assert "the pace slowed to" in summary_text(held)


def test_barrier_gradient_and_curvature_by_finite_differences():
    barrier = LimitBarrier(np.array([-1.0, -np.inf, 0.0]), np.array([2.0, np.inf, 0.5]))
    x = np.array([1.3, 7.0, 0.1])
    grad, curv = barrier.gradient(x)
    h = 1e-6
    w = np.array([3.0, np.inf, 0.5])
    for i in (0, 2):
        e = np.eye(3)[i] * h
        g = (barrier.cost(x + e) - barrier.cost(x - e)) / (2 * h)  # ∂H/∂q, then saturated
        assert grad[i] == pytest.approx(g / np.sqrt(1 + (g * w[i] / 1e4) ** 2), rel=1e-6)
        assert curv[i] == pytest.approx(
            (barrier.gradient(x + e)[0][i] - barrier.gradient(x - e)[0][i]) / (2 * h), rel=1e-5
        )
    assert grad[1] == 0.0 and curv[1] == 0.0
    assert barrier.cost(np.array([0.5, 0.0, 0.25])) == pytest.approx(2.0)  # 1 per limited joint
    # bounded at the limits (it once drove a 7-joint arm to 1e14 N·m): |g| < 10⁴ / w
    edge = barrier.gradient(np.array([2.0 - 1e-9, 0.0, 1e-9]))[0]
    assert abs(edge[0]) < 1e4 / 3 and abs(edge[2]) < 1e4 / 0.5 and abs(edge[0]) > 9e3 / 3


# -- pace against path, sampled rate -----------------------------------------------------------


def test_constant_pace_off_an_open_path_is_refused_before_running():
    built = Scenario.load("rtr-line-bishop").build()
    s0, sdot = built.s0, Scenario.load("rtr-line-bishop")["pace"]["sdot"]
    t_off = (built.curve.s_max - s0) / sdot
    with pytest.raises(InvalidParameterError, match="past the path's end") as exc:
        Scenario.load("rtr-line-bishop", ["simulation.duration=60.0"]).build()
    assert f"t = {t_off:.4g} s" in str(exc.value) and "trapezoid" in str(exc.value)


def test_sampled_rate_too_slow_for_the_damping_says_why():
    over = ["nonideal.enabled=true", "control.Kd=20.0", "simulation.duration=0.2"]
    with pytest.raises(InvalidParameterError, match=r"unstable at 1000 Hz.*λ T = 3\.\d+ >= 2"):
        Scenario.load("panda-helix", over).run()
    faster = Scenario.load("panda-helix", [*over, "nonideal.rate=4000.0"]).run()
    assert faster.status == "completed" and np.isfinite(faster["u"]).all()
    robot = Robot.load("panda")
    assert (
        make_plant(Scenario.load("panda-helix", [*over, "plant.substeps=5"]), robot).substeps == 5
    )
    with pytest.warns(RenamedKeyWarning, match=r"\[nonideal\] substeps is now \[plant\] substeps"):
        old = Scenario.load("panda-helix", [*over, "nonideal.substeps=5"])
    assert make_plant(old, robot).substeps == 5


# -- messages -------------------------------------------------------------------------------


@pytest.mark.slow
def test_messages_read_right():
    with pytest.raises(UnknownNameError) as exc:
        Scenario.load("default", ["control.nope=1"])
    assert "formulation, Kk" in str(exc.value) and "[control]s" not in str(exc.value)
    with pytest.raises(UnknownNameError) as exc:
        Robot.load("nope")
    names = str(exc.value).split("valid: ")[1].split(", ")
    assert "panda" in names and "ur5" in names and "a1" not in names and "talos" not in names
    z1 = Robot.load("z1", "gripperStator")  # a link and a joint of that name
    assert z1.model.frames[z1.frame_id].name == "gripperStator"
    # the adaptive default unknown works on any robot
    built = Scenario.load("panda-helix", ['control.dynamic="adaptive"']).build()
    assert built.follower.dynamic.n_params == 1
    assert cell_reason("margin 0.1 < 0.3 (<dT/ds, p - r> = 2.25). Start elsewhere") == (
        "margin 0.1 < 0.3 (<dT/ds, p - r> = 2.25)"
    )


def test_singular_or_projectionless_starts_name_the_non_orthogonal_way_out():
    far = ["initial.q=[0.0, -0.6601, 1.8]", "initial.start=3.1573"]  # κ d2 = 2.25 > 1 (eq. 36)
    with pytest.raises(InvalidParameterError, match='orthogonal singularity.*"non-orthogonal"'):
        Scenario.load("default", far).build()
    Scenario.load("default", [*far, 'control.formulation="non-orthogonal"']).build()
    with pytest.raises(ProjectionError, match='"nearest".*"non-orthogonal"'):
        Scenario.load("default", ["initial.q=[0.0, -0.8, 3.1]"]).build()
    ok = Scenario.load(
        "default",
        [
            "initial.q=[0.0, -0.8, 3.1]",
            'initial.start="nearest"',
            'control.formulation="non-orthogonal"',
        ],
    ).build()
    assert math.isfinite(ok.s0)


def test_one_output_folder_and_sweep_wording(tmp_path, monkeypatch):
    parser = build_parser()
    for argv in (["compare"], ["reproduce"], ["study"]):
        assert parser.parse_args(argv).out.startswith("pathctl-out/")
    monkeypatch.chdir(tmp_path)
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pathctl.app.cli",
            "sweep",
            "default",
            "--param",
            "control.Kk=0.5,1.0",
            "--set",
            "simulation.duration=0.5",
            "--workers",
            "1",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ},
    )
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "pathctl-out" / "sweep" / "default.csv").is_file()
    assert "2 ran (0 met the success criterion: completed with final |e_xi| < 0.001 m, within" in (
        done.stdout
    )


# -- viewing a Python run -------------------------------------------------------------------


def test_view_results_of_a_run_made_from_python(tmp_path, monkeypatch, arm4):
    q0 = np.array([0.0, 0.3, 1.2, 0.6])
    line = Line(arm4.position(q0), [-1.0, 0.0, -1.0], s_min=0.0, s_max=0.4)
    law = ComputedTorqueConfig(Kd=[2, 2, 1, 0.2])
    follower = PathFollower(arm4, line, Bishop(line), pace=ConstantPace(0.04), dynamic=law, q0=q0)
    res = simulate(follower, RunConfig(duration=1.0), IntegratorConfig(method="LSODA"))
    res.save(tmp_path / "api.npz")
    monkeypatch.chdir(tmp_path)
    assert main(["view", "api.npz", "--html", "a.html"]) == 2  # no scenario: says to name it
    assert (
        main(["view", "api.npz", "--robot", str(ARM4), "--frame", "tip", "--html", "a.html"]) == 0
    )
    assert (tmp_path / "a.html").stat().st_size > 10_000
    assert json.loads(json.dumps(res.meta))["guidance_frame"] == "tip"


@pytest.mark.slow
def test_plots_of_a_run(tmp_path):
    from pathctl.viz.plots import plot_run

    res = Scenario.load("default", ["simulation.duration=1.0"]).run()
    files = {p.name for p in plot_run(res, tmp_path)}
    assert {"convergence.png", "joints.png", "path.png", "errors.png", "velocities.png"} <= files
    assert all((tmp_path / f).stat().st_size > 5_000 for f in files)


@pytest.mark.slow
def test_readme_refusal_cells_are_whole_and_current():
    """The docs' formulation table holds each refusal as compare prints it now: the first
    sentence, whole (no reason cut mid-word)."""
    from pathctl.app.compare import formulation_markdown, formulation_table

    readme = (Path(__file__).resolve().parents[2] / "docs/concepts/formulations.md").read_text()
    rows = [line for line in formulation_markdown(formulation_table(None)).splitlines()]
    refused = [line for line in rows if "refused:" in line]
    assert len(refused) == 3
    for line in refused:
        assert line in readme
