"""Frames: closed forms on the helix, the frame ODEs (eqs. 2, 4), eqs. (6)-(7), lines, inflections."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pathctl.exceptions import (
    DomainError,
    InvalidParameterError,
    SmoothnessError,
    UnknownNameError,
    ZeroCurvatureError,
)
from pathctl.frames import FRAME_VARIANTS, Bishop, SerretFrenet, make_frame
from pathctl.paths import Helix, Line
from pathctl.paths.splines import WaypointSpline
from tests.conftest import WAYPOINTS, helix_closed_form

S = np.linspace(0.0, 30.0, 3001)
SPAN = (0.0, 30.0)


def orthonormality_error(R: np.ndarray) -> float:
    return float(np.abs(np.einsum("...ji,...jk->...ik", R, R) - np.eye(3)).max())


def inflected_curve(degree: int = 5) -> WaypointSpline:
    """A planar S-shaped spline (curvature changes sign) lifted slightly in z."""
    x = np.linspace(-2.0, 2.0, 17)
    return WaypointSpline(np.column_stack([x, 0.3 * x**3 - x, 0.05 * x]), degree)


def test_serret_frenet_closed_form(helix):
    f = SerretFrenet(helix)(S)
    cf = helix_closed_form(S)
    for got, name in [(f.T, "T"), (f.M1, "N"), (f.M2, "B")]:
        assert np.abs(got - cf[name]).max() < 1e-9, name
    assert np.abs(f.c1 - cf["kappa"]).max() < 1e-12
    assert np.abs(f.w - cf["tau"]).max() < 1e-12
    assert orthonormality_error(f.S) < 1e-12


@pytest.mark.parametrize(
    "variant, theta0",
    [("bishop-from-sf", 0.0), ("bishop-sf-init", 0.0), ("bishop-arbitrary", -math.pi / 3)],
)
def test_bishop_closed_form_on_helix(helix, variant, theta0):
    """N1 = cos θ N - sin θ B and N2 = sin θ N + cos θ B with θ = τ s + θ0."""
    options = {"angle": math.pi / 3} if variant == "bishop-arbitrary" else {}
    f = make_frame(variant, helix, span=SPAN, **options)(S)
    cf = helix_closed_form(S)
    th = (cf["tau"] * S + theta0)[:, None]
    n1 = np.cos(th) * cf["N"] - np.sin(th) * cf["B"]
    n2 = np.sin(th) * cf["N"] + np.cos(th) * cf["B"]
    assert np.abs(f.T - cf["T"]).max() < 1e-9
    assert np.abs(f.M1 - n1).max() < 1e-9
    assert np.abs(f.M2 - n2).max() < 1e-9
    assert orthonormality_error(f.S) < 1e-12
    assert np.allclose(np.linalg.det(f.S), 1.0, atol=1e-12)
    # eq. (6): k1 = κ cos θ, k2 = κ sin θ, and no twist about T.
    assert np.abs(f.c1 - cf["kappa"] * np.cos(th[:, 0])).max() < 1e-9
    assert np.abs(f.c2 - cf["kappa"] * np.sin(th[:, 0])).max() < 1e-9
    assert np.all(f.w == 0.0)


def test_equations_6_and_7_relate_the_frames():
    curve = WaypointSpline(
        np.column_stack([np.cos(t := np.linspace(0, 5, 15)), np.sin(t), 0.3 * t**1.5]), 5
    )
    sf = SerretFrenet(curve)
    bishop = Bishop.initialised_as_serret_frenet(curve)
    s = np.linspace(0.0, curve.length, 401)
    a, b = sf(s), bishop(s)
    theta = bishop.theta(s)[:, None]
    np.testing.assert_allclose(a.M1, np.cos(theta) * b.M1 + np.sin(theta) * b.M2, atol=1e-12)
    np.testing.assert_allclose(a.M2, -np.sin(theta) * b.M1 + np.cos(theta) * b.M2, atol=1e-12)
    np.testing.assert_allclose(b.c1, a.c1 * np.cos(theta[:, 0]), atol=1e-12)
    np.testing.assert_allclose(b.c2, a.c1 * np.sin(theta[:, 0]), atol=1e-12)
    # θ' = τ (eq. 6): by finite differences of the unwrapped angle.
    th = np.unwrap(theta[:, 0])
    mid = 0.5 * (s[1:] + s[:-1])
    np.testing.assert_allclose(np.diff(th) / np.diff(s), sf(mid).w, atol=1e-4)
    # The SF-derived Bishop frame (a) equals the transported one (b).
    derived = Bishop.from_serret_frenet(curve)(s)
    np.testing.assert_allclose(derived.S, b.S, atol=1e-10)


@pytest.mark.parametrize(
    "make",
    [
        lambda: SerretFrenet(Helix(1.0, 0.1)),
        lambda: Bishop.initialised_as_serret_frenet(Helix(1.0, 0.1), span=SPAN),
        lambda: Bishop(inflected_curve(3)),
        lambda: SerretFrenet(
            WaypointSpline(
                np.column_stack([np.cos(t := np.linspace(0, 5, 15)), np.sin(t), 0.3 * t]), 5
            )
        ),
    ],
    ids=["sf-helix", "bishop-helix", "bishop-cubic-inflection", "sf-quintic"],
)
def test_frame_ode_by_finite_differences(make):
    """dS/ds = S W (eqs. 2 and 4) with W built from the frame's own invariants."""
    frame = make()
    c = frame.curve
    lo = 0.0
    hi = c.s_max if math.isfinite(c.s_max) else 30.0
    h = 1e-4
    s = np.linspace(lo + 1e-2, hi - 1e-2, 61)
    s = s[np.all(np.abs(s[:, None] - c.breakpoints[None, :]) > 2 * h, axis=1)]
    dS = (frame.rotation(s + h) - frame.rotation(s - h)) / (2 * h)
    f = frame(s)
    assert np.abs(dS - f.S @ f.W).max() < 1e-6


