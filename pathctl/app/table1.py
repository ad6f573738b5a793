"""Table 1 of the paper (Serret–Frenet against Bishop), each row checked by running code.

:func:`table1_checks` returns one dict per row: the feature, the two columns as the paper states
them, whether pathctl confirms the row and what ran to decide it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from pathctl.control.path_state import PathState
from pathctl.exceptions import PathctlError, SmoothnessError, ZeroCurvatureError
from pathctl.frames import Bishop, SerretFrenet
from pathctl.paths import Helix, Line
from pathctl.paths.splines import WaypointSpline
from pathctl.robot import Robot


def table1_checks() -> list[dict[str, Any]]:
    """Table 1, row by row, each checked by running code."""
    rows = []

    def row(feature: str, sf: str, bishop: str, check: Callable[[], tuple[bool, str]]) -> None:
        try:
            ok, detail = check()
        except PathctlError as exc:  # a check must not raise: report it
            ok, detail = False, f"raised {type(exc).__name__}: {exc}"
        rows.append(
            {
                "feature": feature,
                "serret-frenet": sf,
                "bishop": bishop,
                "confirmed": ok,
                "check": detail,
            }
        )

    t = np.linspace(0, 2 * np.pi, 13)
    cubic = WaypointSpline(np.column_stack([np.cos(t), np.sin(t), 0.2 * t]), 3)
    line = Line([0.0, 0.0, 0.0], [1.0, 0.5, 0.2], s_min=0.0, s_max=2.0)
    helix = Helix(1.0, 0.1)

    def minimal_class():
        try:
            SerretFrenet(cubic)
            return False, "Serret–Frenet accepted a C2 cubic spline"
        except SmoothnessError:
            pass
        f = Bishop(cubic)(np.linspace(0, cubic.length, 50))
        return True, (
            "a cubic spline (C2): SerretFrenet raises SmoothnessError, Bishop evaluates it"
            f" (orthonormality error {_orth(f.S):.1e})"
        )

    def zero_curvature():
        try:
            SerretFrenet(line)(1.0)
            return False, "Serret–Frenet evaluated on a line"
        except ZeroCurvatureError as exc:
            f = Bishop(
                line,
                np.cross([1.0, 0.5, 0.2], [0, 0, 1])
                / np.linalg.norm(np.cross([1.0, 0.5, 0.2], [0, 0, 1])),
            )(1.0)
            return (
                True,
                f"on a line: SerretFrenet raises ({exc.kappa:g} = κ); Bishop gives k1 = {f.c1:g}",
            )

    def initial_frame():
        a, b = SerretFrenet(helix)(0.0).S, SerretFrenet(Helix(1.0, 0.1))(0.0).S
        angles = np.linspace(0, 2 * np.pi, 7)[:-1]
        n1 = [Bishop.with_angle(helix, x, span=(0, 5))(0.0).M1 for x in angles]
        spread = min(np.linalg.norm(n1[i] - n1[j]) for i in range(6) for j in range(i))
        return (
            np.array_equal(a, b) and spread > 0.5,
            f"SF at s = 0 is the same for every construction; Bishop took 6 initial normals"
            f" (rotated by 60°), all valid, pairwise distance ≥ {spread:.2f}",
        )

    def rotations():
        s = np.linspace(1.0, 20.0, 200)
        h = 1e-5

        def omega(frame):  # dS/ds Sᵀ = [ω]x: the frame's angular velocity per metre, world axes
            S = frame.rotation(s)
            Om = np.einsum(
                "nij,nkj->nik", (frame.rotation(s + h) - frame.rotation(s - h)) / (2 * h), S
            )
            return np.stack([Om[:, 2, 1], Om[:, 0, 2], Om[:, 1, 0]], axis=-1), S

        w_sf, S_sf = omega(SerretFrenet(helix))
        w_b, S_b = omega(Bishop.initialised_as_serret_frenet(helix, span=(0, 21)))
        sf_n = np.abs(np.einsum("ni,ni->n", w_sf, S_sf[:, :, 1])).max()
        sf_t = np.abs(np.einsum("ni,ni->n", w_sf, S_sf[:, :, 0])).max()
        b_t = np.abs(np.einsum("ni,ni->n", w_b, S_b[:, :, 0])).max()
        return (
            sf_n < 1e-8 and b_t < 1e-8 and sf_t > 1e-3,
            f"angular velocity ω per metre of s: Serret–Frenet |ω·N| ≤ {sf_n:.1e} (and |ω·T| ="
            f" τ = {sf_t:.4f}); Bishop |ω·T| ≤ {b_t:.1e}",
        )

    def invariants():
        s = np.linspace(0, 10, 101)
        sf, b = SerretFrenet(helix)(s), Bishop.with_angle(helix, 1.0, span=(0, 10))(s)
        err = np.abs(b.c1**2 + b.c2**2 - sf.c1**2).max()
        return (
            err < 1e-12,
            f"k1² + k2² = κ² along the helix to {err:.1e} (eq. 6); SF has κ = {sf.c1[0]:.5f},"
            f" τ = {sf.w[0]:.5f}",
        )

    def constraint():
        robot = Robot.load("rtr")
        p = robot.position([0.3, -0.6, 1.7])
        s0 = helix.project(p, window=(0, 5))
        sf = PathState.relate(SerretFrenet(helix)(s0), p, "off-path")
        b = PathState.relate(
            Bishop.with_angle(helix, 0.7, s0=s0, span=(s0, s0 + 1))(s0), p, "off-path"
        )
        kd = sf.frame.c1 * sf.d[1]
        kk = b.frame.c1 * b.d[1] + b.frame.c2 * b.d[2]
        return abs(kd - kk) < 1e-12, (
            f"for one robot position: κ d2 = {kd:.12f}, k1 d2 + k2 d3 ="
            f" {kk:.12f}: the same δ = <dT/ds, p − r>, singular at 1"
        )

    def common_form():
        rng = np.random.default_rng(0)
        worst = 0.0
        for frame in (SerretFrenet(helix), Bishop(helix, span=(0, 5))):
            for form in ("off-path", "on-path"):
                f = frame(2.0)
                p = f.r + 0.2 * f.M1 - 0.1 * f.M2
                st = PathState.relate(f, p, form, 0.2)
                pdot = rng.normal(size=3)
                sdot, ddot = st.rates(pdot)
                worst = max(worst, np.abs(st.P @ pdot + st.R - [sdot, ddot[1], ddot[2]]).max())
        return (
            worst < 1e-12,
            f"ξ̇ = P ṗ + R holds for both frames and both formulations to {worst:.1e}",
        )

    row("Minimal class of a curve", "C3", "C2", minimal_class)
    row("Defined for zero-curvature points", "No", "Yes", zero_curvature)
    row("Definition in the initial state", "Determined", "Arbitrary", initial_frame)
    row(
        "Rotations minimization",
        "Around the normal vector N",
        "Around the tangent vector T",
        rotations,
    )
    row("Geometrical invariants", "κ, τ", "k1, k2", invariants)
    row("Orthogonal projection constraint", "κ d2 ≠ 1", "k1 d2 + k2 d3 ≠ 1", constraint)
    row("Robot description with respect to a curve", "ξ̇ = P ṗ + R", "ξ̇ = P ṗ + R", common_form)
    return rows


def _orth(S: np.ndarray) -> float:
    return float(np.abs(np.einsum("...ji,...jk->...ik", S, S) - np.eye(3)).max())
