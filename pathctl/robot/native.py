"""Pinocchio's URDF builders run with the C++ console caught: urdfdom writes its reasons to the
process's stderr (each with the C++ source file and line it came from) and pinocchio then raises
only "does not contain a valid URDF model"; :func:`from_urdf` turns both into one line that says
what urdfdom found."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

from pathctl.exceptions import RobotModelError, native_message

T = TypeVar("T")

#: urdfdom's reasons a message keeps, at most, and the characters of each (it quotes the
#: attribute it could not read: never a file's content beyond that).
REASONS = 3
REASON_CHARS = 160


@contextlib.contextmanager
def caught_stderr(into: list[str]) -> Iterator[None]:
    """File descriptor 2 sent to a temporary file for the block; what was written lands in
    ``into`` (a C++ library's console writes there, past :data:`sys.stderr`)."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            into.append(sink.read(64 * 1024).decode(errors="replace"))


def urdfdom_reasons(text: str) -> list[str]:
    """The ``Error:`` lines of urdfdom's console output, without where in its source they were
    raised."""
    return [
        line.removeprefix("Error:").strip()[:REASON_CHARS]
        for line in text.splitlines()
        if line.startswith("Error:")
    ]


def from_urdf(build: Callable[..., T], path: str | Path, *args: Any, **kwargs: Any) -> T:
    """``build(str(path), *args, **kwargs)`` (a ``pin.buildModel…FromUrdf``), or a
    :class:`~pathctl.exceptions.RobotModelError` naming urdfdom's reasons (else pinocchio's
    message, its C++ source lines dropped). Console output of a build that succeeds is passed on."""
    caught: list[str] = []
    try:
        with caught_stderr(caught):
            result = build(str(path), *args, **kwargs)
    except (ValueError, RuntimeError) as exc:
        reasons = urdfdom_reasons("".join(caught))
        raise RobotModelError(
            "; ".join(reasons[:REASONS]) if reasons else native_message(exc)
        ) from exc
    if "".join(caught):
        sys.stderr.write("".join(caught))
    return result
