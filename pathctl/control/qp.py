"""The small dense QPs of a control step, solved by DAQP directly.

    min ½ xᵀ P x + qᵀ x   subject to   A x = b,   G x <= h,   lo <= x <= hi

The redundancy's projection (:mod:`pathctl.control.redundancy`) and the arm guard
(:mod:`pathctl.control.constraints.arm_guard`) solve problems of 4 to 20 variables, up to a few
times per step. DAQP, a dual active-set solver made for such problems in real-time control, takes
about 5-8 µs on panda's 7-variable projection; through qpsolvers' generic wrapper (its problem
checks and conversions) the same solve took 23-28 µs. :func:`solve_qp` hands DAQP its own form:
the bounds as the first rows of its constraint vector, the equalities marked by its ``sense`` 5.
:class:`Workspace` keeps one DAQP model across a loop's solves, warm-started from the last.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import daqp
import numpy as np

from pathctl.paths import FloatArray

#: DAQP's sense of an equality row (its documentation's 5; an inequality's is 0).
EQUALITY = 5


Problem = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, np.ndarray]


class QP(NamedTuple):
    """The QP above: ``equality`` = (A, b), ``inequality`` = (G, h), ``bounds`` = (lo, hi),
    ``ranges`` = (R, l, u), two-sided rows l <= R x <= u (one DAQP row each, not the two of
    G = [R; −R]); each optional."""

    P: FloatArray
    q: FloatArray
    equality: tuple[FloatArray, FloatArray] | None = None
    inequality: tuple[FloatArray, FloatArray] | None = None
    bounds: tuple[FloatArray, FloatArray] | None = None
    ranges: tuple[FloatArray, FloatArray, FloatArray] | None = None

    def daqp_form(self) -> Problem:
        """(H, f, A, upper, lower, sense) in DAQP's own form: the n bounds first in
        ``upper``/``lower``, then the equalities (sense 5), the one-sided rows and the ranges."""
        n = self.q.size
        lo, hi = (
            self.bounds if self.bounds is not None else (np.full(n, -np.inf), np.full(n, np.inf))
        )
        rows, upper, lower = [], [hi], [lo]
        m_eq = m_in = 0
        if self.equality is not None and len(self.equality[1]):
            A, b = self.equality
            rows.append(A)
            upper.append(b)
            lower.append(b)
            m_eq = len(b)
        if self.inequality is not None and len(self.inequality[1]):
            G, h = self.inequality
            rows.append(G)
            upper.append(h)
            lower.append(np.full(len(h), -np.inf))
            m_in += len(h)
        if self.ranges is not None and len(self.ranges[1]):
            R, low, high = self.ranges
            rows.append(R)
            lower.append(low)
            upper.append(high)
            m_in += len(low)
        A_all = np.vstack(rows) if len(rows) > 1 else _own(rows[0]) if rows else np.zeros((0, n))
        return (
            _own(self.P),
            _own(self.q),
            A_all,
            np.concatenate(upper),
            np.concatenate(lower),
            _sense(n, m_eq, m_in),
        )


def solve_qp(problem: QP) -> FloatArray | None:
    """The minimiser of ``problem``, or None when DAQP finds it infeasible or fails; solved cold
    (a :class:`Workspace` warm-starts a loop's QPs)."""
    x, _, flag, _ = daqp.solve(*problem.daqp_form())
    return np.asarray(x, dtype=float) if flag > 0 else None


class Workspace:
    """One DAQP model kept from solve to solve (``daqp.Model``: its memory allocated once per
    problem shape) and warm-started from the last solve's active set: a loop's QP changes little
    from one step (or one time scale) to the next. :meth:`solve` takes a :class:`QP` and gives
    :func:`solve_qp`'s answer; a new shape sets the model up afresh."""

    def __init__(self) -> None:
        self._model = daqp.Model()
        self._shape: tuple[int, int, int] | None = None
        self.solves = 0  #: problems solved
        self.iterations = 0  #: DAQP's active-set iterations over them

    def solve(self, problem: QP) -> FloatArray | None:
        """:func:`solve_qp`'s minimiser, or None; warm-started where the shape is the last's."""
        H, f, A, upper, lower, sense = problem.daqp_form()
        shape = (f.size, A.shape[0], int(np.count_nonzero(sense)))
        model = self._model
        if shape == self._shape:
            flag = model.update(H=H, f=f, A=A, bupper=upper, blower=lower)
        else:
            flag = model.setup(H, f, A, upper, lower, sense)[0]
            self._shape = shape if flag >= 0 else None
        if flag < 0:
            self._shape = None
            return None
        x, _, flag, info = model.solve()
        self.solves += 1
        self.iterations += int(info["iterations"])
        if flag <= 0:
            self._shape = None  # an infeasible problem's active set is no start for the next
            return None
        return np.array(x, dtype=float)


def _own(a: FloatArray) -> FloatArray:
    """``a`` as DAQP takes it: contiguous, float, writeable (a read-only array is copied)."""
    if a.flags.writeable and a.flags.c_contiguous and a.dtype == np.float64:
        return a
    return np.array(a, dtype=float, order="C")


@lru_cache(maxsize=64)
def _sense(n: int, m_eq: int, m_in: int) -> np.ndarray:
    """DAQP's row types in :func:`solve_qp`'s order: the n bounds, the equalities, the
    inequalities (cached: a step meets a few shapes only; not to be written to)."""
    sense = np.zeros(n + m_eq + m_in, dtype=np.int32)
    sense[n : n + m_eq] = EQUALITY
    return sense
