"""The third fault pass: what a scenario, a results file or a signal from elsewhere could do.

Numbered as the issue numbers them: 1 names that become paths, 2 signals during commands that run
several simulations, 3 ``extends`` chains, 4 a run lost after it was simulated, 5 untrusted
results files, 6 a robot's physics, 7 paths, 8 outputs, 9 the Python API. Each case runs what a
user runs (the installed CLI, or pathctl's functions) and checks what is left behind.
"""

from __future__ import annotations

import io
import os
import signal
import stat
import threading
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.exceptions import PathctlError, RobotModelError
from pathctl.robot import Robot
from pathctl.sim import IntegratorConfig, RunConfig, RunInterrupted, simulate
from pathctl.sim.results import Results
from tests.conftest import ARM4
from tests.faults.procs import alive, children
from tests.helpers import (
    MINUTES_LONG,
    assert_bad_input,
    run_cli,
    start_cli,
    wait_for,
    write_scenario,
)

SHORT = ["--set", "simulation.duration=0.5", "--no-progress"]


def _files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


# -- 1. names that become paths ---------------------------------------------------------------


@pytest.mark.parametrize("name", ["/tmp/pathctl-escape", "../../escape", "a/b", "..", ".hidden"])
def test_a_scenario_name_cannot_take_the_output_elsewhere(tmp_path, name):
    work = tmp_path / "deep" / "work"
    write_scenario(work / "s.toml", extends="default", name=name, simulation={"duration": 0.5})
    before = _files(tmp_path)
    done = run_cli("run", "s.toml", "--no-progress", cwd=work, timeout=120)
    assert_bad_input(done, "cannot name an output folder")
    assert _files(tmp_path) == before  # nothing written anywhere
    assert not Path("/tmp/pathctl-escape").exists()
    with pytest.raises(PathctlError, match="cannot name an output folder"):
        Scenario.load(work / "s.toml")


def test_ordinary_names_are_kept():
    for name in ("paper-on-sf", "my run", "rtr_helix.v2", "panda+tool"):
        assert Scenario({"name": name}).name == name


# -- 2. one signal policy for every command that runs several simulations -----------------------


def _signal_mid_run(args: list[str], cwd: Path, sig: int, after: float) -> tuple[int, str, list]:
    proc = start_cli(args, cwd)
    time.sleep(after)
    tree = children(proc.pid)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err, tree


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_compare_stops_on_a_signal_and_presents_no_cut_table(tmp_path, sig):
    code, err, tree = _signal_mid_run(
        ["compare", "--only", "paces", "--out", "tables"], tmp_path, sig, 5.0
    )
    assert code == 128 + sig, err
    assert "Traceback" not in err and "interrupted" in err
    assert not (tmp_path / "tables" / "paces.md").exists()  # no table from cut runs
    assert wait_for(lambda: not any(alive(p) for p in tree), 15)


def test_reproduce_stops_on_sigterm_without_a_traceback(tmp_path):
    code, err, tree = _signal_mid_run(
        ["reproduce", "--out", "r", "--no-progress"], tmp_path, signal.SIGTERM, 6.0
    )
    assert code == 128 + signal.SIGTERM, err
    assert "Traceback" not in err and "interrupted" in err
    assert not (tmp_path / "r" / "index.html").exists()
    assert wait_for(lambda: not any(alive(p) for p in tree), 15)


SLOW = MINUTES_LONG


@pytest.mark.parametrize("how", ["SIGTERM", "SIGKILL"])
def test_sweep_workers_die_with_the_sweep_and_free_the_table(tmp_path, how):
    table = tmp_path / "t.csv"
    args = ["sweep", "default", *SLOW, "--param", "control.Kk=0.3,0.4,0.5,0.6", "--out", str(table)]
    proc = start_cli([*args, "--workers", "2", "--no-progress"], tmp_path)
    assert wait_for(lambda: len(children(proc.pid)) >= 2, 60)
    time.sleep(3.0)  # the workers are inside their runs
    workers = children(proc.pid)
    proc.send_signal(getattr(signal, how))
    proc.communicate(timeout=60)
    if how == "SIGTERM":
        assert proc.returncode == 128 + signal.SIGTERM
    assert wait_for(lambda: not any(alive(p) for p in workers), 15), "a worker outlived it"
    again = run_cli(*args, "--limit", "0", "--no-progress", cwd=tmp_path, timeout=120)
    assert again.returncode == 0, again.stderr  # the table is not held by a dead process
    assert not (tmp_path / "t.csv.lock").exists()


