"""The fault suite: signals, kills, torn files, concurrent writers, read-only places, bad input.

Each case runs the installed ``pathctl`` (or pathctl's own functions) as a user would meet it and
checks what is left behind: processes, listening sockets, files on disk.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pathctl.app.sweep import FIELDS, read_table
from pathctl.app.sweep_table import Table, TableBusy
from pathctl.exceptions import PathctlError
from pathctl.sim.results import Results
from tests.faults.procs import alive, children, listening, port_listening
from tests.helpers import CLI, MINUTES_LONG, assert_bad_input, run_cli, start_cli, wait_for

_start = start_cli


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def short_run(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("faults") / "results.npz"
    from pathctl.app.scenario import Scenario

    Scenario.load("default", ["simulation.duration=2.0"]).run().save(path)
    return path


# -- 1. the viewer: loopback only, nothing left after any signal ---------------------------------


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGKILL, signal.SIGINT])
def test_view_listens_on_loopback_only_and_leaves_nothing(short_run, tmp_path, sig):
    proc = _start(["view", str(short_run), "--seconds", "120"], tmp_path)
    line = proc.stdout.readline()
    assert "meshcat viewer at http://127.0.0.1:" in line, proc.stderr.read()
    port = int(line.split("127.0.0.1:")[1].split("/")[0])
    tree = children(proc.pid)
    assert tree, "the server is a child process"
    addresses = listening([proc.pid, *tree])
    assert addresses and all(a.startswith("127.0.0.1:") for a in addresses), addresses
    proc.send_signal(sig)
    proc.wait(timeout=30)
    assert wait_for(lambda: not any(alive(p) for p in tree), 15), "a server process survived"
    assert wait_for(lambda: not port_listening(port), 10), "the port is still served"


def test_static_pages_need_no_server(short_run, tmp_path):
    from pathctl.app.scene import write_html

    before = children(os.getpid())
    write_html(Results.load(short_run), tmp_path / "a.html")
    assert children(os.getpid()) == before  # no server process was started
    assert "pathctlCommands" in (tmp_path / "a.html").read_text()


# -- 2. atomic outputs ---------------------------------------------------------------------------


SAVER = """
import sys
import numpy as np
from pathctl.sim.results import Results
res = Results.load(sys.argv[1])
arrays = {k: v.repeat(40, axis=0) for k, v in res.arrays.items()}
arrays["t"] = 1e-3 * np.arange(len(arrays["t"]))  # a record's t increases
big = Results(arrays, res.meta)
print("ready", flush=True)
while True:
    big.save(sys.argv[2])