def test_bishop_transport_against_ode_integration():
    """N1 of the transported frame against solve_ivp of dN1/ds = -k1 T, k1 = <dT/ds, N1> (eq. 4)."""
    curve = inflected_curve(5)
    n1_0 = np.cross(curve(0.0, 1), [0.0, 0.0, 1.0])
    n1_0 /= np.linalg.norm(n1_0)
    frame = Bishop(curve, n1_0)

    def rhs(s, n1):
        _, t, dt = curve.jet(s, 2)
        return -(dt @ n1) * t

    s_eval = np.linspace(0.0, curve.length, 41)
    sol = solve_ivp(
        rhs, (0.0, curve.length), n1_0, method="DOP853", rtol=1e-13, atol=1e-14, t_eval=s_eval
    )
    assert sol.success
    assert np.abs(sol.y.T - frame(s_eval).M1).max() < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize(
    "name, tol",
    [("quintic spline through waypoints", 1e-11), ("line-arc, 2-cm corners", 1e-11)],
)
def test_bishop_transport_against_ode_where_the_path_turns_sharply(name, tol):
    """What users bring: a quintic spline through 9 waypoints (its first span turns sharply) and
    a line-arc path with tight corners. The node table is refined where φ's series does not
    converge (before: 6e-5 on the spline, 1e-9 on the line-arc)."""
    from pathctl.paths import BlendedPolyline

    if name.startswith("quintic"):
        curve = WaypointSpline(WAYPOINTS, 5)
        frame = Bishop(curve)
    else:
        corners = [[0.3, -0.2, 0.4], [0.3, 0.1, 0.4], [0.45, 0.1, 0.55], [0.55, 0.25, 0.55]]
        curve = BlendedPolyline(corners, 0.02)
        frame = Bishop(curve, [0.0, 0.0, 1.0])

    def rhs(s, n1):
        _, t, dt = curve.jet(s, 2)
        return -(dt @ n1) * t

    s_eval = np.linspace(0.0, curve.length, 201)
    sol = solve_ivp(
        rhs,
        (0.0, curve.length),
        frame.n1_0,
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
        t_eval=s_eval,
        max_step=0.002,
    )
    assert sol.success
    assert np.abs(sol.y.T - frame(s_eval).M1).max() < tol
    assert len(frame._nodes) < 200  # refined where needed, not everywhere


