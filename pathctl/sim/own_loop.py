"""Your own control loop, recorded as a run is: :class:`LoopRecorder`.

A loop that steps a :class:`~pathctl.control.PathFollower` itself (a simulator of its own, a
real arm's driver) hands each step's measured state and command to :meth:`LoopRecorder.add`;
:meth:`LoopRecorder.save` then writes the same results file a simulated run writes (every signal
of :data:`~pathctl.sim.results.SIGNALS`, the same metadata), which ``pathctl plot``, ``view``,
``export`` and :class:`~pathctl.sim.results.Results` read. Its rows are bounded as a run's are
(:class:`~pathctl.sim.recorder.Recorder`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pathctl.control import Command, PathFollower
from pathctl.exceptions import InvalidParameterError
from pathctl.sim.base import record, run_info
from pathctl.sim.recorder import Recorder
from pathctl.sim.results import Results

#: How a run may end, as a results file says it.
STATUSES = ("completed", "stopped", "interrupted", "diverged")


class LoopRecorder:
    """The record of one's own loop over ``follower`` (see the module's docstring). ``meta``: what
    the results' metadata should also hold; a scenario's (``Scenario.recorder``) holds the
    scenario itself, so that ``pathctl view`` finds the robot and the path without ``--robot``.
    ``every``: keep one step in this many (1: all)."""

    def __init__(
        self,
        follower: PathFollower,
        meta: dict[str, Any] | None = None,
        every: int = 1,
        max_rows: int = 200_000,
    ) -> None:
        if not (isinstance(every, int) and every >= 1):
            raise InvalidParameterError(f"every must be a whole number >= 1, got {every!r}")
        self.follower, self.meta, self.every = follower, dict(meta or {}), every
        self._rows = Recorder(max_rows=max_rows, thinned=every)
        self._steps = 0
        self._t = -math.inf

    def __len__(self) -> int:
        return len(self._rows)

    def add(self, q: ArrayLike, v: ArrayLike, cmd: Command, u: ArrayLike | None = None) -> None:
        """One step: the state ``(q, v)`` the follower was stepped with, the command it gave, and
        the effort applied (``u``, N·m or N; default the command's). Steps must come in time
        order."""
        if cmd.t <= self._t:
            raise InvalidParameterError(
                f"a step at t = {cmd.t:.6g} s after one at {self._t:.6g} s: add the steps in"
                " time order"
            )
        self._t = cmd.t
        self._steps += 1
        if (self._steps - 1) % self.every:
            return
        q = np.asarray(q, dtype=float).copy()
        v = np.asarray(v, dtype=float).copy()
        row = record(self.follower, q, v, cmd)
        row["u"] = (cmd.u if u is None else np.asarray(u, dtype=float)).copy()
        row["guard"] = cmd.guard
        self._rows.append(row)

    def results(self, status: str = "completed", reason: str = "") -> Results:
        """What was recorded, as :class:`~pathctl.sim.results.Results` (``status``: how the loop
        ended, one of :data:`STATUSES`; ``reason``: why, when it stopped early)."""
        if status not in STATUSES:
            raise InvalidParameterError(
                f"status must be one of {', '.join(STATUSES)}, got {status!r}"
            )
        if not len(self._rows):
            raise InvalidParameterError("nothing was recorded: add the loop's steps first")
        info = run_info(
            self.follower, self.meta, status=status, reason=reason, method="your own loop"
        )
        results = self._rows.results(info)
        results.check("the loop's record")
        return results

    def save(self, path: str | Path, status: str = "completed", reason: str = "") -> Path:
        """:meth:`results` written to ``path`` (an ``.npz``, atomically)."""
        return self.results(status, reason).save(path)