def test_study_stops_on_sigint(tmp_path):
    code, err, tree = _signal_mid_run(
        ["study", "--out", "st", "--duration", "5", "--workers", "1", "--no-progress"],
        tmp_path,
        signal.SIGINT,
        6.0,
    )
    assert code == 130, err
    assert "Traceback" not in err
    assert not (tmp_path / "st" / "study.md").exists()
    assert wait_for(lambda: not any(alive(p) for p in tree), 15)


def test_a_python_loop_of_runs_ends_on_ctrl_c_with_the_partial_record():
    follower = Scenario.load("default").follower()

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, 0.5)
    try:
        with pytest.raises(RunInterrupted) as caught:
            for _ in range(100):  # a user's loop of runs: the first Ctrl-C ends it
                simulate(
                    follower, RunConfig(duration=30.0), IntegratorConfig(rtol=1e-12, atol=1e-14)
                )
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    partial = caught.value.results
    assert isinstance(caught.value, KeyboardInterrupt)
    assert partial.status == "interrupted" and 0 < partial["t"][-1] < 30.0


# -- 3. extends -------------------------------------------------------------------------------


def test_extends_cycles_are_refused_with_the_chain(tmp_path):
    write_scenario(tmp_path / "a.toml", extends="b.toml")
    write_scenario(tmp_path / "b.toml", extends="a.toml")
    write_scenario(tmp_path / "self.toml", extends="self.toml")
    write_scenario(tmp_path / "c1.toml", extends="c2.toml")
    write_scenario(tmp_path / "c2.toml", extends="sub/c3.toml")
    write_scenario(tmp_path / "sub" / "c3.toml", extends="../c1.toml")
    for name, chain in (
        ("a.toml", "a.toml -> b.toml -> a.toml"),
        ("self.toml", "self.toml -> self.toml"),
        ("c1.toml", "c1.toml -> c2.toml -> c3.toml -> c1.toml"),
    ):
        with pytest.raises(PathctlError, match="extends itself") as caught:
            Scenario.load(tmp_path / name)
        assert chain in str(caught.value)
        assert_bad_input(run_cli("run", name, cwd=tmp_path, timeout=60), "extends itself")


def test_a_file_named_like_a_shipped_scenario_may_extend_it_through_another(tmp_path):
    write_scenario(tmp_path / "default.toml", extends="middle.toml", simulation={"duration": 1.0})
    write_scenario(tmp_path / "middle.toml", extends="default", control={"Kk": 0.7})
    sc = Scenario.load(tmp_path / "default.toml")
    assert sc["control"]["Kk"] == 0.7 and sc["simulation"]["duration"] == 1.0


# -- 4. a run is kept once simulated ---------------------------------------------------------


