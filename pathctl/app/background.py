"""A forked worker that gets ready while the parent works, then does one job when told.

``pathctl run`` forks one before simulating: the child imports matplotlib (half a second) on the
second core while the parent integrates, waits for the results file, draws the plots (half of them
in a fork of itself, which inherits the imports) while the parent writes animation.html, and exits.
The parent never depends on it:

- :meth:`Background.submit` hands the child the job's argument (one line on a pipe);
- :meth:`Background.join` waits for it and, if the child failed, was killed, did not finish in time,
  or was never forked (a platform without ``fork``, or a process with other threads, which a fork
  could leave holding a lock), runs the job in the parent instead, so the files are the same either
  way and a failure in the child surfaces as the parent's own error;
- :meth:`Background.close` (also on ``with`` exit) kills a child still running. On Linux the child
  is also killed by the kernel when the parent dies, whatever signal ends it (PR_SET_PDEATHSIG).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Callable

_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except OSError:  # not Linux: close() and the parent's signal handlers still end it
        pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


class Background:
    """``job(argument)`` in a forked child, prepared by ``prepare()`` while the parent works; each of
    ``more`` jobs on the same argument in a fork of the prepared child (it inherits what
    ``prepare`` loaded), so that the jobs run side by side on the machine's cores."""

    def __init__(
        self, prepare: Callable[[], None], job: Callable[[str], None], *more: Callable[[str], None]
    ) -> None:
        self.prepare, self.jobs = prepare, (job, *more)
        self.pid: int | None = None
        self._pipe: int | None = None
        self._argument: str | None = None
        self.ran_in_child: bool | None = None
        if not hasattr(os, "fork") or threading.active_count() > 1:
            return  # no fork, or threads that a fork could leave holding a lock: run in join()
        read, write = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        parent = os.getpid()
        try:
            pid = os.fork()
        except OSError:
            os.close(read)
            os.close(write)
            return
        if pid == 0:  # the child: never returns
            os.close(write)
            self._child(parent, read)
        os.close(read)
        self.pid, self._pipe = pid, write

    def _child(self, parent: int, read: int) -> None:
        code = 1
        try:
            _die_with_parent(parent)
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
                signal.signal(sig, signal.SIG_DFL)
            self.prepare()
            with os.fdopen(read, "r", encoding="utf-8") as pipe:
                argument = pipe.readline()
            if argument.endswith("\n"):  # a whole line: the parent submitted the job
                self._run_all(argument[:-1])
                code = 0
        except BaseException:  # the parent runs the job itself and reports its error
            code = 1
        finally:
            os._exit(code)

    def _run_all(self, argument: str) -> None:
        """In the child: the first job here, each other in a fork of this process (dying with it);
        a job whose fork failed, or could not be made (``prepare`` left threads running, which a
        fork could leave holding a lock), is run here after the first."""
        me = os.getpid()
        forks: list[tuple[int, Callable[[str], None]]] = []
        for job in self.jobs[1:]:
            if threading.active_count() > 1:
                forks.append((0, job))
                continue
            try:
                pid = os.fork()
            except OSError:
                forks.append((0, job))
                continue
            if pid == 0:  # the grandchild: one job, then out
                code = 1
                try:
                    _die_with_parent(me)
                    job(argument)
                    code = 0
                finally:
                    os._exit(code)
            forks.append((pid, job))
        self.jobs[0](argument)
        for pid, job in forks:
            done = pid != 0 and os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) == 0
            if not done:
                job(argument)

    def submit(self, argument: str) -> None:
        """Start the job on ``argument`` (one line of text) in the child, or remember it."""
        if "\n" in argument:
            raise ValueError("the argument must be one line")
        self._argument = argument
        if self._pipe is not None:
            try:
                os.write(self._pipe, (argument + "\n").encode("utf-8"))
            except OSError:  # the child is gone: join() runs the job here
                pass
            os.close(self._pipe)
            self._pipe = None

    def join(self, timeout: float = 300.0) -> None:
        """Wait for the submitted job (at most ``timeout`` s, then the child is killed); run it
        here if the child did not finish it."""
        if self._argument is None:
            raise RuntimeError("join() before submit()")
        self.ran_in_child = False
        if self.pid is not None:
            end = time.monotonic() + timeout
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            while pid == 0 and time.monotonic() < end:
                time.sleep(0.005)
                pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid == 0:  # stuck: give up on it
                self.close()
            else:
                self.pid = None
                self.ran_in_child = os.waitstatus_to_exitcode(status) == 0
        if not self.ran_in_child:
            for job in self.jobs:
                job(self._argument)

    def close(self) -> None:
        """Stop a child still running (the job abandoned) and release the pipe."""
        if self._pipe is not None:
            os.close(self._pipe)
            self._pipe = None
        if self.pid is not None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signal.SIGKILL)
            with contextlib.suppress(ChildProcessError):
                os.waitpid(self.pid, 0)
            self.pid = None

    def __enter__(self) -> Background:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
