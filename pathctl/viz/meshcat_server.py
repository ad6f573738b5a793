"""meshcat's server, bound to the loopback interface and tied to the life of whoever started it.

meshcat's own server (``meshcat.servers.zmqserver``) binds its ZeroMQ socket to 127.0.0.1 but its
web server to every interface (tornado's default address), and its launcher leaves the process
running when the parent dies. pathctl runs it as ``python -m pathctl.viz.meshcat_server`` instead:
the web application's ``listen`` is given 127.0.0.1, so both sockets are loopback-only, and
:func:`start` puts it in its own process group with a parent-death signal (Linux), so it ends with
pathctl whatever signal ends pathctl (SIGKILL included). The first two lines it prints are
``zmq_url=...`` and ``web_url=...``.
"""

from __future__ import annotations

import ctypes
import functools
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass

from pathctl.exceptions import PathctlError

LOOPBACK = "127.0.0.1"
_PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:  # runs in the child between fork and exec
    """Ask the kernel to end this process when its parent dies (Linux's PR_SET_PDEATHSIG)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:  # not Linux: the parent's signal handlers still stop the server
        pass


@dataclass
class Server:
    """A running server: its process, ZeroMQ and web URLs."""

    process: subprocess.Popen
    zmq_url: str
    web_url: str

    def stop(self, timeout: float = 5.0) -> None:
        """End the server's whole process group (SIGTERM, then SIGKILL)."""
        if self.process.poll() is not None:
            return
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(self.process.pid, sig)
            except ProcessLookupError:
                return
            try:
                self.process.wait(timeout=timeout)
                return
            except subprocess.TimeoutExpired:
                continue


def start(timeout: float = 30.0) -> Server:
    """Start the loopback meshcat server in its own process group, dying with this process."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "pathctl.viz.meshcat_server"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
        text=True,
        start_new_session=True,
        preexec_fn=die_with_parent if sys.platform.startswith("linux") else None,
    )
    urls: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    assert proc.stdout is not None
    while len(urls) < 2:
        line = proc.stdout.readline()
        if not line or time.monotonic() > deadline:
            Server(proc, "", "").stop()
            raise PathctlError("the meshcat server did not start (no URL printed)")
        key, _, value = line.strip().partition("=")
        if key in ("zmq_url", "web_url"):
            urls[key] = value
    return Server(proc, urls["zmq_url"], urls["web_url"])


def main() -> None:
    """Run meshcat's server bound to 127.0.0.1 (the child process :func:`meshcat_server` starts)."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            app.listen = functools.partial(app.listen, address=LOOPBACK)
            return app

    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
