"""Paths made of exact pieces, lines and (helical) circular arcs, joined end to end by arc length.

:class:`Segments` is what an imported tool path becomes (:mod:`pathctl.paths.gcode`). Each piece
keeps its exact geometry, so the path's length is the sum of the pieces' closed-form lengths, and its
derivatives are exact inside each piece:

- a line from a with unit direction t: r = a + u t;
- a helical arc about the axis n through c, radius ρ, from the angle θ0 by a signed sweep Δθ
  (positive counter-clockwise about n) while rising by h along n: with L = sqrt((ρ Δθ)² + h²),
  θ(u) = θ0 + Δθ u / L and r = c + ρ (cos θ e1 + sin θ e2) + (h u / L) n. Its curvature is
  ρ Δθ² / L² and its torsion h Δθ / L² (a plain arc: h = 0, κ = 1/ρ).

Each join has a geometric continuity (:meth:`Segments.continuity`): G0 (the tangent turns: a
corner), G1 (the tangent is continuous, the curvature jumps: a line meeting an arc) or G2 (the
curvature vector is continuous too). A path with a corner is C0 and no frame accepts it; the
importer blends or refuses its corners.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pathctl.config import NONNEGATIVE, POSITIVE, Config, Vector, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.paths.base import Curve, FloatArray

#: Two tangents closer than this (rad) make a G1 join; a curvature jump under this (1/m) a G2 one.
TANGENT_TOL = 1e-6
CURVATURE_TOL = 1e-9


@dataclass(frozen=True)
class Piece:
    """One exact piece: a line (``sweep`` 0, ``direction`` set) or a helical arc."""

    start: FloatArray  #: r at the piece's start, m
    length: float  #: m
    direction: Any = None  #: a line's unit direction
    centre: Any = None  #: an arc's centre, on its axis at the start's height, m
    axis: Any = None  #: the arc's unit axis n
    e1: Any = None  #: in-plane unit vector at angle 0 (e2 = n × e1)
    radius: float = 0.0  #: m
    theta0: float = 0.0  #: rad
    sweep: float = 0.0  #: signed, rad (positive: counter-clockwise about n)
    rise: float = 0.0  #: along n over the piece, m
    feed: float | None = None  #: the program's feed on this piece, m/s
    line: int = 0  #: where it came from (a program's line number)
    rapid: bool = False  #: a rapid move (G0) followed as a line
    _e2: Any = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.axis is not None and self.e1 is not None:  # e2 = n × e1, once
            object.__setattr__(self, "_e2", cross_vectors(self.axis, self.e1))

    @staticmethod
    def line_from(a: FloatArray, b: FloatArray, feed: float | None = None, line: int = 0) -> Piece:
        """The line from a to b."""
        d = b - a
        length = float(np.linalg.norm(d))
        return Piece(a, length, direction=d / length, feed=feed, line=line)

    @property
    def is_arc(self) -> bool:
        """Whether the piece is a (helical) arc."""
        return self.direction is None

    def jet(self, u: FloatArray, order: int) -> FloatArray:
        """(order + 1, len(u), 3): r and its first ``order`` derivatives by arc length at u (m
        from the piece's start)."""
        out = np.zeros((order + 1, u.size, 3))
        if not self.is_arc:
            out[0] = self.start + u[:, None] * self.direction
            if order >= 1:
                out[1] = self.direction
            return out
        n, e1, e2 = self.axis, self.e1, self._e2
        rate = self.sweep / self.length  # dθ/ds
        theta = self.theta0 + rate * u
        c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
        basis = [(c, s), (-s, c), (-c, -s), (s, -c)]
        for k in range(order + 1):
            bc, bs = basis[k % 4]
            out[k] = self.radius * rate**k * (bc * e1 + bs * e2)
        out[0] += self.centre + (self.rise / self.length) * u[:, None] * n
        if order >= 1:
            out[1] += (self.rise / self.length) * n
        return out

    def end(self) -> FloatArray:
        """r at the piece's end."""
        return self.jet(np.array([self.length]), 0)[0, 0]

    def trimmed(self, head: float, tail: float) -> Piece:
        """The piece without its first ``head`` and last ``tail`` metres."""
        keep = self.length - head - tail
        start = self.jet(np.array([head]), 0)[0, 0]
        if not self.is_arc:
            return replace(self, start=start, length=keep)
        f_head, f_keep = head / self.length, keep / self.length
        return replace(
            self,
            start=start,
            length=keep,
            centre=self.centre + self.rise * f_head * self.axis,
            theta0=self.theta0 + self.sweep * f_head,
            sweep=self.sweep * f_keep,
            rise=self.rise * f_keep,
        )

    def placed(self, R: FloatArray, origin: FloatArray, scale: float) -> Piece:
        """The piece scaled by ``scale`` about the origin, turned by R and moved to ``origin``:
        a line stays a line and an arc an arc (radius, rise and length times ``scale``)."""

        def point(x: Any) -> Any:
            return None if x is None else R @ (scale * x) + origin

        def axis(x: Any) -> Any:
            return None if x is None else R @ x

        return replace(
            self,
            start=point(self.start),
            length=scale * self.length,
            direction=axis(self.direction),
            centre=point(self.centre),
            axis=axis(self.axis),
            e1=axis(self.e1),
            radius=scale * self.radius,
            rise=scale * self.rise,
        )


class SplinePiece:
    """A piece that is a quintic spline by arc length through ``points`` (k, 3), m: a Bézier or an
    elliptical arc of a drawing. It has what :class:`Segments` reads of a piece.

    ``ends`` ((T0, K0), (T1, K1)): the unit tangent and the curvature vector (1/m) the curve has at
    its two ends, which the spline then takes as its first and second derivatives there (its
    parameter is the chord length, nearly the arc length), so that curves which meet tangentially
    meet so here (G1 exactly, G2 to the sampling's accuracy); without, its ends are not-a-knot."""

    is_arc = False
    direction = None
    feed = None
    ends: Any = None

    def __init__(self, points: np.ndarray, line: int, ends: Any = None) -> None:
        self.points = points
        self.line = line
        self.ends = ends
        if ends is None:
            from pathctl.paths.splines import WaypointSpline

            self.curve: Curve = WaypointSpline(points, 5)
        else:
            from scipy.interpolate import make_interp_spline

            from pathctl.paths.splines import ArcLengthSpline

            u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
            (t0, k0), (t1, k1) = ends
            bc = ([(1, t0), (2, k0)], [(1, t1), (2, k1)])
            self.curve = ArcLengthSpline(make_interp_spline(u, points, k=5, bc_type=bc), "curve")
        self.length = self.curve.s_max
        self.start = points[0]

    def jet(self, u: np.ndarray, order: int) -> np.ndarray:
        """r and its derivatives by arc length at u (m from the piece's start)."""
        return self.curve.jet(np.clip(u, 0.0, self.length), order)

    def trimmed(self, head: float, tail: float) -> SplinePiece:
        """The piece without its first ``head`` and last ``tail`` metres (the spline through as
        many of its own points over what is kept, with its tangents and curvatures at the new
        ends)."""
        s = np.linspace(head, self.length - tail, max(len(self.points), 16))
        jets = self.curve.jet(np.array([s[0], s[-1]]), 2)
        ends = ((jets[1, 0], jets[2, 0]), (jets[1, 1], jets[2, 1]))
        return SplinePiece(self.curve(s), self.line, ends)

    def end(self) -> np.ndarray:
        """r at the piece's end."""
        return self.points[-1]

    def placed(self, R: np.ndarray, origin: np.ndarray, scale: float) -> SplinePiece:
        """The piece moved like :meth:`Piece.placed` (its points moved, the spline made again;
        tangents turn with R, curvatures also shrink by ``scale``)."""
        ends = None
        if self.ends is not None:
            ends = tuple((R @ t, R @ k / scale) for t, k in self.ends)
        return SplinePiece(scale * self.points @ R.T + origin, self.line, ends)


class Bridge(SplinePiece):
    """A G2 bridge from the end of piece ``a`` to the start of piece ``b``: the quintic whose
    positions, tangents and curvature vectors at its ends are theirs (the Hermite data, scaled by
    the chord λ), by arc length. As a Bézier: B0 = p0, B1 = p0 + v0/5, B2 = p0 + 2 v0/5 + a0/20,
    B3 = p1 − 2 v1/5 + a1/20, B4 = p1 − v1/5, B5 = p1 with v = λ T and a = λ² r''."""

    def __init__(self, a: Any, b: Any, line: int) -> None:
        end, start = a.jet(np.array([a.length]), 2)[:, 0], b.jet(np.array([0.0]), 2)[:, 0]
        lam = float(np.linalg.norm(start[0] - end[0]))
        p0, v0, a0 = end[0], lam * end[1], lam**2 * end[2]
        p1, v1, a1 = start[0], lam * start[1], lam**2 * start[2]
        control = np.array(
            [p0, p0 + v0 / 5, p0 + 2 * v0 / 5 + a0 / 20, p1 - 2 * v1 / 5 + a1 / 20, p1 - v1 / 5, p1]
        )
        self._make(control, line)

    def _make(self, control: np.ndarray, line: int) -> None:
        from scipy.interpolate import BSpline

        from pathctl.paths.splines import ArcLengthSpline

        knots = np.concatenate([np.zeros(6), np.ones(6)])
        self.points = control
        self.line = line
        self.curve = ArcLengthSpline(BSpline(knots, control, 5), "corner bridge")
        self.length = self.curve.s_max
        self.start = control[0]

    def end(self) -> np.ndarray:
        """r at the bridge's end."""
        return self.points[-1]

    def placed(self, R: np.ndarray, origin: np.ndarray, scale: float) -> SplinePiece:
        """The bridge moved (a Bézier moves with its control points: exactly)."""
        moved = Bridge.__new__(Bridge)
        moved._make(scale * self.points @ R.T + origin, self.line)
        return moved


def bridge(a: Any, b: Any, line: int) -> Bridge:
    """:class:`Bridge` (a G2 corner blend) from the end of ``a`` to the start of ``b``."""
    return Bridge(a, b, line)


def cross_vectors(a: FloatArray, b: FloatArray) -> FloatArray:
    """a × b for two 3-vectors (numpy's cross costs ~10 µs a call)."""
    (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): the URDF convention (rad)."""
    cr, sr, cp, sp, cy, sy = (f(x) for x in (roll, pitch, yaw) for f in (math.cos, math.sin))
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass(frozen=True)
class WorkFrame(Config):
    """Where an imported tool path lands: its coordinates times ``scale``, turned by ``rpy`` and
    moved to ``origin`` (a drawing placed on a table or a tilted board); the settings of every
    import's config (:class:`~pathctl.paths.gcode.GcodeConfig`,
    :class:`~pathctl.paths.svg.SvgConfig`)."""

    origin: tuple[float, ...] = setting(
        (0.0, 0.0, 0.0),
        unit="m",
        doc="the work frame: where the program's or drawing's origin lands",
        check=Vector(3),
    )
    rpy: tuple[float, ...] = setting(
        (0.0, 0.0, 0.0),
        unit="rad",
        doc="the work frame's rotation: roll, pitch, yaw about the world's x, y, z",
        check=Vector(3),
    )
    scale: float = setting(1.0, doc="the coordinates times this", check=POSITIVE)

    @property
    def rotation(self) -> FloatArray:
        """The work frame's rotation matrix."""
        return rpy_matrix(*self.rpy)

    def place(self, path: Segments) -> Segments:
        """``path`` (in the program's or drawing's coordinates, m) in the world."""
        return path.placed(self.rotation, np.array(self.origin, dtype=float), float(self.scale))


