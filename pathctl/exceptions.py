"""One exception hierarchy for pathctl.

Every error raised on purpose by pathctl derives from :class:`PathctlError`, and its message says
what was wrong and what would be valid. The subclasses also derive from the matching built-in
exception (``ValueError``, ``KeyError``...), so generic handlers keep working.
"""

from __future__ import annotations

import unicodedata


class PathctlError(Exception):
    """Base class of every error pathctl raises on purpose."""


class InvalidParameterError(PathctlError, ValueError):
    """A constructor or function argument has a value outside its valid set."""


class DomainError(PathctlError, ValueError):
    """A curve parameter s is not finite or lies outside the curve's domain."""


class SmoothnessError(PathctlError, ValueError):
    """A curve is not smooth enough for the frame asked of it (Table 1: SF needs C3, Bishop C2)."""


class ZeroCurvatureError(PathctlError, ValueError):
    """The Serret–Frenet frame is undefined where the curvature vanishes (eq. 1b)."""

    def __init__(self, s: float, kappa: float, tol: float) -> None:
        self.s = float(s)
        self.kappa = float(kappa)
        super().__init__(
            f"Serret–Frenet frame undefined at s = {self.s:.9g} m: curvature κ = {self.kappa:.3g} 1/m"
            f" is below the threshold {tol:.3g} 1/m (eq. 1b divides by κ). Use a Bishop frame,"
            " which is defined where κ = 0."
        )


class ProjectionError(PathctlError, ValueError):
    """The orthogonal projection of a point on a curve does not exist or was not found."""


class UnknownNameError(PathctlError, KeyError):
    """A name (frame, formulation, robot, link...) is not among the valid ones."""

    def __init__(self, kind: str, name: str, valid: list[str] | tuple[str, ...]) -> None:
        self.kind = kind
        self.name = name
        self.valid = list(valid)
        super().__init__(f"unknown {kind} {name!r}; valid: {', '.join(map(str, valid))}")

    def __str__(self) -> str:  # KeyError would otherwise print the repr of the message
        return str(self.args[0])


class RobotModelError(PathctlError, ValueError):
    """A robot description cannot be used: missing or malformed URDF, floating base, mimic joints,
    too few degrees of freedom for a 3-D path."""


class DivergedError(PathctlError):
    """The closed loop ran away (the virtual object's ṡ far beyond what the pace asks, or a
    non-finite command): a control loop stops here; a simulated run ends as ``"diverged"``."""

    status = "diverged"


def one_line(text: object) -> str:
    r"""``text`` as one printable line: line breaks, tabs and every other control or separator
    character shown as their escapes (``\n``, ``\x1b``, ``\u2028``), so that a name read
    from a file (an SVG id, an obstacle's name) cannot forge a second ``pathctl: error:`` line
    or move the terminal's cursor."""
    out = []
    for ch in str(text):
        if ch == " " or not unicodedata.category(ch).startswith(("C", "Z")):
            out.append(ch)
        else:
            out.append(repr(ch)[1:-1] if ch.isascii() else f"\\u{ord(ch):04x}")
    return "".join(out)


#: Lines a C++ library (coal, pinocchio, assimp) adds around its message: where it was raised.
_NATIVE_PLACE = ("From file:", "in function:", "at line:")


def native_message(exc: BaseException) -> str:
    """What a C++ library's exception says, without the source file, function and line it
    prepends, its lines joined by "; " (coal's loader raises six lines for a broken mesh); any
    other exception's text as it is."""
    lines = [line.strip() for line in str(exc).splitlines()]
    if not any(line.startswith(_NATIVE_PLACE) for line in lines):
        return str(exc) or type(exc).__name__
    kept = [line.removeprefix("message:").strip() for line in lines if line]
    kept = [line for line in kept if not line.startswith(_NATIVE_PLACE)]
    return "; ".join(kept) or type(exc).__name__