def test_bishop_on_inflection_is_continuous_where_serret_frenet_flips():
    curve = inflected_curve(5)
    s = np.linspace(0.0, curve.length, 4001)
    bishop = Bishop(curve)(s)
    jumps = np.linalg.norm(np.diff(bishop.M1, axis=0), axis=1)
    assert jumps.max() < 5e-3  # smooth: at most |ds| x (rotation rate)
    # Serret–Frenet: N flips to the other side where the curvature changes sign.
    k = np.linalg.norm(curve(s, 2), axis=-1)
    sign_change = np.nonzero(np.diff(np.sign(curve(s, 2)[:, 1])))[0]
    assert sign_change.size >= 1 and k.min() < 0.05
    sf = SerretFrenet(curve, kappa_tol=1e-12)
    i = sign_change[0]
    flip = np.linalg.norm(sf(s[i + 2]).M1 - sf(s[i - 2]).M1)
    assert flip > 1.5


def test_bishop_on_a_line_is_constant_and_serret_frenet_refuses_it():
    line = Line([0.0, 0.0, 1.0], [1.0, 2.0, 0.5], s_min=0.0, s_max=3.0)
    n1 = np.cross([1.0, 2.0, 0.5], [0.0, 0.0, 1.0])
    f = Bishop(line, n1 / np.linalg.norm(n1))(np.linspace(0.0, 3.0, 31))
    assert np.abs(f.S - f.S[0]).max() < 1e-14
    assert np.all(f.c1 == 0) and np.all(f.c2 == 0)
    with pytest.raises(ZeroCurvatureError, match=r"s = 1\.5 m.*κ = 0"):
        SerretFrenet(line)(1.5)
    # Variants (b) and (c) need N(s0): a clear error on a line, pointing to an explicit N1.
    with pytest.raises(ZeroCurvatureError):
        Bishop.initialised_as_serret_frenet(line)


def test_decreasing_s_and_backward_transport(helix):
    """Evaluation order does not matter, and transport from the middle backwards agrees."""
    f = Bishop.initialised_as_serret_frenet(helix, span=SPAN)
    s = np.linspace(30.0, 0.0, 301)
    np.testing.assert_array_equal(f(s).S, f(s[::-1]).S[::-1])
    middle = Bishop(helix, f(17.3).M1, s0=17.3, span=SPAN)
    np.testing.assert_allclose(middle(s).S, f(s).S, atol=1e-12)
    scalars = np.array([f(x).S for x in s[::37]])
    np.testing.assert_allclose(scalars, f(s[::37]).S, atol=1e-15)


def test_bishop_is_independent_of_node_spacing(helix):
    fine = Bishop.initialised_as_serret_frenet(helix, span=SPAN, node_spacing=0.05)
    coarse = Bishop.initialised_as_serret_frenet(helix, span=SPAN, node_spacing=1.0)
    np.testing.assert_allclose(fine(S).S, coarse(S).S, atol=1e-11)


def test_frame_errors(helix):
    with pytest.raises(SmoothnessError, match="C3"):
        SerretFrenet(inflected_curve(3))
    with pytest.raises(SmoothnessError, match="C3"):
        Bishop.from_serret_frenet(inflected_curve(3))
    with pytest.raises(InvalidParameterError, match="unbounded"):
        Bishop(helix)
    t0 = helix(0.0, 1)
    n = helix_closed_form(np.array([0.0]))["N"][0]
    # an n1_0 off the normal plane, or not unit, is projected and made unit, with a note; one
    # along T is refused
    from pathctl.frames.bishop import FrameWarning

    exact = Bishop(helix, n, span=SPAN)
    for given in (2 * n, n + 0.1 * t0):
        with pytest.warns(FrameWarning, match="N1.s0. is its part normal to T, made unit"):
            projected = Bishop(helix, given, span=SPAN)
        s = np.linspace(0.0, 5.0, 7)
        assert np.allclose(projected(s).S, exact(s).S, atol=1e-12)
    with pytest.raises(InvalidParameterError, match="lies along T.s0."):
        Bishop(helix, 3 * t0, span=SPAN)
    f = exact
    with pytest.raises(DomainError, match="span"):
        f(31.0)
    with pytest.raises(DomainError, match="finite"):
        f(float("nan"))
    with pytest.raises(UnknownNameError, match="bishop-sf-init"):
        make_frame("frenet", helix)
    with pytest.raises(UnknownNameError, match="transport"):
        Bishop(helix, n, span=SPAN, reference="magic")