@dataclass(frozen=True)
class ImportConfig(WorkFrame):
    """What every tool-path import's config holds (:class:`~pathctl.paths.gcode.GcodeConfig`,
    :class:`~pathctl.paths.svg.SvgConfig`): its work frame, and how a corner between two lines is
    blended."""

    corner_radius: float = setting(
        0.0,
        unit="m",
        doc="blend each corner between two lines by an arc of this radius (0: no blend; the"
        " corner is refused, or kept where the import can stop at it)",
        check=NONNEGATIVE,
    )


class Segments(Curve):
    """The pieces end to end, s from 0 at the first's start (see the module's docstring)."""

    def __init__(self, pieces: list[Piece]) -> None:
        if not pieces:
            raise InvalidParameterError("a path of segments needs at least one piece")
        self.pieces = list(pieces)
        self._params: dict[str, np.ndarray] | None = None  # the pieces as arrays, on first use
        lengths = np.array([p.length for p in self.pieces])
        self._starts = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
        self.s_min, self.s_max = 0.0, float(lengths.sum())
        self._length = self.s_max
        joins = self.continuity()
        self.smoothness = float(min([2] + [j[1] for j in joins]))
        seam = self._seam()
        if seam is not None and seam[1] >= 1:  # it ends where it starts, tangent: a closed path
            self.period = self._length
            self.s_min, self.s_max = -math.inf, math.inf
            self.smoothness = float(min(self.smoothness, seam[1]))

    def _seam(self) -> tuple[float, int, float, float] | None:
        """The join of the last piece's end to the first's start when they meet (None if not)."""
        last, first = self.pieces[-1], self.pieces[0]
        a = last.jet(np.array([last.length]), 2)[:, 0]
        b = first.jet(np.array([0.0]), 2)[:, 0]
        if np.linalg.norm(a[0] - b[0]) > 1e-9:
            return None
        turn = math.atan2(float(np.linalg.norm(cross_vectors(a[1], b[1]))), float(a[1] @ b[1]))
        jump = float(np.linalg.norm(a[2] - b[2]))
        level = 0 if turn > TANGENT_TOL else (1 if jump > CURVATURE_TOL else 2)
        return 0.0, level, turn, jump

    @property
    def piece_smoothness(self) -> float:
        """Lines and helical arcs are C∞."""
        return math.inf

    @property
    def breakpoints(self) -> FloatArray:
        """Arc lengths (m) of the joins (a closed path's: on its first lap, the seam at 0
        included)."""
        inner = self._starts[1:].copy()
        return inner if self.period is None else np.concatenate([[0.0], inner])

    def feeds(self) -> list[tuple[float, float, float | None, bool, int, bool]]:
        """Per piece: its start and end s (m), the program's feed (m/s, or None), whether it is
        a rapid, its line, and whether it is the program's own move (not a corner's bridge or a
        sampled curve): what a pace that follows the program's feeds reads."""
        return [
            (float(a), float(a + p.length), p.feed, bool(getattr(p, "rapid", False)), p.line,
             isinstance(p, Piece))
            for a, p in zip(self._starts, self.pieces, strict=True)
        ]  # fmt: skip

    def _jet(self, s: FloatArray, order: int) -> FloatArray:
        if self.period is not None:  # a closed path: s read on the first lap
            s = np.mod(s, self.period)
        idx = np.clip(np.searchsorted(self._starts, s, side="right") - 1, 0, len(self.pieces) - 1)
        return self.local_jet(idx, s - self._starts[idx], order)

    def local_jet(self, idx: np.ndarray, u: FloatArray, order: int) -> FloatArray:
        """(order + 1, len(u), 3): r and its derivatives at u (m from the start) on the pieces
        ``idx``, the lines and arcs of all of them in one vectorized pass (a program of 50,000
        moves: one numpy call a term, not one a piece), other pieces one group each."""
        t = self._table()
        out = np.zeros((order + 1, u.size, 3))
        line, arc = t["line"][idx], t["arc"][idx]
        i, v = idx[line], u[line]
        out[0, line] = t["start"][i] + v[:, None] * t["direction"][i]
        if order >= 1:
            out[1, line] = t["direction"][i]
        i, v = idx[arc], u[arc]
        rate, climb = t["rate"][i], t["climb"][i]
        theta = t["theta0"][i] + rate * v
        c, sn = np.cos(theta)[:, None], np.sin(theta)[:, None]
        e1, e2 = t["e1"][i], t["e2"][i]
        basis = [(c, sn), (-sn, c), (-c, -sn), (sn, -c)]
        for k in range(order + 1):
            bc, bs = basis[k % 4]
            out[k, arc] = (t["radius"][i] * rate**k)[:, None] * (bc * e1 + bs * e2)
        out[0, arc] += t["centre"][i] + (climb * v)[:, None] * t["axis"][i]
        if order >= 1:
            out[1, arc] += climb[:, None] * t["axis"][i]
        other = np.nonzero(~(line | arc))[0]
        if other.size:
            order_ = other[np.argsort(idx[other], kind="stable")]
            pieces, first = np.unique(idx[order_], return_index=True)
            for k, sel in zip(pieces, np.split(order_, first[1:]), strict=True):
                out[:, sel] = self.pieces[k].jet(u[sel], order)
        return out

    def _table(self) -> dict[str, np.ndarray]:
        """The lines' and arcs' parameters as arrays over the pieces (zeros elsewhere), once."""
        if self._params is None:
            n = len(self.pieces)
            exact = [isinstance(p, Piece) for p in self.pieces]
            line = np.array([e and not p.is_arc for e, p in zip(exact, self.pieces, strict=True)])
            arc = np.array([e and p.is_arc for e, p in zip(exact, self.pieces, strict=True)])
            t: dict[str, np.ndarray] = {"line": line, "arc": arc}
            for key in ("start", "direction", "centre", "axis", "e1", "e2"):
                t[key] = np.zeros((n, 3))
            for key in ("radius", "theta0", "rate", "climb"):
                t[key] = np.zeros(n)
            for k, p in enumerate(self.pieces):
                if line[k]:
                    t["start"][k], t["direction"][k] = p.start, p.direction
                elif arc[k]:
                    t["centre"][k], t["axis"][k], t["e1"][k], t["e2"][k] = (
                        p.centre, p.axis, p.e1, p._e2,
                    )  # fmt: skip
                    t["radius"][k], t["theta0"][k] = p.radius, p.theta0
                    t["rate"][k], t["climb"][k] = p.sweep / p.length, p.rise / p.length
            self._params = t
        return self._params

    def placed(self, R: FloatArray, origin: FloatArray, scale: float = 1.0) -> Segments:
        """The path scaled by ``scale`` about the origin, turned by R and moved to ``origin`` (a
        work frame: a drawing placed on a table or a tilted board)."""
        return Segments([p.placed(R, origin, scale) for p in self.pieces])

    def join_smoothness(self) -> FloatArray:
        """The class at each join: its geometric continuity (the pieces are C∞, by arc length)."""
        return np.array([float(level) for _, level, _, _ in self.continuity()])

    def continuity(self) -> list[tuple[float, int, float, float]]:
        """Per join: (s in m, geometric continuity 0, 1 or 2, the tangent's turn in rad, the
        curvature vector's jump in 1/m)."""
        seam = self._seam() if self.period is not None else None
        out = [] if seam is None else [seam]
        n = len(self.pieces)
        if n == 1:
            return out
        lengths = np.array([p.length for p in self.pieces])
        a = self.local_jet(np.arange(n - 1), lengths[:-1], 2)  # each piece's end
        b = self.local_jet(np.arange(1, n), np.zeros(n - 1), 2)  # the next one's start
        cross = np.cross(a[1], b[1])
        turns = np.arctan2(np.linalg.norm(cross, axis=1), np.sum(a[1] * b[1], axis=1))
        jumps = np.linalg.norm(a[2] - b[2], axis=1)
        for k in range(1, n):
            turn, jump = float(turns[k - 1]), float(jumps[k - 1])
            level = 0 if turn > TANGENT_TOL else (1 if jump > CURVATURE_TOL else 2)
            out.append((float(self._starts[k]), level, turn, jump))
        return out

    def __repr__(self) -> str:
        arcs = sum(p.is_arc for p in self.pieces)
        lines = sum(p.direction is not None for p in self.pieces)
        other = len(self.pieces) - arcs - lines
        curves = f", {other} curves" if other else ""
        return (
            f"Segments({lines} lines, {arcs} arcs{curves}, {self.s_max:.6g} m,"
            f" G{int(self.smoothness)})"
        )
