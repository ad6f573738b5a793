"""One signal policy for every command that runs several simulations: compare, reproduce,
sweep and study stop on SIGINT and SIGTERM without a traceback, their workers with them, and a
Python loop of runs ends on Ctrl-C with the partial record.

From the third fault pass; each case runs what a user runs (the installed CLI, or pathctl's
functions) and checks what is left behind.
"""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest

from pathctl.app.scenario import Scenario
from pathctl.sim import IntegratorConfig, RunConfig, RunInterrupted, simulate
from tests.faults.procs import alive, children
from tests.helpers import (
    MINUTES_LONG,
    run_cli,
    start_cli,
    wait_for,
)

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


def test_sigterm_while_a_large_urdf_is_parsed_ends_the_command(tmp_path):
    """A URDF with a 15 MiB comment: ``ET.parse`` fed expat 64 KiB at a time, which scans a huge
    token again at each piece (2.8 s a parse, 17 s for ``pathctl robot``; a 100 MB comment had
    run past 120 s, deaf to SIGTERM). Read in one piece, the command ends on SIGTERM at once."""
    from tests.conftest import ARM4

    pad = "x" * (15 * 2**20)
    (tmp_path / "big.urdf").write_text(
        ARM4.read_text().replace("<robot", f"<!-- {pad} -->\n<robot", 1)
    )
    proc = start_cli(["robot", "./big.urdf"], tmp_path)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode in (128 + signal.SIGTERM, -signal.SIGTERM), err
    assert "Traceback" not in err
    done = run_cli("robot", "./big.urdf", cwd=tmp_path, timeout=60)
    assert done.returncode == 0 and "yaw" in done.stdout, done.stderr
