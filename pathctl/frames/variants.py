"""The paper's four frame variants by name (Section 5, curves 1-4) and :func:`make_frame`."""

from __future__ import annotations

import math

from numpy.typing import ArrayLike

from pathctl.exceptions import (
    UnknownNameError,
)
from pathctl.frames.base import Frame
from pathctl.frames.bishop import Bishop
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
    rotated by ``angle`` rad about T).
    """
    if variant == "serret-frenet":
        return SerretFrenet(curve)
    if variant == "bishop-from-sf":
        return Bishop.from_serret_frenet(curve, theta0, s0=s0, span=span)
    if variant == "bishop-sf-init":
        return Bishop.initialised_as_serret_frenet(curve, s0=s0, span=span)
    if variant == "bishop-arbitrary":
        if n1_0 is not None:
            return Bishop(curve, n1_0, s0=s0, span=span)
        return Bishop.with_angle(curve, angle, s0=s0, span=span)
    raise UnknownNameError("frame", variant, FRAME_VARIANTS)