"""


def test_kill_9_during_save_leaves_the_previous_file_whole(short_run, tmp_path):
    target = tmp_path / "results.npz"
    Results.load(short_run).save(target)
    for delay in (0.3, 0.7, 1.1, 1.6):
        proc = subprocess.Popen(
            [sys.executable, "-c", SAVER, str(short_run), str(target)],
            stdout=subprocess.PIPE,
            text=True,
        )
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(delay)
        proc.kill()
        proc.wait()
        loaded = Results.load(target)  # whole: the old one or a new one, never torn
        assert len(loaded["t"]) in (201, 201 * 40)


def test_an_interrupted_run_keeps_the_previous_results(tmp_path):
    out = tmp_path / "out"
    done = run_cli(
        "run", "--set", "simulation.duration=1.0", "--out", str(out), "--no-html", timeout=300
    )
    assert done.returncode == 0, done.stderr
    before = {p.name: _digest(p) for p in out.iterdir() if p.is_file()}
    proc = _start(
        [
            "run",
            *MINUTES_LONG,
            "--out",
            str(out),
            "--no-html",
        ],
        tmp_path,
    )
    time.sleep(8.0)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, proc.stderr.read()
    after = {p.name: _digest(p) for p in out.iterdir() if p.is_file() and p.name in before}
    assert after == before  # the earlier run's set is untouched
    partial = Results.load(out / "interrupted-results.npz")
    assert partial.status == "interrupted" and partial["t"][-1] > 0
    left = [p.name for p in out.iterdir() if p.name.startswith(".") and p.name != ".pathctl-files"]
    assert not left  # no staging folder or lock left (the manifest is the first run's)


@pytest.mark.parametrize("where", ["file", "under-file", "proc"])
def test_unwritable_output_is_refused_before_simulating(tmp_path, where):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    out = {"file": blocker, "under-file": blocker / "sub", "proc": Path("/proc/pathctl-out")}[where]
    done = run_cli("run", "--out", str(out), timeout=120)
    assert_bad_input(done, "cannot ")
    assert "status " not in done.stdout and "simulating" not in done.stderr  # nothing simulated
    assert blocker.read_text() == "x"


@pytest.mark.parametrize(
    "content", [b"", b"hello\n", b"PK\x03\x04broken", b"\x93NUMPY\x01\x00trunc"]
)
@pytest.mark.parametrize("command", ["plot", "view"])
def test_damaged_results_files_are_one_line_errors(tmp_path, content, command):
    bad = tmp_path / "results.npz"
    bad.write_bytes(content)
    args = [command, str(bad)] + (["--html", str(tmp_path / "v.html")] if command == "view" else [])
    assert_bad_input(run_cli(*args, timeout=120))


def test_truncated_and_ragged_results_are_refused(short_run, tmp_path):
    data = short_run.read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(PathctlError, match="not a readable"):
        Results.load(tmp_path / "cut.npz")
    res = Results.load(short_run)
    arrays = dict(res.arrays)
    arrays["u"] = arrays["u"][:-3]
    Results(arrays, res.meta).save(tmp_path / "ragged.npz")
    with pytest.raises(PathctlError, match="inconsistent: u"):
        Results.load(tmp_path / "ragged.npz")
    Results({"t": np.zeros(0)}, {}).save(tmp_path / "empty.npz")
    with pytest.raises(PathctlError, match="no usable time axis"):
        Results.load(tmp_path / "empty.npz")


# -- 3. the sweep table --------------------------------------------------------------------------


SWEEP = ["sweep", "default", "--set", "simulation.duration=0.5", "--no-progress"]


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_a_second_sweep_on_the_table_refuses_naming_the_holder(tmp_path):
    table = tmp_path / "t.csv"
    with Table(table, FIELDS):
        with pytest.raises(TableBusy, match=f"another sweep \\(pid {os.getpid()}\\)"):
            Table(table, FIELDS).__enter__()
        done = run_cli(*SWEEP, "--param", "control.Kk=0.5", "--out", str(table), timeout=120)
        assert done.returncode == 2 and "another sweep" in done.stderr
    done = run_cli(
        *SWEEP, "--param", "control.Kk=0.5,1.0", "--out", str(table), "--workers", "1", timeout=300
    )
    assert done.returncode == 0, done.stderr
    again = run_cli(
        *SWEEP, "--param", "control.Kk=0.5,1.0", "--out", str(table), "--workers", "1", timeout=300
    )
    assert again.returncode == 0
    text = table.read_text()
    assert text.count("id,scenario") == 1 and len(_rows(table)) == 2


def test_torn_rows_and_headers_are_repaired_and_redone(tmp_path):
    table = tmp_path / "t.csv"
    subprocess.run(
        [CLI, *SWEEP, "--param", "control.Kk=0.5,1.0,1.5", "--out", str(table), "--workers", "2"],
        check=True,
        capture_output=True,
        timeout=300,
    )
    whole = table.read_text()
    lines = whole.splitlines(keepends=True)
    # a repeated header (two old sweeps) and a row cut mid-line (a crash while writing)
    table.write_text(lines[0] + lines[1] + lines[0] + lines[2] + lines[3][:25])
    assert len(read_table(table)) == 2
    done = run_cli(
        *SWEEP,
        "--param",
        "control.Kk=0.5,1.0,1.5",
        "--out",
        str(table),
        "--workers",
        "1",
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "torn last line" in done.stderr and "repeated header" in done.stderr
    rows = _rows(table)
    assert len(rows) == 3 and len({r["id"] for r in rows}) == 3
    assert "3 runs" in done.stdout and "3 ran" in done.stdout
    # a header cut short, no rows: restored
    table.write_text(lines[0][:20])
    assert Table(table, FIELDS).read() == []
    with Table(table, FIELDS):
        pass
    assert table.read_text() == lines[0]
    # a file of other columns is refused, not overwritten
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    with pytest.raises(PathctlError, match="not a pathctl sweep table"):
        Table(other, FIELDS).__enter__()
    assert other.read_text() == "a,b\n1,2\n"


SLOW = [
    "--set",
    "simulation.duration=4.0",
    "--set",
    'simulation.method="RK45"',
    "--set",
    "simulation.rtol=1e-11",
    "--set",
    "simulation.atol=1e-13",
]


def test_ctrl_c_cancels_the_queue_at_once_and_keeps_finished_rows(tmp_path):
    table = tmp_path / "t.csv"
    values = ",".join(f"{0.3 + 0.01 * i:.2f}" for i in range(12))
    proc = _start(
        [*SWEEP, *SLOW, "--param", f"control.Kk={values}", "--out", str(table), "--workers", "2"],
        tmp_path,
    )
    assert wait_for(lambda: table.is_file() and len(read_table(table)) >= 1, 240)
    workers = children(proc.pid)
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=60)  # a hang guard; how soon it ends is scripts/bench.py's to measure
    assert proc.returncode == 130
    kept = read_table(table)
    assert 1 <= len(kept) < 12
    assert wait_for(lambda: not any(alive(p) for p in workers), 15)


def test_sigkill_of_a_sweep_takes_its_workers_along(tmp_path):
    table = tmp_path / "t.csv"
    proc = _start(
        [
            *SWEEP,
            *SLOW,
            "--param",
            "control.Kk=0.3,0.4,0.5,0.6",
            "--out",
            str(table),
            "--workers",
            "2",
        ],
        tmp_path,
    )
    assert wait_for(lambda: len(children(proc.pid)) >= 2, 60)
    time.sleep(2.0)
    workers = children(proc.pid)
    proc.kill()
    proc.wait()
    assert wait_for(lambda: not any(alive(p) for p in workers), 15), "orphaned workers"


def _kills_its_worker(scenario, overrides, *args):
    """run_one, except that the run with Kk = 0.4 kills its own worker process (as a crash in
    native code or the out-of-memory killer would)."""
    if "control.Kk=0.4" in overrides:
        os.kill(os.getpid(), signal.SIGKILL)
    return _REAL_RUN_ONE(scenario, overrides, *args)


_REAL_RUN_ONE = None


def test_a_dead_worker_becomes_a_failed_row_and_the_sweep_goes_on(tmp_path, monkeypatch):
    import pathctl.app.sweep as sweep_module

    global _REAL_RUN_ONE
    _REAL_RUN_ONE = sweep_module.run_one
    monkeypatch.setattr(sweep_module, "run_one", _kills_its_worker)  # forked workers see it
    table = tmp_path / "t.csv"
    rows = sweep_module.sweep(
        "default",
        {"control.Kk": ["0.3", "0.4", "0.5", "0.6"]},
        table,
        fixed=["simulation.duration=0.5"],
        workers=2,
    )
    by_kk = {json.loads(r["overrides"])[1]: r for r in rows}
    assert len(rows) == 4
    dead = by_kk["control.Kk=0.4"]
    assert dead["status"] == "failed" and "worker process died" in dead["reason"]
    assert all(by_kk[f"control.Kk={k}"]["status"] == "completed" for k in ("0.3", "0.5", "0.6"))


# -- 5. bounded work -----------------------------------------------------------------------------


def test_the_record_is_bounded_by_decimation():
    from pathctl.sim.recorder import Recorder

    rec = Recorder(max_rows=100, chunk=16)
    for i in range(1000):
        rec.append({"t": i, "q": np.full(3, i)}, force=i == 999)  # ints kept as floats
    t = rec.stacked()["t"]
    assert len(t) <= 100 and rec.decimation == 16
    assert t.dtype == np.float64 and t[0] == 0.0 and t[-1] == 999.0 and np.all(np.diff(t) > 0)
    assert np.allclose(rec.stacked()["q"][:, 0], t)


def test_absurd_gains_end_quickly_with_a_message(tmp_path):
    from pathctl.app.scenario import Scenario

    over = ["control.Kk=2e5", "simulation.duration=0.5", "limits.enabled=false"]  # the bare loop
    with pytest.raises(PathctlError, match="the digital controller is unstable at 1000 Hz"):
        Scenario.load("default", over).run()  # refused by a 1-kHz controller, before it runs
    res = Scenario.load("default", [*over, "simulation.loop=continuous"]).run()
    assert res.meta["method"] == "DOP853 -> LSODA" and res.status == "completed"
    # bounded work, not wall time: each method's budget (max_rate per simulated second past a
    # floor of 20,000 right-hand sides) spent at most once before the next takes over
    assert res.meta["rhs_evaluations"] < 3 * (20_000 + 500_000 * 0.5)
    for gain, named in (("Kk", "the kinematic gain Kk"), ("Kd", "Kd gives the velocity loop")):
        with pytest.raises(PathctlError) as info:  # no integrator follows: refused before
            Scenario.load("default", [f"control.{gain}=1e9", "simulation.duration=0.5"]).run()
        assert named in str(info.value) and "\n" not in str(info.value)
    from pathctl.sim.base import SimulationStop
    from pathctl.sim.continuous import StiffnessGuard

    guard = StiffnessGuard(None, max_rate=1000.0)  # an implicit method the user chose
    assert not guard.over_budget(5.0, 19_000) and not guard.over_budget(30.0, 25_000)
    assert guard.over_budget(10.0, 25_000)  # 2500 per simulated second, past the floor
    with pytest.raises(SimulationStop, match="cap 1000.*gain far too high"):
        guard.stop(10.0, 25_000)
    with pytest.raises(PathctlError, match="Kk = 2500 1/s times the period"):
        Scenario.load(
            "default", ["nonideal.enabled=true", "control.Kk=2500.0", "simulation.duration=0.1"]
        ).run()
    with pytest.raises(PathctlError, match="Bishop frame's table would need"):
        Scenario.load("default", ["pace.sdot=1e9"]).build()
    res = Scenario.load(  # a 30-s run at rtol 1e-13 takes ~0.4 s: 20x the wall budget
        "default", ["simulation.max_wall=0.02", "simulation.rtol=1e-13", "simulation.atol=1e-15"]
    ).run()
    assert res.status == "stopped" and "max_wall = 0.02 s" in res.reason


def test_cli_options_and_addresses_are_checked(short_run, tmp_path):
    for args, what in (
        (["view", str(short_run), "--speed", "1e-6", "--html", "x.html"], "keyframes"),
        (["view", str(short_run), "--fps", "0"], "--fps"),
        (["view", str(short_run), "--fps", "-5"], "--fps"),
        (["sweep", "default", "--workers", "-1"], "--workers"),
        (["sweep", "default", "--out", str(tmp_path)], "is a folder"),
        (["frames", "--s-max", "inf"], "--s-max"),
        (
            [
                "sweep",
                "default",
                "--param",
                "control.Kk=0.5",
                "--dask",
                "tcp://127.0.0.1:1",
                "--no-progress",
                "--out",
                "d.csv",
            ],
            "cannot reach the Dask scheduler",
        ),
    ):
        assert_bad_input(run_cli(*args, cwd=tmp_path, timeout=120), what)


def test_a_full_disk_leaves_the_previous_run_whole(tmp_path):
    """A real full disk: a 1.2 MB tmpfs (needs root, as CI runs); a small run fits, a 30-s run with
    its page does not: it is refused with a message and the small run's files stay as they were."""
    disk = tmp_path / "disk"
    disk.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=1200k", "tmpfs", str(disk)], capture_output=True
    )
    if mounted.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        out = disk / "out"
        small = [CLI, "run", "--set", "simulation.duration=1.0", "--out", str(out), "--no-html"]
        assert subprocess.run(small, capture_output=True, timeout=300).returncode == 0
        before = {p.name: _digest(p) for p in out.iterdir()}
        done = run_cli("run", "--out", str(out), timeout=300)
        assert done.returncode == 2 and "No space left on device" in done.stderr
        assert "previous results are untouched" in done.stderr
        assert {p.name: _digest(p) for p in out.iterdir()} == before
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)
