"""Curves: closed forms, derivatives by finite differences, arc length, projection, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from pathctl.exceptions import DomainError, InvalidParameterError, PathctlError, ProjectionError
from pathctl.paths import Circle, Helix, Line
from pathctl.paths.splines import WaypointSpline
from tests.conftest import helix_closed_form


def central_difference(f, s, h):
    """Fourth-order central difference of f at s."""
    return (-f(s + 2 * h) + 8 * f(s + h) - 8 * f(s - h) + f(s - 2 * h)) / (12 * h)


def smooth_waypoints(n: int = 13) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n)
    return np.column_stack([np.cos(t) + 0.3 * t, np.sin(t), 0.2 * t + 0.1 * np.sin(2 * t)])


CURVES = [
    Helix(1.0, 0.1),
    Helix(0.5, -0.3),
    Line([0.1, 0.2, 0.3], [1.0, -2.0, 0.5]),
    Circle([0.0, 1.0, 0.5], 0.7, normal=[0.0, 1.0, 1.0], start=[1.0, 0.0, 0.0]),
    WaypointSpline(smooth_waypoints(), degree=3),
    WaypointSpline(smooth_waypoints(), degree=5),
]


def test_helix_is_eq_57(helix):
    s = np.linspace(-5.0, 30.0, 101)
    c = math.hypot(1.0, 0.1)
    expected = np.column_stack([np.cos(s / c), np.sin(s / c), 0.1 * s / c])
    np.testing.assert_allclose(helix(s), expected, atol=1e-15)
    np.testing.assert_allclose(helix(s, 1), helix_closed_form(s)["T"], atol=1e-15)


@pytest.mark.parametrize("curve", CURVES, ids=repr)
def test_unit_speed_and_derivatives_by_finite_differences(curve):
    lo = curve.s_min if math.isfinite(curve.s_min) else -2.0
    hi = curve.s_max if math.isfinite(curve.s_max) else 4.0
    h = 1e-3
    s = np.linspace(lo + 3 * h, hi - 3 * h, 57)
    # Avoid the spline's knots, where r''' jumps.
    s = s[np.all(np.abs(s[:, None] - curve.breakpoints[None, :]) > 3 * h, axis=1)]
    jet = curve.jet(s, 4)
    assert np.max(np.abs(np.linalg.norm(jet[1], axis=-1) - 1.0)) < 1e-12
    for k in range(3 if curve.smoothness < 4 else 4):
        fd = central_difference(lambda x, k=k: curve(x, k), s, h)
        scale = 1.0 + np.abs(jet[k + 1]).max()
        assert np.max(np.abs(fd - jet[k + 1])) < 1e-7 * scale, f"order {k + 1}"


@pytest.mark.parametrize("degree", [3, 5])
def test_spline_arc_length_against_adaptive_quadrature(degree):
    curve = WaypointSpline(smooth_waypoints(), degree=degree)
    g1 = curve._g.derivative(1)
    knots = np.unique(curve._g.t)
    for s in np.linspace(0.0, curve.length, 7)[1:]:
        u = float(curve.u_of_s(s))
        pieces = [k for k in knots if 0.0 < k < u] + [u]
        total, lo = 0.0, 0.0
        for hi in pieces:
            total += quad(
                lambda x: np.linalg.norm(g1(x)), lo, hi, epsabs=1e-13, epsrel=1e-13, limit=200
            )[0]
            lo = hi
        assert abs(total - s) < 1e-11
    np.testing.assert_allclose(curve(0.0), curve.waypoints[0], atol=1e-12)
    np.testing.assert_allclose(curve(curve.length), curve.waypoints[-1], atol=1e-12)


def test_spline_passes_through_every_waypoint():
    pts = smooth_waypoints()
    curve = WaypointSpline(pts, degree=3)
    for p in pts:
        s = curve.project(p)
        assert np.linalg.norm(curve(s) - p) < 1e-9


def test_smoothness_classes():
    assert WaypointSpline(smooth_waypoints(), 3).smoothness == 2
    assert WaypointSpline(smooth_waypoints(), 5).smoothness == 4
    assert Helix().smoothness == math.inf


def test_cubic_spline_third_derivative_jumps_at_knots():
    curve = WaypointSpline(smooth_waypoints(), 3)
    k = curve.breakpoints[2]
    jump = np.linalg.norm(curve(k + 1e-9, 3) - curve(k - 1e-9, 3))
    assert jump > 1e-3
    assert np.linalg.norm(curve(k + 1e-9, 2) - curve(k - 1e-9, 2)) < 1e-6


@given(
    st.lists(st.tuples(*[st.floats(-3, 3, allow_nan=False)] * 3), min_size=6, max_size=12),
    st.sampled_from([3, 5]),
)
@settings(max_examples=25, deadline=None)
def test_random_splines_are_unit_speed_and_project(points, degree):
    pts = np.asarray(points)
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if np.any(steps < 0.05):
        return  # nearly repeated waypoints: covered by the bad-input tests
    try:
        curve = WaypointSpline(pts, degree)
    except InvalidParameterError:
        return  # a cusp: refused with a clear error, which is the contract
    s = np.linspace(0.0, curve.length, 301)
    speed = np.linalg.norm(curve(s, 1), axis=-1)
    assert np.max(np.abs(speed - 1.0)) < 1e-9
    # Project a point near the curve back onto it.
    i = 150
    r, t, dt = curve.jet(s[i], 2)
    off = np.cross(t, [0.3, -0.2, 0.9])
    if np.linalg.norm(off) < 1e-3:
        return
    p = r + 1e-3 * off / np.linalg.norm(off)
    s_star = curve.project(p, s_guess=s[i])
    assert abs(curve.orthogonality(p, s_star)) < 1e-12
    assert abs(s_star - s[i]) < 1e-2


def test_global_projection_on_helix(helix):
    rng = np.random.default_rng(1)
    for _ in range(20):
        s_true = rng.uniform(1.0, 29.0)
        r, t, dt = helix.jet(s_true, 2)
        n = dt / np.linalg.norm(dt)
        p = r + rng.uniform(-0.5, 0.5) * n + rng.uniform(-0.05, 0.05) * np.cross(t, n)
        s = helix.project(p, window=(0.0, 30.0))
        assert abs(helix.orthogonality(p, s)) < 1e-12
        # The global answer is no farther than the constructed foot point.
        assert np.linalg.norm(p - helix(s)) <= np.linalg.norm(p - r) + 1e-12
        brute = np.linspace(0.0, 30.0, 300001)
        d = np.linalg.norm(p - helix(brute), axis=-1)
        assert abs(s - brute[np.argmin(d)]) < 1e-3


def test_projection_on_line_and_circle_closed_form():
    line = Line([0.0, 0.0, 0.0], [1.0, 1.0, 0.0], s_min=-10, s_max=10)
    p = np.array([3.0, 1.0, 2.0])
    assert abs(line.project(p) - 4.0 / math.sqrt(2.0)) < 1e-12
    circle = Circle([0, 0, 0], 2.0, s_min=0.0, s_max=2 * math.pi * 2.0 - 1e-9)
    p = np.array([1.0, 1.0, 0.3])
    assert abs(circle.project(p) - 2.0 * math.pi / 4) < 1e-12


def test_projection_errors(helix):
    with pytest.raises(ProjectionError, match="window"):
        helix.project([1.0, 0.0, 0.0])
    seg = Line.through([0, 0, 0], [1, 0, 0])
    with pytest.raises(ProjectionError, match="end"):
        seg.project([2.0, 0.5, 0.0])


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Helix(0.0, 0.1), r"a = 0.0 is out of range: give a number > 0 \(radius, m\)"),
        (lambda: Helix(-1.0, 0.1), r"a = -1.0 is out of range.*radius"),
        (lambda: Helix(float("nan"), 0.1), r"a = nan is not finite.*radius"),
        (lambda: WaypointSpline(np.zeros((3, 3)), 3), "at least 4"),
        (lambda: WaypointSpline(np.zeros((6, 2)), 3), r"shape \(n, 3\)"),
        (
            lambda: WaypointSpline([[0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 1, 0], [3, 0, 1]], 3),
            "coincide",
        ),
        (
            lambda: WaypointSpline(smooth_waypoints(), 4),
            "degree = 4 is not one of the choices: give one of 3, 5",
        ),
        (lambda: WaypointSpline([[0, 0, 0], [1, 0, 0], [np.nan, 0, 0], [2, 1, 0]], 3), "finite"),
        (lambda: Line([0, 0, 0], [0, 0, 0]), "non-zero"),
        (lambda: Circle(radius=-1.0), "radius"),
    ],
)
def test_bad_curve_input(make, match):
    with pytest.raises(PathctlError, match=match):
        make()


def test_bad_evaluation(helix):
    seg = Line.through([0, 0, 0], [1, 0, 0])
    with pytest.raises(DomainError, match=r"outside the domain \[0, 1\]"):
        seg(1.5)
    with pytest.raises(DomainError, match="finite"):
        helix(float("nan"))
    with pytest.raises(DomainError, match="finite"):
        helix(np.array([0.0, np.inf]))
    with pytest.raises(InvalidParameterError, match="order"):
        helix.jet(0.0, 5)


def test_project_many_agrees_with_the_scalar_projection(helix):
    rng = np.random.default_rng(4)
    pts = np.column_stack(
        [rng.uniform(-1.5, 1.5, 300), rng.uniform(-1.5, 1.5, 300), rng.uniform(0.0, 0.6, 300)]
    )
    s = helix.project_many(pts, (0.0, 6.0))
    for p, si in zip(pts[:40], s[:40], strict=True):
        if np.isnan(si):
            with pytest.raises(ProjectionError):
                helix.project(p, window=(0.0, 6.0))
            continue
        assert abs(helix.orthogonality(p, si)) < 1e-9
        # The nearest orthogonal projection in the window.
        assert (
            np.linalg.norm(p - helix(si))
            <= np.linalg.norm(p - helix(helix.project(p, window=(0.0, 6.0)))) + 1e-9
        )
    assert np.mean(np.isfinite(s)) > 0.8
