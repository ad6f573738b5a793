"""The robot relative to the path: ξ̇ = P ṗ + R against finite differences and the paper's closed
forms (eqs. 19-21, 25-27, 32-34, 37), P -> Sᵀ on the path (eq. 40), and the exact reference rate."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.control.path_state import FORMULATIONS, PathState, check_formulation
from pathctl.exceptions import UnknownNameError
from pathctl.frames import make_frame
from pathctl.paths import Helix
from pathctl.paths.splines import WaypointSpline

HELIX = Helix(1.0, 0.1)
RNG = np.random.default_rng(11)
ORTHOGONAL = [f for f in FORMULATIONS if f != "non-orthogonal"]  # PathState.rates is their law


def spline():
    t = np.linspace(0.0, 5.0, 15)
    return WaypointSpline(np.column_stack([np.cos(t), np.sin(t), 0.3 * t**1.5]), 5)


FRAMES = {
    "sf-helix": lambda: make_frame("serret-frenet", HELIX),
    "bishop-helix": lambda: make_frame("bishop-arbitrary", HELIX, span=(0.0, 10.0)),
    "sf-spline": lambda: make_frame("serret-frenet", spline()),
    "bishop-spline": lambda: make_frame("bishop-sf-init", spline()),
}


def off_path_point(frame, s, d2, d3, d1=0.0):
    f = frame(s)
    return f.r + d1 * f.T + d2 * f.M1 + d3 * f.M2


@pytest.mark.parametrize("formulation", ORTHOGONAL)
@pytest.mark.parametrize("name", list(FRAMES))
def test_xi_rates_by_finite_differences(name, formulation):
    """ξ(s, p) = (s, <M1, p - r>, <M2, p - r>) moved along (ṡ, ṗ): its FD rate is P ṗ + R."""
    frame = FRAMES[name]()
    h = 1e-6
    for _ in range(5):
        s = RNG.uniform(1.0, 3.0)
        d1 = 0.0 if formulation == "off-path" else RNG.uniform(-0.05, 0.05)
        p = off_path_point(frame, s, RNG.uniform(-0.2, 0.2), RNG.uniform(-0.2, 0.2), d1)
        pdot = RNG.normal(size=3)
        state = PathState.relate(frame(s), p, formulation, rho=0.2)
        sdot, ddot = state.rates(pdot)
        xi_dot = state.P @ pdot + state.R
        np.testing.assert_allclose(xi_dot, [sdot, ddot[1], ddot[2]], atol=1e-12)

        def d_at(sign, s=s, p=p, pdot=pdot, sdot=sdot):
            f = frame(s + sign * h * sdot)
            return f.S.T @ (p + sign * h * pdot - f.r)

        fd = (d_at(1) - d_at(-1)) / (2 * h)
        np.testing.assert_allclose(ddot, fd, atol=1e-8 * (1.0 + abs(sdot)))
        # The law for ṡ keeps d1 still off the path (eq. 30); on it, ḋ1 = ρ - ṡ (ṙ = T ρ).
        expected = 0.0 if formulation == "off-path" else 0.2 - sdot
        assert abs(fd[0] - expected) < 1e-8 * (1.0 + abs(sdot))


def test_paper_closed_forms_serret_frenet():
    frame = make_frame("serret-frenet", HELIX)
    kappa, tau = HELIX.kappa, HELIX.tau
    s, d2, d3, sdot_d = 2.0, -0.3, 0.15, 0.2
    f = frame(s)
    p = off_path_point(frame, s, d2, d3)
    T, N, B = f.T, f.M1, f.M2
    off = PathState.relate(f, p, "off-path")
    den = kappa * d2 - 1.0
    P_paper = np.array([-T / den, N - tau * T * d3 / den, B + tau * T * d2 / den])  # (32)-(34)
    np.testing.assert_allclose(off.P, P_paper, atol=1e-14)
    np.testing.assert_allclose(off.R, 0.0, atol=0.0)
    on = PathState.relate(f, p, "on-path", rho=sdot_d)
    r_dot = T * sdot_d
    P1 = -T / (kappa * d2)
    P2 = N - tau / kappa * d3 / d2 * T
    P3 = B + tau / kappa * T
    np.testing.assert_allclose(on.P, np.array([P1, P2, P3]), atol=1e-14)  # (19), (21b), (21c)
    # R = (<T, ṙ>/(κ d2), -<P2ᵀ, ṙ>, -<P3ᵀ, ṙ>): eq. (21b) prints the sign of R2 as +, but
    # differentiating (20b) with (19) gives -, as for R3 in (21c).
    np.testing.assert_allclose(
        on.R, [T @ r_dot / (kappa * d2), -P2 @ r_dot, -P3 @ r_dot], atol=1e-14
    )


def test_paper_closed_forms_bishop():
    frame = make_frame("bishop-arbitrary", HELIX, span=(0.0, 10.0))
    s, d2, d3, sdot_d = 4.0, 0.2, -0.25, 0.2
    f = frame(s)
    p = off_path_point(frame, s, d2, d3)
    k1, k2 = f.c1, f.c2
    off = PathState.relate(f, p, "off-path")
    np.testing.assert_allclose(
        off.P, np.array([-f.T / (k1 * d2 + k2 * d3 - 1.0), f.M1, f.M2]), atol=1e-14
    )  # (37)
    on = PathState.relate(f, p, "on-path", rho=sdot_d)
    den = k1 * d2 + k2 * d3
    np.testing.assert_allclose(on.P, np.array([-f.T / den, f.M1, f.M2]), atol=1e-14)  # (25), (27)
    np.testing.assert_allclose(on.R, [sdot_d / den, 0.0, 0.0], atol=1e-14)
    assert off.delta == pytest.approx(den)  # the constraint forms of (39) and Table 1
    assert off.margin == pytest.approx(1.0 - den)
    assert on.margin == pytest.approx(abs(den))


@pytest.mark.parametrize("name", list(FRAMES))
def test_P_tends_to_S_transposed_on_the_path(name):
    frame = FRAMES[name]()
    f = frame(2.0)
    state = PathState.relate(f, f.r, "off-path")  # eq. (40): d2, d3 -> 0
    np.testing.assert_allclose(state.P, f.S.T, atol=1e-14)


@pytest.mark.parametrize("formulation", ORTHOGONAL)
@pytest.mark.parametrize("name", list(FRAMES))
def test_reference_velocity_and_its_exact_rate(name, formulation):
    """v = P⁻¹(β - R) and v̇ against a central difference along (ṡ, ṗ, β̇, ρ̇)."""
    frame = FRAMES[name]()
    h = 1e-6
    s = 2.2
    p = off_path_point(frame, s, 0.12, -0.07, 0.0 if formulation == "off-path" else 0.03)
    pdot, beta, beta_dot = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=3)
    rho, rho_dot = 0.2, 0.3
    state = PathState.relate(frame(s), p, formulation, rho)
    v, v_dot = state.pdot_for(beta, beta_dot, pdot, rho_dot)
    np.testing.assert_allclose(state.P @ v + state.R, beta, atol=1e-12)
    sdot, _ = state.rates(pdot)

    def v_at(sign):
        st = PathState.relate(
            frame(s + sign * h * sdot), p + sign * h * pdot, formulation, rho + sign * h * rho_dot
        )
        return st.pdot_for(beta + sign * h * beta_dot, beta_dot, pdot, rho_dot)[0]

    np.testing.assert_allclose(v_dot, (v_at(1) - v_at(-1)) / (2 * h), atol=1e-7)


def test_formulation_names():
    assert check_formulation("off-path") == "off-path"
    with pytest.raises(UnknownNameError, match="off-path, on-path, non-orthogonal"):
        check_formulation("moved-off")
