"""What a scenario key accepts: its type and range, checked before anything is built.

Each :class:`~pathctl.app.registry.Key` may carry a check — a number in a range, an integer, a
flag, a choice, a text, a vector of numbers, a gain (scalar, per joint or matrix), waypoints, or
one of several — and :func:`check_key` turns a value it refuses into one line that names the key,
the value and what would be valid. The same descriptions fill the scenario reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pathctl.exceptions import InvalidParameterError


class Check:
    """Base of the checks: :meth:`problem` says what is wrong with a value, or None."""

    def problem(self, value: Any) -> str | None:  # pragma: no cover - abstract
        raise NotImplementedError

    def describe(self) -> str:  # pragma: no cover - abstract
        raise NotImplementedError


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@dataclass(frozen=True)
class Number(Check):
    """A finite real number in [lo, hi]; ``open_lo`` / ``open_hi`` exclude the bound."""

    lo: float | None = None
    hi: float | None = None
    open_lo: bool = False
    open_hi: bool = False
    integer: bool = False

    def problem(self, value: Any) -> str | None:
        if not _is_number(value):
            return "is not a number"
        if self.integer and not (isinstance(value, int) or float(value).is_integer()):
            return "is not a whole number"
        if not math.isfinite(value):
            return "is not finite"
        if self.lo is not None and (value < self.lo or (self.open_lo and value == self.lo)):
            return "is out of range"
        if self.hi is not None and (value > self.hi or (self.open_hi and value == self.hi)):
            return "is out of range"
        return None

    def describe(self) -> str:
        kind = "a whole number" if self.integer else "a number"
        if self.lo is not None and self.hi is not None:
            a = "(" if self.open_lo else "["
            b = ")" if self.open_hi else "]"
            return f"{kind} in {a}{self.lo:g}, {self.hi:g}{b}"
        if self.lo is not None:
            return f"{kind} {'>' if self.open_lo else '>='} {self.lo:g}"
        if self.hi is not None:
            return f"{kind} {'<' if self.open_hi else '<='} {self.hi:g}"
        return f"a finite {kind.split(' ', 1)[1]}" if not self.integer else kind


POSITIVE = Number(0.0, open_lo=True)
NONNEGATIVE = Number(0.0)
FINITE = Number()


@dataclass(frozen=True)
class Flag(Check):
    def problem(self, value: Any) -> str | None:
        return None if isinstance(value, bool) else "is not true or false"

    def describe(self) -> str:
        return "true or false"


@dataclass(frozen=True)
class Choice(Check):
    values: tuple[Any, ...]

    def problem(self, value: Any) -> str | None:
        ok = any(value == v and type(value) is type(v) for v in self.values)
        return None if ok else "is not one of the choices"

    def describe(self) -> str:
        return "one of " + ", ".join(repr(v) if isinstance(v, str) else str(v) for v in self.values)


@dataclass(frozen=True)
class Text(Check):
    def problem(self, value: Any) -> str | None:
        return None if isinstance(value, str) and value else "is not a non-empty text"

    def describe(self) -> str:
        return "a text"


@dataclass(frozen=True)
class Texts(Check):
    def problem(self, value: Any) -> str | None:
        ok = isinstance(value, list) and all(isinstance(v, str) and v for v in value)
        return None if ok else "is not a list of texts"

    def describe(self) -> str:
        return "a list of texts"


@dataclass(frozen=True)
class Vector(Check):
    """A list of finite numbers, of ``size`` entries when given; ``increasing`` for windows."""

    size: int | None = None
    increasing: bool = False

    def problem(self, value: Any) -> str | None:
        if not isinstance(value, list) or not all(_is_number(v) for v in value):
            return "is not a list of numbers"
        if not all(math.isfinite(v) for v in value):
            return "has an entry that is not finite"
        if self.size is not None and len(value) != self.size:
            return f"has {len(value)} entries"
        if not value:
            return "is empty"
        if self.increasing and any(b <= a for a, b in zip(value, value[1:], strict=False)):
            return "is not increasing"
        return None

    def describe(self) -> str:
        n = f"a list of {self.size} numbers" if self.size is not None else "a list of numbers"
        return n + (", increasing" if self.increasing else "")


@dataclass(frozen=True)
class Gain(Check):
    """A gain: a positive number, a list (the diagonal) or a list of lists (a matrix)."""

    def problem(self, value: Any) -> str | None:
        if _is_number(value):
            return None if math.isfinite(value) and value > 0 else "is not a positive finite number"
        if isinstance(value, list) and value and all(_is_number(v) for v in value):
            return None if all(math.isfinite(v) for v in value) else "has an entry not finite"
        if (
            isinstance(value, list)
            and value
            and all(isinstance(r, list) and r and all(_is_number(v) for v in r) for r in value)
        ):
            ok = all(math.isfinite(v) for r in value for v in r)
            return None if ok else "has an entry not finite"
        return "is not a gain"

    def describe(self) -> str:
        return "a positive number, a list (diagonal) or a list of lists (matrix)"


@dataclass(frozen=True)
class Points(Check):
    """Waypoints: a list of [x, y, z], or the name of a data file."""

    def problem(self, value: Any) -> str | None:
        if isinstance(value, str) and value:
            return None
        if isinstance(value, list) and all(Vector(3).problem(p) is None for p in value):
            return None
        return "is neither a list of [x, y, z] points nor a file name"

    def describe(self) -> str:
        return "[[x, y, z], ...] or a data file (.csv, .txt, .npy)"


@dataclass(frozen=True)
class Either(Check):
    options: tuple[Check, ...]

    def problem(self, value: Any) -> str | None:
        if any(c.problem(value) is None for c in self.options):
            return None
        return "is not valid"

    def describe(self) -> str:
        return ", or ".join(c.describe() for c in self.options)


def either(*checks: Check) -> Either:
    return Either(tuple(checks))


def check_key(where: str, value: Any, check: Check | None) -> None:
    """Refuse ``value`` for the key ``where`` (``[section] key``) unless ``check`` accepts it."""
    if check is None or value is None:
        return
    problem = check.problem(value)
    if problem is not None:
        shown = repr(value)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        raise InvalidParameterError(f"{where} = {shown} {problem}: give {check.describe()}")
