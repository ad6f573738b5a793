"""The orientation task of the 6-D pose law (``tool_rotation``): the tool's rotation R held at
R_d = S(s) R_rel relative to the path frame (or at R_rel in the world, the frame then the
identity), with the exact rate of its reference so that q̈_ref stays exact (the tests check it by
finite differences). :class:`OrientationTask` is the task; :func:`orientation_task` its
arithmetic.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pathctl.control.plan import Plan
from pathctl.control.tasks.path import PathVelocity
from pathctl.control.tasks.tool import ToolMotion
from pathctl.paths import FloatArray

#: The world as a "frame" for the tool rotation: S = I, no invariants (18 numbers, as a frame's).
WORLD_FRAME = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0] + [0.0] * 6


class OrientationTask:
    """The tool's rotation R held at R_d = S(s) R_rel (``world``: at R_rel) with gain K_o
    (``Ko``, 1/s): ω_ref = E ω_d* − K_o e_o, so that e_o = log(R R_dᵀ) decays as exp(−K_o t)
    (see :func:`orientation_task`). R_rel is the plan's."""

    def __init__(self, Ko: float, world: bool = False) -> None:
        self.Ko = float(Ko)
        self.world = bool(world)

    def rows(
        self,
        plan: Plan,
        frame_values: list[float],
        tool: ToolMotion,
        path: PathVelocity,
        correction: float,
    ) -> tuple[FloatArray, FloatArray, list[float], list[float], FloatArray]:
        """(J6, J̇6, ω_ref, ω̇_ref, e_o) (:class:`~pathctl.control.tasks.ToolTask`)."""
        if plan.R_rel_T is None:
            raise ValueError("the plan holds no tool rotation")
        held = WORLD_FRAME if self.world else frame_values  # R_d = S R_rel, or S = I
        w, w_dot, e_o = orientation_task(
            held,
            tool.R,
            plan.R_rel_T,
            tool.omega,
            path.sdot,
            path.sdot_ref,
            path.sdot_ref_dot,
            self.Ko * correction,
        )  # fmt: skip  (the pace's part, ṡ_ref, carries the limits' α)
        return tool.J6, tool.J6dot, w, w_dot, e_o


def orientation_task(
    fv: list[float],
    R_tool: FloatArray,
    R_rel_T: FloatArray,
    omega: FloatArray,
    sdot: float,
    sdot_ref: float,
    sdot_ref_dot: float,
    ko: float,
) -> tuple[list[float], list[float], FloatArray]:
    """ω_ref = E ω_d* - K_o e_o and its exact rate, with E = R R_dᵀ, R_d = S(s) R_rel and
    ω_d* = ṡ_ref S (w, -c2, c1) the frame's angular velocity at the commanded rate ṡ_ref = β1
    (``fv``: the frame's 18 numbers; ``R_rel_T``: R_relᵀ; ``ko``: K_o at this evaluation's gain
    scale, 1/s). Returns (ω_ref, ω̇_ref, e_o).

    e_o = log(E) obeys ė_o = J_l⁻¹(e_o)(ω - ṡ E S ω_loc); with ω = ω_ref and ṡ = β1 (the
    kinematic level) this is ė_o = -K_o J_l⁻¹(e_o) e_o = -K_o e_o, since e_o is an eigenvector
    of J_l⁻¹ with eigenvalue 1: the orientation error decays exactly like exp(-K_o t).
    """
    S = np.array(fv[3:12]).reshape(3, 3)
    c1, c2, w, dc1, dc2, dw = fv[12:]
    E = (R_tool @ R_rel_T) @ S.T
    e_o = pin.log3(E)
    (l00, l01, l02), (l10, l11, l12), (l20, l21, l22) = pin.Jlog3(E).tolist()
    (e00, e01, e02), (e10, e11, e12), (e20, e21, e22) = El = E.tolist()
    s00, s01, s02, s10, s11, s12, s20, s21, s22 = fv[3:12]
    # S ω_loc, ω_loc = (w, -c2, c1): the frame's angular velocity per metre of s; and its
    # s-derivative S ω_loc' (the W ω_loc term is ω_loc x ω_loc = 0).
    sw = (
        s00 * w - s01 * c2 + s02 * c1,
        s10 * w - s11 * c2 + s12 * c1,
        s20 * w - s21 * c2 + s22 * c1,
    )
    swd = (
        s00 * dw - s01 * dc2 + s02 * dc1,
        s10 * dw - s11 * dc2 + s12 * dc1,
        s20 * dw - s21 * dc2 + s22 * dc1,
    )
    esw = [r[0] * sw[0] + r[1] * sw[1] + r[2] * sw[2] for r in El]  # E S ω_loc
    o0, o1, o2 = omega.tolist()
    a0, a1, a2 = o0 - sdot * esw[0], o1 - sdot * esw[1], o2 - sdot * esw[2]  # ω_E: Ė = [ω_E]x E
    t0 = e00 * a0 + e10 * a1 + e20 * a2  # Eᵀ ω_E
    t1 = e01 * a0 + e11 * a1 + e21 * a2
    t2 = e02 * a0 + e12 * a1 + e22 * a2
    eod = (  # ė_o = J_l⁻¹ Eᵀ ω_E
        l00 * t0 + l01 * t1 + l02 * t2,
        l10 * t0 + l11 * t1 + l12 * t2,
        l20 * t0 + l21 * t1 + l22 * t2,
    )
    b0, b1, b2 = (
        sdot_ref * esw[0],
        sdot_ref * esw[1],
        sdot_ref * esw[2],
    )  # ω_d* = E ṡ_ref S ω_loc
    k1, k2 = sdot_ref_dot, sdot_ref * sdot
    m0, m1, m2 = k1 * sw[0] + k2 * swd[0], k1 * sw[1] + k2 * swd[1], k1 * sw[2] + k2 * swd[2]
    x0, x1, x2 = e_o.tolist()
    w_ref = [b0 - ko * x0, b1 - ko * x1, b2 - ko * x2]
    # d/dt ω_d* = ω_E x ω_d* + E (s̈_ref S ω_loc + ṡ_ref ṡ S ω_loc')
    w_ref_dot = [
        a1 * b2 - a2 * b1 + e00 * m0 + e01 * m1 + e02 * m2 - ko * eod[0],
        a2 * b0 - a0 * b2 + e10 * m0 + e11 * m1 + e12 * m2 - ko * eod[1],
        a0 * b1 - a1 * b0 + e20 * m0 + e21 * m1 + e22 * m2 - ko * eod[2],
    ]
    return w_ref, w_ref_dot, e_o
