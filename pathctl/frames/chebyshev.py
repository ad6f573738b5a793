"""A frame tabulated by Chebyshev series: what :meth:`Frame.at` evaluates in the inner loop.

Everything a :class:`~pathctl.frames.FrameSample` holds depends on s alone, so it can be computed
once per stretch of path and reused at every right-hand side. :class:`FrameTable` cuts the frame's
domain into cells of at most ``cell`` metres between the curve's breakpoints, where derivatives
jump, and the frame's own seams, :attr:`Frame.table_breaks` (see :func:`cut`), and, the first time a
cell is visited, interpolates the 18 numbers of the sample (r: 3, S: 9, c1, c2, w, dc1, dc2, dw) at
``POINTS`` Chebyshev points of the first kind from the frame's exact vectorized evaluation. Each
interpolant is checked against the exact frame at the points in between; a piece that misses ``tol``
(relative to each component's size, at least 1) is halved, up to ``MAX_DEPTH`` times, unless halving
no longer helps and the miss is the exact route's own rounding noise (:data:`NOISE_SLACK`); a piece
that still misses, or where the exact frame raises (Serret–Frenet where κ = 0), is evaluated exactly
at every call. One evaluation then costs the same on any path: one Chebyshev basis and an 18-column
product, whether the curve is a helix or a spline re-parametrized by arc length.
"""

from __future__ import annotations

import bisect
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.polynomial import chebyshev
from numpy.typing import ArrayLike

from pathctl.exceptions import PathctlError
from pathctl.paths.base import FloatArray

if TYPE_CHECKING:
    from pathctl.frames.base import Frame

#: Chebyshev points per piece (degree POINTS - 1).
POINTS = 16
#: How many times a piece may be halved to meet the tolerance.
MAX_DEPTH = 10
#: The most cells kept; the table starts afresh past it (a very long run on an unbounded path).
MAX_CELLS = 8192
#: Cells built together (see :meth:`FrameTable._build`): 2 m of a helix, 0.8 m of a spline whose
#: knots are 0.1 m apart.
BLOCK = 8

_NODES = np.cos(np.pi * (np.arange(POINTS) + 0.5) / POINTS)  # in (-1, 1), descending
_CHECK = np.cos(np.pi * np.arange(1, POINTS) / POINTS)  # between the nodes
_FIT = np.linalg.inv(chebyshev.chebvander(_NODES, POINTS - 1))  # values -> coefficients
_CHECK_BASIS = chebyshev.chebvander(_CHECK, POINTS - 1)
_DEGREES = np.arange(POINTS, dtype=float)
_POINTS_ALL = np.concatenate([_NODES, _CHECK])  # where a piece is evaluated exactly


#: The 18 numbers of a frame sample, in the order of :meth:`FrameTable.values`.
COLUMNS = (
    "r0",
    "r1",
    "r2",
    *(f"S{i}{j}" for i in range(3) for j in range(3)),
    "c1",
    "c2",
    "w",
    "dc1",
    "dc2",
    "dw",
)


def cut(lo: float, hi: float, breaks: ArrayLike, spacing: float) -> FloatArray:
    """The edges of [lo, hi] (m): every break inside, and each stretch between two cut in equal
    parts of at most ``spacing`` m (1e-9 of slack, so that a stretch of one spacing and its
    rounding stays whole). No edge comes near a break but the break itself, so a spline's knot
    interval is one part, where a fixed grid laid over the knots would add a sliver beside each."""
    inner = np.asarray(breaks, dtype=float)
    ends = np.concatenate([[lo], np.unique(inner[(inner > lo) & (inner < hi)]), [hi]])
    edges = [ends[:1]]
    for a, b in zip(ends[:-1].tolist(), ends[1:].tolist(), strict=True):
        n = max(1, math.ceil((b - a) / spacing - 1e-9))
        edges.append(np.linspace(a, b, n + 1)[1:])
    return np.concatenate(edges)


