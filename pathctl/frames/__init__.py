"""Local frames along a curve: Serret–Frenet (eqs. 1-3) and Bishop (eqs. 4-7).

A frame gives, at any s, the rotation matrix ``S(s) = [T M1 M2]`` (eqs. 12-13) and the invariants
that drive its evolution ``dS/ds = S W`` with the skew matrix

    W = [[0, -c1, -c2], [c1, 0, -w], [c2, w, 0]],

where ``dT/ds = c1 M1 + c2 M2`` and w is the frame's rotation rate about T. Serret–Frenet has
(c1, c2, w) = (κ, 0, τ), eq. (2); Bishop has (k1, k2, 0), eq. (4).

The Bishop frame is computed as a *reference frame* F = [T F1 F2] known in closed form, rotated about
T by an angle φ(s) with φ' = -w_F (w_F the twist rate of F), so that the result has no twist. φ is
integrated by Gauss–Legendre quadrature on a table of nodes (refined where φ's Chebyshev series on
an interval does not converge); between nodes the same quadrature runs from the nearest node, so any
s costs one small quadrature, forwards or backwards alike. Two reference
frames are used:

- ``"serret-frenet"``: F is the Serret–Frenet frame and w_F = τ, which is eqs. (6)-(7) with
  θ = -φ = θ0 + ∫τ ds (needs κ ≠ 0 and a C3 curve);
- ``"transport"``: F1 is a fixed coordinate axis a projected on the normal plane, chosen per
  interval as the axis least aligned with T, with w_F = -(a·T)(dT/ds·F2)/|a - (a·T)T|. It needs only
  T and dT/ds, so it works on C2 curves, lines and inflection points.

:meth:`Frame.at`, the one-s evaluation of the simulation's inner loop, reads every frame from
Chebyshev tables built on first use (:mod:`pathctl.frames.chebyshev`), so that its cost does not depend
on the curve; :meth:`Frame.evaluate` on arrays, and :meth:`Frame.at_exact`, compute it directly.
"""

from pathctl.frames.base import Frame, FrameSample
from pathctl.frames.bishop import Bishop
from pathctl.frames.orientation import frame_quaternions, trajectory_length
from pathctl.frames.serret_frenet import SerretFrenet
from pathctl.frames.variants import FRAME_LABELS, FRAME_VARIANTS, FRAMES, make_frame

__all__ = [
    "FRAME_LABELS",
    "FRAME_VARIANTS",
    "FRAMES",
    "Bishop",
    "Frame",
    "FrameSample",
    "SerretFrenet",
    "frame_quaternions",
    "make_frame",
    "trajectory_length",
]
