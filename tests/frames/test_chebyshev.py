"""The Chebyshev tables behind Frame.at (pathctl.frames.chebyshev) against the exact frame, on every
kind of path: helix, splines by arc length, B-splines, line-arc paths (breakpoints), unbounded
curves; the pieces it must leave exact; its memory bound."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pathctl.exceptions import ZeroCurvatureError
from pathctl.frames import Bishop, FrameSample, SerretFrenet, make_frame
from pathctl.frames import chebyshev as table_module
from pathctl.paths import BlendedPolyline, BSplinePath, Circle, Helix, Shifted, WaypointSpline
from tests.conftest import WAYPOINTS

CORNERS = [[0.3, -0.2, 0.4], [0.3, 0.1, 0.4], [0.45, 0.1, 0.55], [0.55, 0.25, 0.55]]

FRAMES = {
    "sf-helix (unbounded)": lambda: SerretFrenet(Helix(1.0, 0.1)),
    "bishop-helix": lambda: make_frame("bishop-sf-init", Helix(1.0, 0.1), span=(0.0, 12.0)),
    "sf-quintic-spline": lambda: SerretFrenet(WaypointSpline(WAYPOINTS, 5)),
    "bishop-cubic-spline": lambda: Bishop(WaypointSpline(WAYPOINTS, 3)),
    "bishop-bspline-2": lambda: Bishop(BSplinePath(WAYPOINTS, 2)),
    "bishop-from-sf-bspline-5": lambda: make_frame("bishop-from-sf", BSplinePath(WAYPOINTS, 5)),
    "bishop-line-arc": lambda: Bishop(BlendedPolyline(CORNERS, 0.05), [0.0, 0.0, 1.0]),
    "bishop-shifted-line-arc": lambda: Bishop(
        Shifted(BlendedPolyline(CORNERS, 0.02), [0.1, 0.0, -0.2]), [0.0, 0.0, 1.0]
    ),
    "sf-circle": lambda: SerretFrenet(Circle((0, 0, 1), 0.3, (0, 1, 1))),
}


def _span(frame):
    lo, hi = frame.domain
    return (lo if math.isfinite(lo) else -7.3, hi if math.isfinite(hi) else 21.0)


def _assert_close(a: FrameSample, b: FrameSample, where: str) -> None:
    np.testing.assert_allclose(a.r, b.r, atol=1e-13, err_msg=where)
    np.testing.assert_allclose(a.S, b.S, atol=1e-13, err_msg=where)
    c = max(1.0, abs(b.c1), abs(b.c2), abs(b.w))
    for name in ("c1", "c2", "w"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), abs=1e-12 * c), (where, name)
    dc = max(c * c, abs(b.dc1), abs(b.dc2), abs(b.dw))
    for name in ("dc1", "dc2", "dw"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), abs=5e-12 * dc), (where, name)


@pytest.mark.parametrize("name", list(FRAMES))
def test_table_equals_the_exact_frame(name):
    frame = FRAMES[name]()
    lo, hi = _span(frame)
    rng = np.random.default_rng(7)
    for s in np.concatenate([np.linspace(lo, hi, 301), rng.uniform(lo, hi, 200)]):
        s = float(s)
        table, exact = frame.at(s), frame.at_exact(s)
        _assert_close(table, exact, f"{name} at s = {s!r}")
        assert np.abs(table.S.T @ table.S - np.eye(3)).max() < 1e-13  # still orthonormal
        assert table.values() == frame.values_at(s)
    assert frame._table.pieces > 0 and frame._table.exact_pieces == 0


def test_values_round_trip_and_the_exact_route():
    frame = FRAMES["bishop-cubic-spline"]()
    sample = frame.at_exact(1.234)
    again = FrameSample.from_values(1.234, sample.values())
    for a, b in zip(sample, again, strict=True):
        np.testing.assert_array_equal(a, b)
    frame.table_cell = None  # no table: at() is the exact route, bit for bit
    for s in (0.0, 0.5, 2.75, frame.domain[1]):
        for a, b in zip(frame.at(s), frame.at_exact(s), strict=True):
            np.testing.assert_array_equal(a, b)
    assert frame._table is None


def test_breakpoints_are_never_straddled():
    """On each side of a line-arc join the table gives that side's value: κ = 0 on the line,
    1/R on the arc (an interpolant across the join would smear the jump)."""
    path = BlendedPolyline(CORNERS, 0.05)
    frame = Bishop(path, [0.0, 0.0, 1.0])
    for b in path.breakpoints:
        for s in (b - 1e-9, b + 1e-9, b - 1e-4, b + 1e-4):
            _assert_close(frame.at(s), frame.at_exact(s), f"s = {s!r} near the join at {b}")
        k_left = math.hypot(frame.at(b - 1e-6).c1, frame.at(b - 1e-6).c2)
        k_right = math.hypot(frame.at(b + 1e-6).c1, frame.at(b + 1e-6).c2)
        assert {round(k_left, 9), round(k_right, 9)} == {0.0, 20.0}


def test_cells_and_nodes_follow_the_knots_without_slivers():
    """A spline's knots 0.1 m apart under cells and Bishop nodes of 0.25 m: every knot is an edge
    and no other edge lies within 1 mm of one (a 0.25-m grid laid over the knots left pieces of
    6e-10 m beside them, each fitted and integrated); each knot interval is one table cell; a
    stretch longer than the spacing is cut evenly; the cut of a helix is the plain grid."""
    points = Helix(1.0, 0.1).jet(np.linspace(0.0, 3.0, 31), 0)[0]
    curve = WaypointSpline(points, 5)
    frame = make_frame("bishop-sf-init", curve)
    knots = curve.breakpoints
    for s in np.linspace(*frame.domain, 400):
        frame.at(s)
    table = frame._table
    for edges in (np.asarray(table._edges), frame.table_breaks):
        assert np.all(np.isin(knots, edges))
        others = edges[~np.isin(edges, knots)]
        assert np.abs(others[:, None] - knots[None, :]).min() > 1e-3
    edges = np.asarray(table._edges)
    np.testing.assert_array_equal(edges[(edges >= knots[0]) & (edges <= knots[-1])], knots)
    assert table.pieces == len(edges) - 1 == len(knots) + 3  # 0.3 m at either end: two cells
    edges = table_module.cut(0.0, 1.0, [0.1, 0.7], 0.25)
    np.testing.assert_allclose(edges, [0.0, 0.1, 0.3, 0.5, 0.7, 0.85, 1.0], atol=1e-15)
    np.testing.assert_array_equal(table_module.cut(0.0, 6.5, [], 0.25), np.linspace(0, 6.5, 27))


def test_where_serret_frenet_is_undefined_the_table_stays_exact():
    """A spline with an inflection: cells around κ = 0 cannot be tabulated (the exact frame raises
    inside them); those pieces are evaluated exactly, so the same error names the same s."""
    t = np.linspace(-1.0, 1.0, 9)
    curve = WaypointSpline(np.column_stack([t, t**3, 0.0 * t]), 5)
    frame = SerretFrenet(curve)
    lo, hi = frame.domain
    grid = np.linspace(lo, hi, 401)
    for s in grid:
        try:
            exact = frame.at_exact(float(s))
        except ZeroCurvatureError as exc:
            with pytest.raises(ZeroCurvatureError) as caught:
                frame.at(float(s))
            assert caught.value.s == exc.s
            continue
        _assert_close(frame.at(float(s)), exact, f"s = {s}")
    assert frame._table.exact_pieces > 0 and frame._table.pieces > 0


def test_the_table_is_bounded(monkeypatch):
    monkeypatch.setattr(table_module, "MAX_CELLS", 8)
    frame = SerretFrenet(Helix(1.0, 0.1))
    for s in np.arange(0.0, 10.0, 0.1):  # 40 cells of 0.25 m
        frame.at(float(s))
        assert len(frame._table._cells) <= 8
    _assert_close(frame.at(0.05), frame.at_exact(0.05), "after the table started afresh")


class _Hoop:
    """What a user might write: a curve of their own (a circle of radius 0.4 m in the x-z plane,
    by arc length), implementing only Curve._jet."""

    @staticmethod
    def make():
        from pathctl.paths import Curve

        class Hoop(Curve):
            s_min, s_max = 0.0, 2.0

            def _jet(self, s, order):
                R = 0.4
                out = np.zeros((order + 1, s.size, 3))
                for k in range(order + 1):
                    phase = s / R + k * np.pi / 2
                    out[k, :, 0] = R ** (1 - k) * np.cos(phase)
                    out[k, :, 2] = R ** (1 - k) * np.sin(phase)
                return out

        return Hoop()


def test_a_users_own_curve_gets_the_table_too():
    curve = _Hoop.make()
    for frame in (SerretFrenet(curve), Bishop(curve, [0.0, 1.0, 0.0])):
        for s in np.linspace(0.0, 2.0, 83):
            _assert_close(frame.at(float(s)), frame.at_exact(float(s)), f"{frame.name} at {s}")
        f = frame.at(1.0)
        assert math.hypot(f.c1, f.c2) == pytest.approx(2.5, abs=1e-12)  # κ = 1/R
        assert frame._table.exact_pieces == 0