def test_a_missing_mesh_keeps_the_run(tmp_path):
    urdf = ARM4.read_text().replace(
        '<geometry><cylinder radius="0.02" length="0.15"/></geometry>',
        '<geometry><mesh filename="package://nowhere/hand.stl"/></geometry>',
    )
    (tmp_path / "arm.urdf").write_text(urdf)
    write_scenario(
        tmp_path / "s.toml",
        robot={"name": "arm.urdf", "frame": "tip"},
        path={"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.15},
        initial={"q": [0.0, 0.5, 1.0, 0.5]},
        simulation={"duration": 0.5},
    )
    done = run_cli("run", "s.toml", "--out", "out", "--no-plots", "--no-progress", cwd=tmp_path)
    assert_bad_input(done, "the run is saved", "animation.html")
    assert Results.load(tmp_path / "out" / "results.npz")["t"][-1] == pytest.approx(0.5)
    assert (tmp_path / "out" / "summary.json").is_file()


def test_a_terminal_that_cannot_print_the_summary_does_not_lose_the_run(tmp_path):
    write_scenario(tmp_path / "s.toml", extends="default", description="Bahn für κ = 1")
    env = {**os.environ, "PYTHONIOENCODING": "ascii"}
    args = ["run", "s.toml", *SHORT, "--out", "out", "--no-html", "--no-plots"]
    proc = start_cli(args, tmp_path, env=env)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "Bahn f\\xfcr \\u03ba = 1" in out  # escaped, not a UnicodeEncodeError
    assert (tmp_path / "out" / "results.npz").is_file()


def test_view_html_never_overwrites_the_results(tmp_path):
    run_cli("run", *SHORT, "--out", "out", "--no-html", "--no-plots", cwd=tmp_path)
    results = tmp_path / "out" / "results.npz"
    before = results.read_bytes()
    assert_bad_input(run_cli("view", str(results), "--html", str(results)), "does not end in .html")
    link = tmp_path / "same.html"
    link.symlink_to(results)
    assert_bad_input(run_cli("view", str(results), "--html", str(link)), "results file itself")
    assert results.read_bytes() == before


# -- 5. untrusted results files --------------------------------------------------------------


def _forged(path: Path, shape: tuple[int, ...], payload: bytes = b"\0" * 64) -> Path:
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": shape}
    )
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("t.npy", header.getvalue() + payload)
    return path


@pytest.mark.parametrize("command", ["plot", "view"])
def test_a_header_that_claims_a_huge_array_is_refused_unread(tmp_path, command):
    bad = _forged(tmp_path / "r.npz", (10**12,))
    assert bad.stat().st_size < 400
    args = [command, str(bad)] + (["--html", str(tmp_path / "v.html")] if command == "view" else [])
    assert_bad_input(run_cli(*args, timeout=60), "claims 8000000000000 bytes")


def test_a_zip_bomb_is_refused_before_decompressing(tmp_path):
    bomb = tmp_path / "bomb.npz"
    header = io.BytesIO()
    n = 150 * 2**20 // 8  # 150 MiB of zeros, a few hundred kB compressed
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (n,)}
    )
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as archive:
        with archive.open("t.npy", "w", force_zip64=True) as fh:
            fh.write(header.getvalue())
            chunk = b"\0" * 2**20
            for _ in range(150):
                fh.write(chunk)
    assert bomb.stat().st_size < 2**20
    with pytest.raises(PathctlError, match="MiB bound"):
        Results.load(bomb, max_bytes=100 * 2**20)
    with pytest.raises(PathctlError, match="not numbers"):
        Results.load(_object_array(tmp_path / "o.npz"))


def _object_array(path: Path) -> Path:
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "|O", "fortran_order": False, "shape": (1,)}
    )
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("t.npy", header.getvalue() + b"\0" * 8)
    return path