def test_all_variants_are_listed():
    assert FRAME_VARIANTS == (
        "serret-frenet",
        "bishop-from-sf",
        "bishop-sf-init",
        "bishop-arbitrary",
    )


@pytest.mark.parametrize(
    "make",
    [
        SerretFrenet,
        Bishop.initialised_as_serret_frenet,
        Bishop.from_serret_frenet,
    ],
    ids=["serret-frenet", "bishop-transport", "bishop-from-sf"],
)
def test_invariant_derivatives_by_finite_differences(make):
    t = np.linspace(0.0, 5.0, 15)
    curve = WaypointSpline(np.column_stack([np.cos(t), np.sin(t), 0.3 * t**1.5]), 5)
    frame = make(curve)
    h = 1e-4
    s = np.linspace(0.05, curve.length - 0.05, 41)
    s = s[np.all(np.abs(s[:, None] - curve.breakpoints[None, :]) > 3 * h, axis=1)]
    f, fp, fm = frame(s), frame(s + h), frame(s - h)
    for name in ("c1", "c2", "w"):
        fd = (getattr(fp, name) - getattr(fm, name)) / (2 * h)
        np.testing.assert_allclose(getattr(f, "d" + name), fd, atol=1e-6, err_msg=name)


QUINTIC_HELIX = WaypointSpline(Helix(1.0, 0.1).jet(np.linspace(0.0, 8.0, 81), 0)[0], 5)


@pytest.mark.parametrize(
    "curve",
    [Helix(1.0, 0.1), inflected_curve(3), QUINTIC_HELIX],
    ids=["helix", "cubic", "quintic-knots"],
)
def test_chebyshev_phi_matches_the_quadrature(curve):
    """φ's series, built from the twist's Chebyshev interpolant integrated exactly, against the
    12-point Gauss–Legendre quadrature of the twist from the interval's node."""
    frame = Bishop(curve, span=(0.0, 10.0) if curve.s_max == math.inf else None)
    lo, hi = frame.span
    s = np.linspace(lo, hi, 3001)
    np.testing.assert_allclose(
        frame._phi_at(
            s, np.clip(np.searchsorted(frame._nodes, s, "right") - 1, 0, len(frame._nodes) - 2)
        ),
        frame.phi_by_quadrature(s),
        atol=1e-13,
    )


def spiral_spline() -> WaypointSpline:
    t = np.linspace(0.0, 5.0, 15)
    return WaypointSpline(np.column_stack([np.cos(t), np.sin(t), 0.3 * t**1.5]), 5)


CASES = [(v, c) for v in FRAME_VARIANTS for c in ("helix", "spline")] + [("bishop", "inflection")]


@pytest.mark.parametrize("variant, curve_name", CASES)
def test_scalar_fast_path_equals_the_vectorized_one(variant, curve_name):
    curve = {
        "helix": lambda: Helix(1.0, 0.1),
        "spline": spiral_spline,
        "inflection": inflected_curve,
    }[curve_name]()
    span = (0.0, 12.0) if curve.s_max == math.inf else (0.0, curve.length)
    if variant == "bishop":  # Serret–Frenet is undefined at the inflection: an explicit N1(s0)
        frame = Bishop(curve, span=span)
    else:
        options = {"angle": 0.4} if variant == "bishop-arbitrary" else {}
        frame = make_frame(variant, curve, span=span, **options)
    for s in np.linspace(span[0], span[1], 37):
        a, b = frame.at(float(s)), frame(s)
        np.testing.assert_allclose(a.S, b.S, atol=1e-14)
        np.testing.assert_allclose(a.r, b.r, atol=1e-14)
        for name in ("c1", "c2", "w", "dc1", "dc2", "dw"):
            assert getattr(a, name) == pytest.approx(float(getattr(b, name)), abs=1e-12), name
    with pytest.raises(DomainError):
        frame.at(float("nan"))
    if curve.s_max < math.inf or isinstance(frame, Bishop):
        with pytest.raises(DomainError):
            frame.at(span[1] + 1.0)
