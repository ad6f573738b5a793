"""What a setting accepts: its type and range, and the one-line error when a value is refused.

Each :func:`~pathctl.config.setting` may carry a :class:`Check` (a number in a range, an integer, a
flag, a choice, a text, a vector, a matrix, a gain, waypoints, or one of several);
:func:`check_value` turns a value it refuses into a :class:`SettingError` that names the setting,
the value, what would be valid and what the setting means. The same descriptions fill the
scenario reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pathctl.exceptions import InvalidParameterError

# -- the checks ---------------------------------------------------------------------------------------


class Check:
    """Base of the checks: :meth:`problem` says what is wrong with a value, or None."""

    def problem(self, value: Any) -> str | None:  # pragma: no cover - abstract
        """What is wrong with ``value`` (a phrase after ``name = value``), or None if valid."""
        raise NotImplementedError

    def describe(self) -> str:  # pragma: no cover - abstract
        """What the check accepts, as a phrase ("a number > 0")."""
        raise NotImplementedError


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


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
        if not math.isfinite(value):
            return "is not finite"
        if self.integer and not float(value).is_integer():
            return "is not a whole number"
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
        return kind if self.integer else "a finite number"


#: A number > 0.
POSITIVE = Number(0.0, open_lo=True)
#: A number >= 0.
NONNEGATIVE = Number(0.0)
#: Any finite number.
FINITE = Number()


@dataclass(frozen=True)
class Flag(Check):
    """True or false."""

    def problem(self, value: Any) -> str | None:
        return None if isinstance(value, (bool, np.bool_)) else "is not true or false"

    def describe(self) -> str:
        return "true or false"


@dataclass(frozen=True)
class Choice(Check):
    """One of ``values`` (of the same type: 3 is not "3")."""

    values: tuple[Any, ...]

    def problem(self, value: Any) -> str | None:
        ok = any(value == v and type(value) is type(v) for v in self.values)
        return None if ok else "is not one of the choices"

    def describe(self) -> str:
        return "one of " + ", ".join(repr(v) if isinstance(v, str) else str(v) for v in self.values)


@dataclass(frozen=True)
class Text(Check):
    """A non-empty text."""

    def problem(self, value: Any) -> str | None:
        return None if isinstance(value, str) and value else "is not a non-empty text"

    def describe(self) -> str:
        return "a text"


@dataclass(frozen=True)
class Texts(Check):
    """A list of non-empty texts."""

    def problem(self, value: Any) -> str | None:
        ok = isinstance(value, list) and all(isinstance(v, str) and v for v in value)
        return None if ok else "is not a list of texts"

    def describe(self) -> str:
        return "a list of texts"


@dataclass(frozen=True)
class Vector(Check):
    """A list of finite numbers, of ``size`` entries when given; ``increasing`` for windows;
    ``positive``: each above 0 (per-joint limits)."""

    size: int | None = None
    increasing: bool = False
    positive: bool = False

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
        if self.positive and not all(v > 0 for v in value):
            return "has an entry that is not positive"
        return None

    def describe(self) -> str:
        n = f"a list of {self.size} numbers" if self.size is not None else "a list of numbers"
        n = n.replace("numbers", "positive numbers") if self.positive else n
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
class Matrix(Check):
    """A list of ``rows`` lists of ``cols`` finite numbers."""

    rows: int
    cols: int

    def problem(self, value: Any) -> str | None:
        ok = (
            isinstance(value, list)
            and len(value) == self.rows
            and all(Vector(self.cols).problem(r) is None for r in value)
        )
        return None if ok else f"is not a {self.rows} x {self.cols} matrix"

    def describe(self) -> str:
        return f"a {self.rows} x {self.cols} matrix (a list of {self.rows} rows)"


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
    """Any of ``options``."""

    options: tuple[Check, ...]

    def problem(self, value: Any) -> str | None:
        if any(c.problem(value) is None for c in self.options):
            return None
        return "is not valid"

    def describe(self) -> str:
        return ", or ".join(c.describe() for c in self.options)


def either(*checks: Check) -> Either:
    """A check that accepts what any of ``checks`` accepts."""
    return Either(tuple(checks))


def plain(value: Any) -> Any:
    """``value`` with numpy arrays and tuples turned into (nested) lists, numpy scalars into
    Python numbers: the form the checks read and a results file stores."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (tuple, list)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


# -- errors ----------------------------------------------------------------------------------------


class SettingError(InvalidParameterError):
    """A setting refused by its check. The message is ``template`` with ``{where}`` filled by
    :meth:`located`: empty from Python, ``"[control] "`` for a scenario section, say."""

    def __init__(self, template: str, where: str = "") -> None:
        self.template = template
        super().__init__(template.format(where=f"{where} " if where else ""))

    def located(self, where: str) -> SettingError:
        """The same error, its setting named as read from ``where``."""
        return SettingError(self.template, where)


def check_value(name: str, value: Any, check: Check | None, meaning: str = "") -> None:
    """Refuse ``value`` for the setting ``name`` unless ``check`` accepts it (None passes); the
    message ends with the setting's ``meaning`` when given."""
    if check is None or value is None:
        return
    value = plain(value)
    problem = check.problem(value)
    if problem is not None:
        shown = repr(value)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        text = f"{name} = {shown} {problem}: give {check.describe()}"
        text += f" ({meaning})" if meaning else ""
        raise SettingError("{where}" + text.replace("{", "{{").replace("}", "}}"))