def sample_columns(values: tuple[FloatArray, ...]) -> FloatArray:
    """The 18 columns of :data:`COLUMNS` from an array evaluation (r, S, c1, c2, w, dc1, dc2, dw)."""
    r, S, *inv = values
    return np.column_stack([r, S.reshape(len(r), 9), *inv])


class FrameTable:
    """Chebyshev interpolants of ``frame`` on cells of ``cell`` m, built on first use.

    ``at(s)`` gives the frame at one float s inside ``frame.domain`` (checked by the caller).
    """

    def __init__(self, frame: Frame, cell: float = 0.25, tol: float = 2e-14) -> None:
        self.frame = frame
        self.cell = float(cell)
        self.tol = float(tol)
        lo, hi = frame.domain
        self.lo, self.hi = lo, hi
        breaks = np.concatenate([frame.curve.breakpoints, frame.table_breaks]).astype(float)
        self._breaks = np.unique(breaks[(breaks > lo) & (breaks < hi)]).tolist()
        self.bounded = math.isfinite(lo) and math.isfinite(hi)
        if self.bounded:  # cells between fixed edges: every break, the stretches between cut
            self._edges = cut(lo, hi, self._breaks, self.cell).tolist()
        self.origin = lo if math.isfinite(lo) else 0.0
        #: Where the interpolated c1 is at most this, the exact frame is asked instead (Serret–
        #: Frenet: c1 = κ, and the frame is undefined where κ <= its tolerance).
        self.c1_floor = frame.table_c1_floor
        self._cells: dict[int, tuple[list[float], list]] = {}
        #: Pieces built and pieces left to exact evaluation (for tests and benchmarks).
        self.pieces = 0
        self.exact_pieces = 0

    def values(self, s: float) -> list[float]:
        """The 18 numbers of the frame at s (:data:`COLUMNS` order) as Python floats."""
        if self.bounded:
            k = min(bisect.bisect_right(self._edges, s) - 1, len(self._edges) - 2)
        else:
            k = math.floor((s - self.origin) / self.cell)
        cell = self._cells.get(k)
        if cell is None:
            cell = self._build(k)
        lefts, pieces = cell
        piece = pieces[0] if len(pieces) == 1 else pieces[max(bisect.bisect_right(lefts, s) - 1, 0)]
        if piece is None:
            return self.frame._at(s).values()
        a, width, coef = piece
        u = (2.0 * (s - a) - width) / width
        values = (np.cos(_DEGREES * math.acos(min(max(u, -1.0), 1.0))) @ coef).tolist()
        if values[12] <= self.c1_floor:  # where the frame may be undefined: ask it
            return self.frame._at(s).values()
        return values

    # -- construction --------------------------------------------------------------------------

    def _cell_bounds(self, k: int) -> tuple[float, float]:
        if self.bounded:
            return self._edges[k], self._edges[k + 1]
        a = self.origin + k * self.cell
        return max(a, self.lo), min(a + self.cell, self.hi)

    def _build(self, k: int) -> tuple[list[float], list]:
        """Cell k, built with the other cells of its block (:data:`BLOCK` cells, the same block
        whatever was visited before, so that a table's values never depend on its history): the
        exact frame evaluated once at all their points, which on a spline costs about what one
        cell's evaluation did (the arc-length inversion's passes are per call, not per point)."""
        first = BLOCK * (k // BLOCK)
        spans: list[tuple[int, float, float]] = []  # (cell, a, b) of each piece to fit
        for j in range(first, first + BLOCK):
            if self.bounded and j > len(self._edges) - 2:
                break
            a, b = self._cell_bounds(j)
            if not b > a:
                if j != k:
                    continue
                a, b = self._cell_bounds(k - 1)  # s at the upper end, on a cell boundary
            edges = [a] + [x for x in self._breaks if a < x < b] + [b]
            spans.extend((j, x0, x1) for x0, x1 in zip(edges[:-1], edges[1:], strict=True))
        values = self._sample([(a, b) for _, a, b in spans])
        cells: dict[int, tuple[list[float], list]] = {}
        for i, (j, a, b) in enumerate(spans):
            lefts, pieces = cells.setdefault(j, ([], []))
            given = None if values is None else values[i]
            for left, piece in self._fit(a, b, 0, values=given):
                lefts.append(left)
                pieces.append(piece)
        if len(self._cells) + len(cells) > MAX_CELLS:
            self._cells.clear()
        self._cells.update(cells)
        return cells[k]

    def _sample(self, spans: list[tuple[float, float]]) -> list[FloatArray] | None:
        """The exact frame's columns at each span's nodes and check points, in one evaluation
        (None where it raises or is not finite: each piece is then evaluated on its own, and a
        piece without values is left to the exact frame)."""
        a, b = np.array(spans).T
        s = (0.5 * (a + b))[:, None] + (0.5 * (b - a))[:, None] * _POINTS_ALL[None, :]
        try:
            values = sample_columns(self.frame._evaluate(s.reshape(-1)))
        except PathctlError:
            return None
        if not np.all(np.isfinite(values)):
            return None
        return np.split(values, len(spans))

    def _fit(
        self,
        a: float,
        b: float,
        depth: int,
        parent: float = math.inf,
        values: FloatArray | None = None,
    ) -> list[tuple[float, tuple | None]]:
        """[(left end, piece)] covering [a, b]: (a, width, coefficients) or None (exact).

        ``parent`` is the excess (error over tolerance) of the piece this one halves: when halving
        no longer shrinks the excess fourfold, what is left is the exact evaluation's own rounding
        noise, and the piece is kept if that is within :data:`NOISE_SLACK` of the tolerance.
        ``values``: the exact columns at the piece's points, when :meth:`_sample` has them.
        """
        mid = 0.5 * (a + b)
        if b - a < 1e-9 * self.cell:  # a sliver between a cell edge and a breakpoint
            self.exact_pieces += 1
            return [(a, None)]
        if values is None:
            sampled = self._sample([(a, b)])
            values = None if sampled is None else sampled[0]
        if values is not None:
            coef = _FIT @ values[:POINTS]
            err = np.abs(_CHECK_BASIS @ coef - values[POINTS:]).max(axis=0)
            excess = float((err / (self.tol * _scales(values))).max())
            if excess <= 1.0 or (excess > parent / 4.0 and excess <= NOISE_SLACK):
                self.pieces += 1
                return [(a, (a, b - a, np.ascontiguousarray(coef)))]
            if depth < MAX_DEPTH:
                return self._fit(a, mid, depth + 1, excess) + self._fit(mid, b, depth + 1, excess)
        self.exact_pieces += 1
        return [(a, None)]


#: How far over the tolerance a piece may stay when halving no longer helps: the rounding noise of
#: the exact evaluation itself (the torsion goes like 1/κ² where κ is small; the s-derivatives of
#: the invariants come from the third and fourth derivatives of r).
NOISE_SLACK = 50.0

#: The s-derivatives of the invariants are held to this multiple of ``tol``: they come from the
#: curve's third derivative, whose rounding noise alone reaches a few 1e-14 of their size on a spline
#: by arc length (and they enter only q̈_ref).
DERIVATIVE_SLACK = 5.0


def _scales(values: FloatArray) -> FloatArray:
    """The size each column's error is measured against: |r| (at least 1 m) for r, 1 for S, the
    largest of c1, c2, w (at least 1/m) for them, and for their s-derivatives the larger of their
    own size and that squared, times :data:`DERIVATIVE_SLACK`."""
    mag = np.abs(values).max(axis=0)
    r = max(1.0, mag[:3].max())
    c = max(1.0, mag[12:15].max())
    dc = DERIVATIVE_SLACK * max(c * c, mag[15:].max())
    return np.repeat([r, 1.0, c, dc], [3, 9, 3, 3])
