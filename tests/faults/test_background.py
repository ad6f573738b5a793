"""The forked plot worker of ``pathctl run`` (:mod:`pathctl.app.background`): the same files
whether the child or the parent draws them, a failed or killed child covered by the parent, and
nothing left running whatever ends pathctl."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
from matplotlib.image import imread

from pathctl.app.background import Background
from pathctl.sim.results import Results
from pathctl.viz.plots import plot_run
from tests.faults.procs import alive, children
from tests.helpers import wait_for

CLI = str(Path(sys.executable).parent / "pathctl")


def _write(path: Path):
    def job(text: str) -> None:
        path.write_text(f"{text} from {os.getpid()}")

    return job


def _fresh(body: str, tmp_path: Path) -> None:
    """Run ``body`` (asserts included) in a fresh interpreter: the process under test must have no
    other threads (pytest's may, from earlier tests: Background then rightly refuses to fork)."""
    prelude = textwrap.dedent(
        """
        import os, signal, sys, time
        from pathlib import Path
        from pathctl.app.background import Background
        from tests.faults.procs import alive, children
        tmp = Path(sys.argv[1])
        def write(path):
            def job(text):
                path.write_text(f"{text} from {os.getpid()}")
            return job
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", prelude + textwrap.dedent(body), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert done.returncode == 0, done.stderr


def test_the_child_does_the_job_and_exits(tmp_path):
    _fresh(
        """
        out = tmp / "job.txt"
        with Background(lambda: None, write(out)) as bg:
            child = bg.pid
            assert child is not None and alive(child) and children(os.getpid()) == [child]
            bg.submit("hello")
            bg.join()
        assert bg.ran_in_child and out.read_text() == f"hello from {child}"
        assert not alive(child) and not children(os.getpid())
        """,
        tmp_path,
    )


def test_more_jobs_run_side_by_side_and_a_failed_one_is_redone(tmp_path):
    """Two jobs: the second in a fork of the prepared child (another pid, the same parent); a
    second job that fails there is run again by the child; a child killed mid-job takes its fork
    with it."""
    _fresh(
        """
        first, second = tmp / "first.txt", tmp / "second.txt"
        with Background(lambda: None, write(first), write(second)) as bg:
            child = bg.pid
            bg.submit("both")
            bg.join()
        assert bg.ran_in_child and first.read_text() == f"both from {child}"
        helper = int(second.read_text().rsplit(" ", 1)[1])
        assert helper not in (child, os.getpid()) and not alive(helper)

        def flaky(text):  # fails the first time (in the fork), then works (in the child)
            marker = tmp / "failed-once"
            if not marker.exists():
                marker.write_text(str(os.getpid()))
                raise RuntimeError("the fork fails")
            (tmp / "flaky.txt").write_text(f"{text} from {os.getpid()}")

        with Background(lambda: None, write(first), flaky) as bg:
            child = bg.pid
            bg.submit("again")
            bg.join()
        assert bg.ran_in_child and (tmp / "flaky.txt").read_text() == f"again from {child}"
        assert int((tmp / "failed-once").read_text()) not in (child, os.getpid())

        import threading
        out = tmp / "threads.txt"

        def share(text):  # both shares in the child when prepare left a thread running
            with out.open("a") as f:
                f.write(f"{os.getpid()} ")

        def busy():
            threading.Thread(target=time.sleep, args=(30,), daemon=True).start()

        with Background(busy, share, share) as bg:
            child = bg.pid
            bg.submit("t")
            bg.join()
        assert bg.ran_in_child and out.read_text().split() == [str(child)] * 2

        def slow(text):
            (tmp / "slow.pid").write_text(str(os.getpid()))
            time.sleep(60)

        bg = Background(lambda: None, slow, slow)
        bg.submit("never")
        deadline = time.monotonic() + 30
        while len(children(bg.pid)) < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        forks = children(bg.pid)
        assert len(forks) == 1
        bg.close()
        deadline = time.monotonic() + 15
        while alive(forks[0]) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert not alive(forks[0]) and not children(os.getpid())
        """,
        tmp_path,
    )


def test_a_killed_or_failing_child_is_covered_by_the_parent(tmp_path):
    _fresh(
        """
        out = tmp / "job.txt"
        with Background(lambda: time.sleep(30), write(out)) as bg:
            os.kill(bg.pid, signal.SIGKILL)
            bg.submit("again")  # the pipe's reader is gone: no error here
            bg.join()
        assert bg.ran_in_child is False and out.read_text() == f"again from {os.getpid()}"

        def broken(text):
            raise ValueError(f"cannot plot {text} in {os.getpid()}")

        with Background(lambda: None, broken) as bg:
            assert bg.pid is not None
            bg.submit("x")
            try:
                bg.join()  # the parent's own run of the job raises the error
            except ValueError as exc:
                assert str(exc) == f"cannot plot x in {os.getpid()}"
            else:
                raise AssertionError("no error")
        """,
        tmp_path,
    )


def test_close_kills_a_child_whose_job_was_abandoned(tmp_path):
    _fresh(
        """
        with Background(lambda: time.sleep(60), write(tmp / "never.txt")) as bg:
            child = bg.pid
            assert child is not None
        assert not alive(child) and not (tmp / "never.txt").exists()
        """,
        tmp_path,
    )


def test_a_stuck_child_is_killed_and_covered(tmp_path):
    _fresh(
        """
        out = tmp / "job.txt"
        job = write(out)
        with Background(lambda: None, lambda text: (time.sleep(60), job(text))) as bg:
            child = bg.pid
            assert child is not None
            bg.submit("late")
            bg.jobs = (job,)  # the parent's own run is the quick one
            bg.join(timeout=1.0)
        assert not alive(child)
        assert bg.ran_in_child is False and out.read_text() == f"late from {os.getpid()}"
        """,
        tmp_path,
    )


def test_the_child_dies_with_its_parent_on_sigkill(tmp_path):
    script = textwrap.dedent(
        """
        import sys, time
        from pathctl.app.background import Background
        bg = Background(lambda: time.sleep(120), lambda text: None)
        print(bg.pid, flush=True)
        time.sleep(120)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    child = int(proc.stdout.readline())
    assert alive(child)
    proc.kill()
    proc.wait()
    assert wait_for(lambda: not alive(child), 30), "the plot worker outlived pathctl"


def test_pathctl_run_draws_the_same_plots_in_the_child(tmp_path):
    out = tmp_path / "run"
    done = subprocess.run(
        [CLI, "run", "--set", "simulation.duration=2.0", "--out", str(out), "--no-html"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    here = tmp_path / "here"
    written = plot_run(Results.load(out / "results.npz"), here)
    assert len(written) == 8
    for png in written:
        np.testing.assert_array_equal(imread(out / png.name), imread(png), err_msg=png.name)


def test_an_interrupted_run_leaves_no_plot_worker(tmp_path):
    proc = subprocess.Popen(
        [CLI, "run", "--set", "simulation.duration=3000", "--set", "pace.sdot=0.001"]
        + ["--set", "simulation.rtol=1e-13", "--out", str(tmp_path / "out"), "--no-html"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert wait_for(lambda: len(children(proc.pid)) >= 1, 60)
    workers = children(proc.pid)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, proc.stderr.read()
    assert wait_for(lambda: not any(alive(p) for p in workers), 15), "orphaned plot worker"


def test_no_fork_beside_other_threads(tmp_path):
    import threading

    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    try:
        with Background(lambda: None, _write(tmp_path / "job.txt")) as bg:
            assert bg.pid is None
            bg.submit("here")
            bg.join()
    finally:
        stop.set()
        thread.join()
    assert bg.ran_in_child is False
    assert (tmp_path / "job.txt").read_text() == f"here from {os.getpid()}"
