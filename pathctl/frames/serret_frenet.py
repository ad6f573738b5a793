"""The Serret–Frenet frame [T N B] (eqs. 1-3): curvature κ and torsion τ; undefined where κ = 0."""

from __future__ import annotations

import math

import numpy as np

from pathctl.exceptions import (
    ZeroCurvatureError,
)
from pathctl.frames.base import Frame, FrameSample, cross3, dot3
from pathctl.paths.base import Curve, FloatArray


def serret_frenet_axes(
    jet: FloatArray, s: FloatArray, kappa_tol: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """T, N, B, κ, τ of eqs. (1)-(3) from the jet (r, r', r'', r''') of an arc-length curve."""
    t, dt, ddt = jet[1], jet[2], jet[3]
    kappa = np.linalg.norm(dt, axis=-1)
    i = int(np.argmin(kappa)) if kappa.size else 0
    if kappa.size and not kappa[i] > kappa_tol:
        raise ZeroCurvatureError(s[i], kappa[i], kappa_tol)
    n = dt / kappa[:, None]
    b = np.cross(t, n)
    tau = np.einsum("ij,ij->i", np.cross(t, dt), ddt) / kappa**2
    S = np.stack([t, n, b], axis=-1)
    return S, kappa, tau, np.zeros_like(kappa)


class SerretFrenet(Frame):
    """The Serret–Frenet frame [T N B] with curvature κ and torsion τ (eqs. 1-3).

    Undefined where κ = 0: evaluating there (κ <= ``kappa_tol``) raises ZeroCurvatureError naming s
    and κ. Needs a curve of class C3 (τ uses r''').
    """

    axis_names = ("T", "N", "B")
    invariant_names = ("kappa", "tau")
    min_smoothness = 3
    name = "Serret–Frenet"

    def __init__(self, curve: Curve, *, kappa_tol: float = 1e-9) -> None:
        super().__init__(curve)
        self.kappa_tol = float(kappa_tol)
        # κ near the tolerance: the exact route decides (and raises where κ <= kappa_tol).
        self.table_c1_floor = 2.0 * self.kappa_tol

    def _at(self, s: float) -> FrameSample:
        (r, t, dt, ddt, dddt) = self.curve.jet_at(s, 4).tolist()
        kappa = math.sqrt(dt[0] ** 2 + dt[1] ** 2 + dt[2] ** 2)
        if not kappa > self.kappa_tol:
            raise ZeroCurvatureError(s, kappa, self.kappa_tol)
        n = [x / kappa for x in dt]
        b = cross3(t, n)
        txdt = cross3(t, dt)
        tau = dot3(txdt, ddt) / kappa**2
        dkappa = dot3(ddt, n)
        dtau = dot3(txdt, dddt) / kappa**2 - 2.0 * tau * dkappa / kappa
        S = np.array([[t[0], n[0], b[0]], [t[1], n[1], b[1]], [t[2], n[2], b[2]]])
        return FrameSample(s, np.array(r), S, kappa, 0.0, tau, dkappa, 0.0, dtau)

    def _evaluate(self, s: FloatArray) -> tuple[FloatArray, ...]:
        jet = self.curve.jet(s, 4)
        S, kappa, tau, zero = serret_frenet_axes(jet, s, self.kappa_tol)
        # Differentiating eq. (3): κ' = <r''', N> and τ' = <T x r'', r''''>/κ² - 2 τ κ'/κ.
        dkappa = np.einsum("ij,ij->i", jet[3], S[..., 1])
        cross = np.cross(jet[1], jet[2])
        dtau = np.einsum("ij,ij->i", cross, jet[4]) / kappa**2 - 2.0 * tau * dkappa / kappa
        return jet[0], S, kappa, zero, tau, dkappa, zero, dtau
