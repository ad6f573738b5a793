"""The small dense QPs of a control step, solved by DAQP directly.

    min ½ xᵀ P x + qᵀ x   subject to   A x = b,   G x <= h,   lo <= x <= hi

The redundancy's projection (:mod:`pathctl.control.redundancy`) and the arm guard
(:mod:`pathctl.control.constraints.arm_guard`) solve problems of 4 to 20 variables, up to a few
times per step. DAQP, a dual active-set solver made for such problems in real-time control, takes
about 5-8 µs on panda's 7-variable projection; through qpsolvers' generic wrapper (its problem
checks and conversions) the same solve took 23-28 µs. :func:`solve_qp` hands DAQP its own form:
the bounds as the first rows of its constraint vector, the equalities marked by its ``sense`` 5.
``start`` warm-starts it from a nearby solution (the last step's).
"""

from __future__ import annotations

import daqp
import numpy as np

from pathctl.paths import FloatArray

#: DAQP's sense of an equality row (its documentation's 5), and of an inequality (0).
EQUALITY, INEQUALITY = 5, 0


def solve_qp(
    P: FloatArray,
    q: FloatArray,
    equality: tuple[FloatArray, FloatArray] | None = None,
    inequality: tuple[FloatArray, FloatArray] | None = None,
    bounds: tuple[FloatArray, FloatArray] | None = None,
    start: FloatArray | None = None,
) -> FloatArray | None:
    """The minimiser of the QP above (``equality`` = (A, b), ``inequality`` = (G, h), ``bounds``
    = (lo, hi), each optional), or None when DAQP finds it infeasible or fails. ``start``: a
    primal point to warm-start from."""
    n = q.size
    lo, hi = bounds if bounds is not None else (np.full(n, -np.inf), np.full(n, np.inf))
    rows, upper, lower, sense = [], [hi], [lo], [np.zeros(n, dtype=np.int32)]
    if equality is not None and len(equality[1]):
        A, b = equality
        rows.append(A)
        upper.append(b)
        lower.append(b)
        sense.append(np.full(len(b), EQUALITY, dtype=np.int32))
    if inequality is not None and len(inequality[1]):
        G, h = inequality
        rows.append(G)
        upper.append(h)
        lower.append(np.full(len(h), -np.inf))
        sense.append(np.full(len(h), INEQUALITY, dtype=np.int32))
    A_all = np.ascontiguousarray(np.vstack(rows)) if rows else np.zeros((0, n))
    x, _, flag, _ = daqp.solve(
        np.ascontiguousarray(P, dtype=float),
        np.ascontiguousarray(q, dtype=float),
        A_all,
        np.ascontiguousarray(np.concatenate(upper), dtype=float),
        np.ascontiguousarray(np.concatenate(lower), dtype=float),
        np.concatenate(sense),
        **({} if start is None else {"primal_start": np.ascontiguousarray(start, dtype=float)}),
    )
    return np.asarray(x, dtype=float) if flag > 0 else None
