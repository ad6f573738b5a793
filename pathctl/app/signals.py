"""Termination signals end pathctl the way Ctrl-C does.

:func:`ctrl_c_on_termination` installs handlers that turn SIGTERM and SIGHUP into
``KeyboardInterrupt``, so every command leaves through the same clean-up (a run keeps what it
computed, a viewer's server stops, a sweep cancels its queue); :func:`last_signal` tells which signal
it was, for the exit status ``128 + signum``.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from types import FrameType

_last = signal.SIGINT


def last_signal() -> signal.Signals:
    """The signal that last ended (or is ending) the command: SIGINT unless a handler saw another."""
    return _last


def _on_signal(signum: int, frame: FrameType | None) -> None:
    global _last
    _last = signal.Signals(signum)
    raise KeyboardInterrupt


@contextlib.contextmanager
def ctrl_c_on_termination() -> Iterator[None]:
    """SIGTERM and SIGHUP raise ``KeyboardInterrupt`` inside the block (main thread only)."""
    global _last
    _last = signal.SIGINT
    handlers = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        with contextlib.suppress(ValueError, OSError):  # not the main thread: leave them
            handlers[sig] = signal.signal(sig, _on_signal)
    try:
        yield
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
