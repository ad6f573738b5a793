"""Interrupts that reach their handler: termination signals end pathctl as Ctrl-C does, surely.

:func:`ctrl_c_on_termination` (the CLI's) turns SIGINT, SIGTERM and SIGHUP into
``KeyboardInterrupt``, so every command leaves through the same clean-up (a run keeps what it
computed, a viewer's server stops, a sweep cancels its queue). Python drops an exception raised
while a weakref callback or a ``__del__`` runs ("Exception ignored in ..."), so a signal arriving
then would be lost and the command would go on; the handler therefore raises again every
:data:`REPEAT` s until code that acts on the interrupt calls :func:`received` (the simulators
do, as they stop with the partial record; the CLI does, as it exits). :func:`last_signal` tells
which signal it was, for the exit status ``128 + signum``.
"""

from __future__ import annotations

import contextlib
import signal
import sys
from collections.abc import Iterator
from types import FrameType
from typing import Any

#: Seconds between the repeated interrupts of a signal that no handler has received yet.
REPEAT = 0.25

_last = signal.SIGINT
_pending = False


def last_signal() -> signal.Signals:
    """The signal that last ended (or is ending) the command: SIGINT unless a handler saw another."""
    return _last


def received() -> None:
    """Code that acts on the interrupt has it: stop raising it again."""
    global _pending
    if _pending:
        _pending = False
        signal.setitimer(signal.ITIMER_REAL, 0.0)


def _on_signal(signum: int, frame: FrameType | None) -> None:
    global _last, _pending
    _last, _pending = signal.Signals(signum), True
    signal.setitimer(signal.ITIMER_REAL, REPEAT)
    raise KeyboardInterrupt


def _again(signum: int, frame: FrameType | None) -> None:
    if _pending:
        signal.setitimer(signal.ITIMER_REAL, REPEAT)
        raise KeyboardInterrupt


def _quiet_unraisable(unraisable: Any) -> None:
    """Drop the "Exception ignored" report of an interrupt that landed in a callback (it is raised
    again, see the module's docstring); report anything else as Python does."""
    if _pending and isinstance(unraisable.exc_value, KeyboardInterrupt):
        return
    sys.__unraisablehook__(unraisable)


@contextlib.contextmanager
def ctrl_c_on_termination() -> Iterator[None]:
    """SIGINT, SIGTERM and SIGHUP raise ``KeyboardInterrupt`` inside the block, repeated until
    :func:`received` (main thread only; elsewhere the block changes nothing)."""
    global _last, _pending
    _last, _pending = signal.SIGINT, False
    handlers = {}
    for sig, handler in (
        (signal.SIGINT, _on_signal),
        (signal.SIGTERM, _on_signal),
        (signal.SIGHUP, _on_signal),
        (signal.SIGALRM, _again),
    ):
        with contextlib.suppress(ValueError, OSError):  # not the main thread: leave them
            handlers[sig] = signal.signal(sig, handler)
    hook = sys.unraisablehook
    if handlers:
        sys.unraisablehook = _quiet_unraisable
    try:
        yield
    finally:
        received()
        for sig, old in handlers.items():
            signal.signal(sig, old)
        sys.unraisablehook = hook
