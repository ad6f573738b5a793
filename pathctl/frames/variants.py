"""The paper's four frame variants by name (Section 5, curves 1-4) and :func:`make_frame`."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from pathctl.exceptions import InvalidParameterError, UnknownNameError, ZeroCurvatureError
from pathctl.frames.base import Frame
from pathctl.frames.bishop import Bishop, default_normal
from pathctl.frames.serret_frenet import SerretFrenet
from pathctl.paths.base import Curve

#: Frame variants by name, as the paper's Section 5 numbers them (curves 1-4).
FRAME_VARIANTS = ("serret-frenet", "bishop-from-sf", "bishop-sf-init", "bishop-arbitrary")

#: How the paper names each variant (legends of Figs. 5-20).
FRAME_LABELS = {
    "serret-frenet": "Serret–Frenet",
    "bishop-from-sf": "Bishop based on Serret–Frenet",
    "bishop-sf-init": "Bishop initialised as Serret–Frenet",
    "bishop-arbitrary": "Bishop initialised arbitrarily",
}


def make_frame(
    variant: str,
    curve: Curve,
    *,
    s0: float | None = None,
    span: tuple[float, float] | None = None,
    angle: float = math.pi / 3,
    n1_0: ArrayLike | None = None,
    theta0: float = 0.0,
) -> Frame:
    """Build one of :data:`FRAME_VARIANTS` on ``curve``.

    "serret-frenet" (1); "bishop-from-sf" (2, eq. 7 with θ(s0) = theta0); "bishop-sf-init" (3,
    N1(s0) = N(s0) and transport); "bishop-arbitrary" (4, N1(s0) = ``n1_0`` if given, else N(s0)
    rotated by ``angle`` rad about T). A variant that needs N(s0) where κ(s0) = 0 (a straight
    start) is refused with the way out (:func:`straight_start_error`).
    """
    try:
        return _make(variant, curve, s0, span, angle, n1_0, theta0)
    except ZeroCurvatureError as exc:
        start = _start_of(curve, s0, span)
        if variant == "serret-frenet" and abs(exc.s - start) > 1e-9:
            raise  # SF defined at the start, undefined further on: its own message says where
        raise straight_start_error(variant, curve, start, exc.kappa) from exc


def straight_start_error(
    variant: str, curve: Curve, s0: float, kappa: float
) -> InvalidParameterError:
    """The refusal of a frame that needs the normal N(s0) where the curvature vanishes, naming a
    Bishop frame that works there: variant "bishop-arbitrary" with an explicit N1(s0)."""
    t = curve(s0, 1)
    n1 = default_normal(curve, s0)
    return InvalidParameterError(
        f"[frame] variant = {variant!r} needs the normal N(s0), undefined at s0 = {s0:.4g} m where"
        f" the curvature is {kappa:.2g} 1/m (a straight piece); use variant ="
        f' "bishop-arbitrary" with n1_0 = {np.round(n1, 4).tolist()} (any unit vector orthogonal'
        f" to T(s0) = {np.round(t, 4).tolist()})"
    )


def _start_of(curve: Curve, s0: float | None, span: tuple[float, float] | None) -> float:
    if s0 is not None:
        return float(s0)
    if span is not None:
        return float(span[0])
    return curve.s_min if math.isfinite(curve.s_min) else 0.0


def _make(variant, curve, s0, span, angle, n1_0, theta0) -> Frame:
    if variant == "serret-frenet":
        frame = SerretFrenet(curve)
        frame.at(_start_of(curve, s0, span))  # refuse a straight start now, not mid-run
        return frame
    if variant == "bishop-from-sf":
        return Bishop.from_serret_frenet(curve, theta0, s0=s0, span=span)
    if variant == "bishop-sf-init":
        return Bishop.initialised_as_serret_frenet(curve, s0=s0, span=span)
    if variant == "bishop-arbitrary":
        if n1_0 is not None:
            return Bishop(curve, n1_0, s0=s0, span=span)
        return Bishop.with_angle(curve, angle, s0=s0, span=span)
    raise UnknownNameError("frame", variant, FRAME_VARIANTS)
