"""The CSV table of a sweep: locked while written, one whole row at a time, repaired on resume.

A sweep appends one row per finished run. :class:`Table` makes that safe:

- an exclusive lock (``flock`` on ``TABLE.lock``, holding the writer's pid) for as long as a sweep
  writes; a second sweep on the same table refuses at once and names the process that holds it;
- each row is encoded first and written with one ``write`` of the whole line, then flushed and
  fsynced, so a crash leaves at most one torn last line;
- on opening, the file is read back: a torn last line (no newline at its end, or the wrong number
  of fields) is dropped — its run is then redone —, header lines repeated inside the table (two
  sweeps of an older pathctl) are dropped, a header cut short is restored; a header of other columns
  is refused with a message (the file is not this kind of table). Repairs rewrite the file
  atomically.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Any

from pathctl.exceptions import PathctlError
from pathctl.files import Busy, FileLock, check_output_file, write_bytes_atomic


class TableBusy(Busy):
    """Another process holds the table's lock."""


def _encode(fields: list[str], row: dict[str, Any]) -> bytes:
    buf = io.StringIO()
    csv.DictWriter(buf, fieldnames=fields, lineterminator="\n").writerow(row)
    return buf.getvalue().encode("utf-8")


class Table:
    """A CSV table with columns ``fields`` at ``path``; use as a context manager to write."""

    def __init__(self, path: str | Path, fields: list[str]) -> None:
        self.path = check_output_file(path)
        self.fields = list(fields)
        self.repairs: list[str] = []
        self._lock = FileLock(
            self.path.with_name(self.path.name + ".lock"),
            f"another sweep (pid {{pid}}) is writing {self.path}; wait for it to finish or give"
            " this one another --out",
            TableBusy,
        )
        self._fd: int | None = None

    # -- reading and repairing -----------------------------------------------------------------

    def read(self) -> list[dict[str, str]]:
        """The whole rows of the table (nothing is changed on disk)."""
        return self._parse()[0]

    def _parse(self) -> tuple[list[dict[str, str]], list[str]]:
        if not self.path.is_file():
            return [], []
        try:
            raw = self.path.read_bytes().decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise PathctlError(f"cannot read the sweep table {self.path}: {exc}") from exc
        if not raw:
            return [], []
        header = ",".join(self.fields)
        lines = raw.split("\n")
        torn_tail = lines[-1] != ""  # the last line has no newline: cut while written
        if not torn_tail:
            lines = lines[:-1]
        notes: list[str] = []
        first = lines[0] if lines else ""
        if first != header:
            if header.startswith(first) or (torn_tail and len(lines) == 1):
                notes.append("restored a header cut short")
                lines = lines[1:]
            else:
                raise PathctlError(
                    f"{self.path} is not a pathctl sweep table: its header is {first[:80]!r}, not"
                    f" {header[:80]!r}...; give another --out, or move that file away"
                )
        else:
            lines = lines[1:]
        rows = []
        for k, line in enumerate(lines):
            last = k == len(lines) - 1
            if line == header:
                notes.append("dropped a repeated header line")
                continue
            if last and torn_tail:
                notes.append("dropped a torn last line (its run is redone)")
                continue
            values = next(csv.reader([line]), [])
            if len(values) != len(self.fields):
                notes.append(f"dropped a malformed line ({len(values)} fields)")
                continue
            rows.append(dict(zip(self.fields, values, strict=True)))
        return rows, notes

    def _rewrite(self, rows: list[dict[str, str]]) -> None:
        body = (",".join(self.fields) + "\n").encode("utf-8")
        body += b"".join(_encode(self.fields, r) for r in rows)
        write_bytes_atomic(self.path, body)

    # -- writing --------------------------------------------------------------------------------

    def __enter__(self) -> Table:
        self._lock.__enter__()
        try:
            rows, notes = self._parse()
            if notes or not self.path.is_file() or self.path.stat().st_size == 0:
                self._rewrite(rows)
            self.repairs = notes
            self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        except BaseException:
            self._lock.__exit__()
            raise
        return self

    def append(self, row: dict[str, Any]) -> None:
        """Write one whole row and make it durable before returning."""
        if self._fd is None:
            raise PathctlError("the table is not open for writing (use it as a context manager)")
        data = _encode(self.fields, row)
        written = os.write(self._fd, data)
        if written != len(data):  # a full disk: the torn line is dropped on the next open
            raise OSError(28, "the row could not be written whole", str(self.path))
        os.fsync(self._fd)

    def __exit__(self, *exc) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        self._lock.__exit__()
