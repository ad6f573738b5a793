"""The paper's four frame variants by name (Section 5, curves 1-4): :data:`FRAMES` and
:func:`make_frame`.

Each variant is a kind of :data:`FRAMES` with its config; a builder takes (config, curve, s0, span):
the start s0 (m) where the frame is initialised (None: the span's start, or the curve's) and the
s-range its table covers (None: the curve's bounded domain).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pathctl.config import FINITE, Config, Registry, Tagged, Vector, setting
from pathctl.exceptions import InvalidParameterError, ZeroCurvatureError
from pathctl.frames.base import Frame
from pathctl.frames.bishop import Bishop, default_normal
from pathctl.frames.periodic import Periodic, lap_span
from pathctl.frames.serret_frenet import SerretFrenet
from pathctl.paths.base import Curve

#: Frame variants by name; builders take (config, curve, s0, span) and return a :class:`Frame`.
FRAMES: Registry[Frame] = Registry("frame", "variant", "bishop-sf-init")

#: How the paper names each variant (legends of Figs. 5-20).
FRAME_LABELS = {
    "serret-frenet": "Serret–Frenet",
    "bishop-from-sf": "Bishop based on Serret–Frenet",
    "bishop-sf-init": "Bishop initialised as Serret–Frenet",
    "bishop-arbitrary": "Bishop initialised arbitrarily",
}


@dataclass(frozen=True)
class FromSerretFrenetConfig(Config):
    """Bishop from Serret–Frenet by eq. (7) (variant a)."""

    what = "the bishop-from-sf frame"
    theta0: float = setting(
        0.0, unit="rad", doc="θ(s0), the angle between N and N1 at the start", check=FINITE
    )


@dataclass(frozen=True)
class ArbitraryConfig(Config):
    """Bishop with an arbitrary N1(s0) (variant c)."""

    what = "the bishop-arbitrary frame"
    angle: float = setting(
        math.pi / 3, unit="rad", doc="N1(s0) = N(s0) rotated by this angle about T", check=FINITE
    )
    n1_0: list[float] | None = setting(
        None, doc="N1(s0) itself, orthogonal to T(s0) (instead of angle)", check=Vector(3)
    )


def make_frame(
    variant: str | Tagged,
    curve: Curve,
    *,
    s0: float | None = None,
    span: tuple[float, float] | None = None,
    **settings: Any,
) -> Frame:
    """Build the variant ``variant`` of :data:`FRAMES` on ``curve`` with its ``settings`` (or the
    variant chosen with its config, ``FRAMES.choose(name, ...)``).

    "serret-frenet" (1); "bishop-from-sf" (2, eq. 7 with θ(s0) = theta0); "bishop-sf-init" (3,
    N1(s0) = N(s0) and transport); "bishop-arbitrary" (4, N1(s0) = ``n1_0`` if given, else N(s0)
    rotated by ``angle`` rad about T). A variant that needs N(s0) where κ(s0) = 0 (a straight
    start) is refused with the way out (:func:`straight_start_error`).
    """
    chosen = FRAMES.choose(variant, **settings)
    kind, config, variant = FRAMES[chosen.kind], chosen.config, chosen.kind
    try:
        lap = lap_span(curve, _start_of(curve, s0, span))
        if lap is not None:  # a closed curve: one lap, read lap after lap
            return Periodic(kind.build(config, curve, lap[0], lap), lap[0])
        return kind.build(config, curve, s0, span)
    except ZeroCurvatureError as exc:
        start = _start_of(curve, s0, span)
        if variant == "serret-frenet" and abs(exc.s - start) > 1e-9:
            raise  # SF defined at the start, undefined further on: its own message says where
        raise straight_start_error(variant, curve, start, exc.kappa) from exc


#: The variants in the paper's order (curves 1-4).
FRAME_VARIANTS: tuple[str, ...]


def straight_start_error(
    variant: str, curve: Curve, s0: float, kappa: float
) -> InvalidParameterError:
    """The refusal of a frame that needs the normal N(s0) where the curvature vanishes, naming a
    Bishop frame that works there: variant "bishop-arbitrary" with an explicit N1(s0)."""
    t = curve(s0, 1)
    n1 = default_normal(curve, s0)
    return InvalidParameterError(
        f"the frame variant {variant!r} needs the normal N(s0), undefined at s0 = {s0:.4g} m where"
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


@FRAMES.register("serret-frenet", "Serret–Frenet [T N B] (eqs. 1-3; C3 and κ ≠ 0)")
def _serret_frenet(c: Config, curve: Curve, s0: float | None, span: Any) -> Frame:
    frame = SerretFrenet(curve)
    frame.at(_start_of(curve, s0, span))  # refuse a straight start now, not mid-run
    return frame


@FRAMES.register(
    "bishop-from-sf", "Bishop from Serret–Frenet by eq. (7) (variant a)", FromSerretFrenetConfig
)
def _bishop_from_sf(c: FromSerretFrenetConfig, curve: Curve, s0: float | None, span: Any) -> Frame:
    return Bishop.from_serret_frenet(curve, float(c.theta0), s0=s0, span=span)


@FRAMES.register("bishop-sf-init", "Bishop with N1(s0) = N(s0) (variant b)")
def _bishop_sf_init(c: Config, curve: Curve, s0: float | None, span: Any) -> Frame:
    return Bishop.initialised_as_serret_frenet(curve, s0=s0, span=span)


@FRAMES.register("bishop-arbitrary", "Bishop with an arbitrary N1(s0) (variant c)", ArbitraryConfig)
def _bishop_arbitrary(c: ArbitraryConfig, curve: Curve, s0: float | None, span: Any) -> Frame:
    if c.n1_0 is not None:
        return Bishop(curve, c.n1_0, s0=s0, span=span)
    return Bishop.with_angle(curve, float(c.angle), s0=s0, span=span)


FRAME_VARIANTS = tuple(FRAMES.names())
