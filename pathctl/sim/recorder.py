"""The record of a run as it is made: :class:`Recorder`, bounded rows of preallocated arrays."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from pathctl.exceptions import InvalidParameterError
from pathctl.paths import FloatArray
from pathctl.sim.results import Results


class Recorder:
    """Per-instant records kept as rows of preallocated arrays (not a list of small dicts), with a
    bound on the rows: when ``max_rows`` are held, every other row is dropped and from then on only
    every other offered record is kept (the recording rate halves, again at each doubling). Memory is
    then bounded by ``max_rows`` rows whatever the run's length; :attr:`decimation` (1, 2, 4...)
    says by how much the recording rate was cut, and the run's metadata records it."""

    def __init__(self, max_rows: int = 200_000, chunk: int = 4096, thinned: int = 1) -> None:
        if max_rows < 2:
            raise InvalidParameterError(f"max_rows must be >= 2, got {max_rows}")
        self.max_rows, self.chunk = int(max_rows), int(chunk)
        self.thinned = int(thinned)  # the offered records were already every thinned-th instant
        self.arrays: dict[str, np.ndarray] = {}
        self.n = 0
        self.decimation = 1
        self._offered = 0

    def __len__(self) -> int:
        return self.n

    def append(self, record: Mapping[str, Any], force: bool = False) -> None:
        """Keep ``record`` (unless decimated away; ``force`` keeps it anyway: the last instant)."""
        self._offered += 1
        if not force and (self._offered - 1) % self.decimation:
            return
        if not self.arrays:
            for key, value in record.items():
                v = np.asarray(value, dtype=float)  # every signal is real: no int columns
                self.arrays[key] = np.empty((min(self.chunk, self.max_rows), *v.shape), v.dtype)
        if self.n == self.max_rows:
            for key in self.arrays:  # halve: keep rows 0, 2, 4, ...
                kept = self.arrays[key][: self.n : 2].copy()
                self.arrays[key][: len(kept)] = kept
            self.n = (self.n + 1) // 2
            self.decimation *= 2
        cap = len(next(iter(self.arrays.values())))
        if self.n == cap:
            grow = min(cap * 2, self.max_rows)
            for key, arr in self.arrays.items():
                bigger = np.empty((grow, *arr.shape[1:]), arr.dtype)
                bigger[: self.n] = arr[: self.n]
                self.arrays[key] = bigger
        for key, value in record.items():
            self.arrays[key][self.n] = value
        self.n += 1

    @property
    def last(self) -> dict[str, Any] | None:
        """The last record appended, or None before the first."""
        if not self.n:
            return None
        return {k: v[self.n - 1] for k, v in self.arrays.items()}

    def stacked(self) -> dict[str, FloatArray]:
        """Every signal as one array over the records (first axis: time)."""
        return {k: v[: self.n].copy() for k, v in self.arrays.items()}

    def results(self, meta: dict[str, Any]) -> Results:
        """The run's :class:`Results`; ``meta`` gains ``recording_decimated`` if it applied."""
        if self.decimation * self.thinned > 1:
            meta = {**meta, "recording_decimated": self.decimation * self.thinned}
        return Results(self.stacked(), meta)


def stack_records(records: list[Mapping[str, Any]]) -> dict[str, FloatArray]:
    """Stack per-instant records (dicts of arrays) into arrays over time."""
    if not records:
        return {}
    return {k: np.array([r[k] for r in records]) for k in records[0]}