def test_a_results_file_whose_urdf_changed_is_not_shown_on_it(tmp_path):
    (tmp_path / "arm.urdf").write_text(ARM4.read_text())
    write_scenario(
        tmp_path / "s.toml",
        robot={"name": "arm.urdf", "frame": "tip"},
        path={"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.15},
        initial={"q": [0.0, 0.5, 1.0, 0.5]},
        simulation={"duration": 0.5},
    )
    done = run_cli("run", "s.toml", "--out", "out", "--no-plots", "--no-html", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    with (tmp_path / "arm.urdf").open("a") as fh:
        fh.write("<!-- edited -->\n")
    done = run_cli("view", "out/results.npz", "--html", "v.html", cwd=tmp_path)
    assert_bad_input(done, "SHA-256")
    assert not (tmp_path / "v.html").exists()


# -- 6. a robot's physics ----------------------------------------------------------------------

_HAND = '<inertia ixx="0.001" iyy="0.001" izz="0.0002" ixy="0" ixz="0" iyz="0"/>'


@pytest.mark.parametrize(
    ("old", "new", "what"),
    [
        ('<mass value="0.5"/>', '<mass value="-0.5"/>', "link 'hand' has negative mass"),
        (
            _HAND,
            _HAND.replace('ixx="0.001"', 'ixx="nan"'),
            "link 'hand' has an inertia that is not",
        ),
        (_HAND, _HAND.replace('ixy="0"', 'ixy="0.01"'), "link 'hand' has an inertia that is not"),
        (_HAND, _HAND.replace('izz="0.0002"', 'izz="0.01"'), "triangle inequality"),
        (
            '<axis xyz="0 1 0"/>\n    <limit lower="-2.0"',
            '<axis xyz="0 0 0"/>\n    <limit lower="-2.0"',
            "joint 'wrist' has the axis",
        ),
        ('lower="-2.5" upper="2.5"', 'lower="2.5" upper="-2.5"', "joint 'elbow' has lower = 2.5"),
        ('effort="10" velocity="3.0"', 'effort="-10" velocity="3.0"', "negative effort"),
    ],
)
def test_impossible_physics_is_refused_at_load_naming_the_part(tmp_path, old, new, what):
    text = ARM4.read_text()
    assert old in text
    (tmp_path / "arm.urdf").write_text(text.replace(old, new, 1))
    with pytest.raises(RobotModelError, match=what.replace("(", r"\(")):
        Robot.from_urdf(tmp_path / "arm.urdf", "tip")
    write_scenario(
        tmp_path / "s.toml",
        robot={"name": "arm.urdf", "frame": "tip"},
        path={"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.15},
    )
    assert_bad_input(run_cli("run", "s.toml", cwd=tmp_path, timeout=60), what)


def test_every_shipped_and_example_robot_passes_the_physics_check():
    for name in ("rtr", "ur3", "ur5", "panda", "kinova", "talos_arm"):
        Robot.load(name)
    Robot.load("baxter", frame="left_gripper")  # two arms and a head: the frame is not implied


# -- 7. paths ----------------------------------------------------------------------------------


def test_a_b_spline_that_turns_back_is_refused(tmp_path):
    write_scenario(
        tmp_path / "s.toml",
        extends="default",
        path={
            "type": "bspline",
            "points": [[1, 0, 0], [1.2, 0, 0], [1.4, 0, 0], [1.2, 0, 0], [1, 0, 0]],
        },
    )
    assert_bad_input(run_cli("run", "s.toml", cwd=tmp_path, timeout=60), "cusp")


def test_the_suggested_n1_0_is_accepted(tmp_path):
    from pathctl.frames import make_frame
    from pathctl.paths import Line

    line = Line([1.2, -1.0, 0.3], [0.3, 1.0, 0.2], s_min=0.0, s_max=2.0)
    with pytest.raises(PathctlError, match="n1_0 = ") as caught:
        make_frame("bishop-from-sf", line)
    text = str(caught.value).split("n1_0 = ")[1].split("]")[0] + "]"
    n1 = [float(x) for x in text.strip("[]").split(",")]
    frame = make_frame("bishop-arbitrary", line, n1_0=n1)
    assert abs(np.linalg.norm(frame(0.5).S[:, 1]) - 1) < 1e-12


# -- 8. outputs -------------------------------------------------------------------------------


LONG = [*MINUTES_LONG, "--no-progress"]


def test_two_runs_into_one_folder_do_not_mix(tmp_path):
    first = start_cli(["run", *LONG, "--out", "out"], tmp_path)
    assert wait_for(lambda: (tmp_path / "out" / ".pathctl.lock").exists(), 60)
    second = run_cli("run", *SHORT, "--out", "out", cwd=tmp_path, timeout=120)
    assert_bad_input(second, "another pathctl process", "is writing into")
    first.send_signal(signal.SIGTERM)
    _, err = first.communicate(timeout=60)
    assert first.returncode == 128 + signal.SIGTERM, err
    assert not (tmp_path / "out" / ".pathctl.lock").exists()
    assert not (tmp_path / "out" / "results.npz").exists()  # nothing of the second run either


def test_outputs_follow_the_umask_and_stale_staging_is_cleared(tmp_path):
    out = tmp_path / "out"
    stale = out / ".out.staging.killed"
    stale.mkdir(parents=True)
    (stale / "results.npz").write_bytes(b"half")
    old = os.umask(0o022)
    try:
        done = run_cli("run", *SHORT, "--out", str(out), "--no-html", "--no-plots")
    finally:
        os.umask(old)
    assert done.returncode == 0, done.stderr
    assert not stale.exists()
    for name in ("results.npz", "summary.json"):
        assert stat.S_IMODE((out / name).stat().st_mode) == 0o644


def test_a_dangling_output_link_is_named(tmp_path):
    (tmp_path / "link").symlink_to(tmp_path / "gone")
    assert_bad_input(run_cli("run", *SHORT, "--out", str(tmp_path / "link")), "symbolic link")


def test_the_plot_worker_leaves_no_matplotlib_folder(tmp_path):
    home, tmp = tmp_path / "home", tmp_path / "tmp"
    home.mkdir(mode=0o500)
    tmp.mkdir()
    env = {**os.environ, "HOME": str(home), "TMPDIR": str(tmp)}
    env.pop("MPLCONFIGDIR", None)
    env.pop("XDG_CONFIG_HOME", None)
    proc = start_cli(
        ["run", *SHORT, "--out", str(tmp_path / "out"), "--no-html"], tmp_path, env=env
    )
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert (tmp_path / "out" / "convergence.png").is_file()
    assert not list(tmp.glob("*matplotlib*")), list(tmp.iterdir())


# -- 9. the Python API -----------------------------------------------------------------------


class _GatePace:
    """A constant pace whose evaluation waits at a gate when it is armed (to hold one thread
    inside a step while another calls)."""

    def __init__(self) -> None:
        self.armed, self.inside, self.release = False, threading.Event(), threading.Event()

    def __call__(self, t: float) -> tuple[float, float, float]:
        if self.armed:
            self.inside.set()
            self.release.wait(10)
        return 0.1 * t, 0.1, 0.0

    def span(self, duration: float) -> tuple[float, float]:
        return (0.0, 0.1 * duration)

    def starting_at(self, s0: float) -> _GatePace:
        return self


def test_a_follower_refuses_a_second_thread_mid_step():
    from pathctl import PathFollower
    from pathctl.paths import Helix

    pace = _GatePace()
    follower = PathFollower(Robot.load("rtr"), Helix(1.0, 0.1), pace=pace, q0=[0.0, -0.8, 1.8])
    follower.reset()
    q, v = follower.q0, np.zeros(3)
    follower.step(0.0, q, v)
    pace.armed = True
    worker = threading.Thread(target=follower.step, args=(0.01, q, v))
    worker.start()
    assert pace.inside.wait(10)
    with pytest.raises(PathctlError, match="another thread"):
        follower.step(0.02, q, v)
    pace.release.set()
    worker.join(10)
    pace.armed = False
    assert follower.step(0.03, q, v).t == 0.03  # usable again once the first call is done


def test_bad_arguments_from_python_are_clear_errors():
    follower = Scenario.load("default").follower()
    follower.reset()
    q = follower.q0
    with pytest.raises(PathctlError, match="real numbers"):
        follower.step(0.0, q + 1j, np.zeros(3))
    with pytest.raises(PathctlError, match="t must be a finite time"):
        follower.step(None, q, np.zeros(3))
    for make, what in (
        (lambda: IntegratorConfig(rtol=-1), "rtol"),
        (lambda: IntegratorConfig(atol=0.0), "atol"),
        (lambda: RunConfig(duration=1e300), "duration"),
        (lambda: IntegratorConfig(method="Euler"), "method"),
    ):
        with pytest.raises(PathctlError, match=what):
            make()
    with pytest.raises(PathctlError, match="RunConfig or None"):
        simulate(follower, {"duration": 1.0})


def test_an_absurd_recording_rate_is_thinned_at_the_source():
    follower = Scenario.load("default").follower()
    res = simulate(follower, RunConfig(duration=0.2, output_rate=1e12, max_records=1000))
    assert res.status == "completed" and len(res["t"]) <= 1001
    assert res.meta["recording_decimated"] >= 2**20
    ref = simulate(follower, RunConfig(duration=0.2))
    np.testing.assert_allclose(res["q"][-1], ref["q"][-1], atol=1e-9)
