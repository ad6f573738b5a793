"""What runs of the same robot and path share within one process: the robot's model, the curve, the
frame (with its table, built on first use), the collision geometry and the reach check's verdict.

A sweep's worker runs one scenario after another; most differ in a gain or a pace, not in the arm
or the path, and rebuilding those (a URDF parse, the collision hulls, a Bishop frame's quadrature,
the inverse kinematics along the path) was most of a short run's cost. :func:`shared` keeps the
last few objects of each kind, keyed by the settings they are built from (canonical JSON) and by
the size and modification time of every file those settings name, so that an edited URDF or point
file is read again. The memo is per thread (a Dask worker with several threads shares nothing
between them: a Pinocchio ``Data`` is not thread-safe) and bounded (:data:`SIZE` per kind).
"""

from __future__ import annotations

import json
import threading
from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")

#: How many objects of each kind a thread keeps (the least recently used goes first).
SIZE = 4

_local = threading.local()


def _files(value: Any) -> list[list[Any]]:
    """(path, size, mtime in ns) of every existing file named among ``value``'s strings."""
    if isinstance(value, dict):
        return [f for v in value.values() for f in _files(v)]
    if isinstance(value, (list, tuple)):
        return [f for v in value for f in _files(v)]
    if isinstance(value, str) and len(value) < 4096 and ("/" in value or "." in value):
        path = Path(value)
        try:
            if path.is_file():
                stat = path.stat()
                return [[value, stat.st_size, stat.st_mtime_ns]]
        except OSError:
            return []
    return []


def key_of(*parts: Any) -> str:
    """The memo key of ``parts`` (settings, numbers, arrays as lists) and the files they name."""
    return json.dumps([parts, _files(parts)], sort_keys=True, default=repr)


def shared(kind: str, key: str, make: Callable[[], T]) -> T:
    """The object of ``kind`` built from ``key``'s settings: made by ``make`` the first time, then
    the same object again in this thread (while it stays among the :data:`SIZE` most recent)."""
    memo: dict[str, OrderedDict[str, Any]] = _local.__dict__.setdefault("memo", {})
    kept = memo.setdefault(kind, OrderedDict())
    if key in kept:
        kept.move_to_end(key)
        return kept[key]
    value = make()
    kept[key] = value
    while len(kept) > SIZE:
        kept.popitem(last=False)
    return value


def clear() -> None:
    """Forget everything this thread keeps."""
    _local.__dict__.pop("memo", None)
