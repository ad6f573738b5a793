"""A run is kept once simulated, and outputs never mix: a missing mesh, a terminal that cannot
print, two runs into one folder, the umask, stale staging and dangling links.

From the third fault pass; each case runs what a user runs (the installed CLI, or pathctl's
functions) and checks what is left behind.
"""

from __future__ import annotations

import os
import signal
import stat

import pytest

from pathctl.sim.results import Results
from tests.conftest import ARM4
from tests.helpers import (
    MINUTES_LONG,
    assert_bad_input,
    run_cli,
    start_cli,
    wait_for,
    write_scenario,
)

SHORT = ["--set", "simulation.duration=0.5", "--no-progress"]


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


# -- an output that is not a regular file is written into, never replaced ------------------------


def test_a_fifo_or_a_link_to_one_is_written_into_and_kept(tmp_path):
    """``atomic_path`` on a FIFO (directly, and through a symbolic link as /dev/stdout is one):
    the content arrives through the FIFO, which stays a FIFO (it was renamed over, and as root
    ``--out /dev/null`` would have replaced the system's node); a link to a regular file keeps
    the link and replaces its file; a folder is refused in one line."""
    import threading

    from pathctl.exceptions import PathctlError
    from pathctl.files import write_text_atomic

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    link = tmp_path / "link"
    link.symlink_to(fifo)
    for target in (fifo, link):
        got: list[bytes] = []
        reader = threading.Thread(target=lambda got=got: got.append(fifo.read_bytes()), daemon=True)
        reader.start()
        write_text_atomic(target, "t,q1\n0,1\n")
        reader.join(timeout=10)
        assert got == [b"t,q1\n0,1\n"]
        assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and link.is_symlink()
    plain = tmp_path / "plain.csv"
    plain.write_text("old")
    alias = tmp_path / "alias.csv"
    alias.symlink_to(plain)
    write_text_atomic(alias, "new")
    assert alias.is_symlink() and plain.read_text() == "new"
    with pytest.raises(PathctlError, match="is a folder"):
        write_text_atomic(tmp_path, "x")


def test_export_to_stdout_writes_the_trajectory_alone(tmp_path):
    """``pathctl export --out /dev/stdout``: the CSV on stdout (its confirmation on stderr, not
    in the stream), and /dev/stdout still the link it was."""
    run_cli("run", *SHORT, "--no-plots", "--no-html", "--out", str(tmp_path), cwd=tmp_path)
    out = run_cli("export", str(tmp_path / "results.npz"), "--out", "/dev/stdout", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("t,q1_position") and len(lines) > 10
    assert all(line[0].isdigit() for line in lines[1:])
    assert "written to /dev/stdout" in out.stderr
    assert os.path.islink("/dev/stdout")


def test_a_signal_while_the_plots_are_drawn_keeps_the_run(tmp_path):
    """SIGTERM once the run is simulated, while its plots and page are made: the results and the
    summary land in the folder (they were discarded with the unfinished files), the unfinished
    plots do not, and the exit status says which signal."""
    out = tmp_path / "out"
    proc = start_cli(["run", *SHORT, "--out", str(out)], tmp_path)
    staged = lambda: list(out.glob(".out.staging.*/summary.json"))  # noqa: E731
    assert wait_for(lambda: bool(staged()) or proc.poll() is not None, timeout=240, every=0.005)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM
    assert Results.load(out / "results.npz")["t"][-1] == pytest.approx(0.5)
    assert (out / "summary.json").is_file()
    assert not list(out.glob("*.png")) and not list(out.glob(".out.staging.*"))


def test_a_run_without_plots_removes_the_last_runs_plots(tmp_path):
    """A run with its plots and page, then one into the same folder with --no-plots --no-html:
    the first run's PNGs and animation.html (they were left beside the new results, showing
    another run) are gone; a user's own file in the folder stays."""
    out = tmp_path / "out"
    done = run_cli("run", *SHORT, "--out", str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert list(out.glob("*.png")) and (out / "animation.html").is_file()
    (out / "notes.txt").write_text("mine")
    done = run_cli(
        "run", *SHORT, "--set", "control.Kk=2.0", "--out", str(out), "--no-plots", "--no-html"
    )
    assert done.returncode == 0, done.stderr
    assert not list(out.glob("*.png")) and not (out / "animation.html").exists()
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "notes.txt",
        "results.npz",
        "summary.json",
    ]
