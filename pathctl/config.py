"""Typed settings owned by the components that use them, and registries of named kinds.

Every component with settings (the kinematic law, each dynamic law, each pace, path and frame kind,
the follower's start, the simulation, each plant, the non-ideal effects) declares them once, as a
frozen dataclass derived from :class:`Config` whose fields are made by :func:`setting`: default,
unit, meaning and the :class:`Check` of its type and range. Building the dataclass runs the checks,
so a Python user and a scenario file get the same defaults and the same one-line errors; the
scenario schema, the scenario reference in the docs and ``pathctl scenarios --keys`` are read off
the same fields.

A :class:`Registry` holds the named kinds of one extension point (path types, frame variants,
paces, dynamic laws, plants), each with its config class and the function that builds it::

    from dataclasses import dataclass
    from pathctl.config import Config, setting, POSITIVE
    from pathctl.paths import PATHS

    @dataclass(frozen=True)
    class SpiralConfig(Config):
        pitch: float = setting(0.1, unit="m", doc="rise per turn", check=POSITIVE)

    @PATHS.register("spiral", "an Archimedean spiral", SpiralConfig)
    def _spiral(c: SpiralConfig):
        return MySpiral(c.pitch)

after which ``type = "spiral"`` works in any scenario and ``PATHS.build("spiral", pitch=0.2)`` in
Python.

Errors name the setting, the value and what would be valid. A config read from a file is told
where its values came from (``where``, ``"[control]"`` say) and its errors start with it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Generic, TypeVar

import numpy as np

from pathctl.exceptions import InvalidParameterError, UnknownNameError


class _Required:
    def __repr__(self) -> str:
        return "required"


#: The default of a setting that has none: it must be given.
REQUIRED: Any = _Required()


# -- checks ----------------------------------------------------------------------------------------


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


# -- configs ---------------------------------------------------------------------------------------


def setting(
    default: Any = REQUIRED, *, unit: str = "-", doc: str, check: Check | None = None
) -> Any:
    """A config field: its default (:data:`REQUIRED` if it has none), unit, meaning and check."""
    if isinstance(default, list):
        raise TypeError("a setting's default must be immutable: give a tuple")
    return field(default=default, metadata={"unit": unit, "doc": doc, "check": check})


@dataclass(frozen=True)
class Setting:
    """What a config declares of one field (read by the schema and the docs)."""

    name: str
    default: Any
    unit: str
    doc: str
    check: Check | None

    @property
    def meaning(self) -> str:
        """The doc and unit, as a message ends with them."""
        return self.doc + (f", {self.unit}" if self.unit != "-" else "")

    @property
    def required(self) -> bool:
        """Whether the setting has no default."""
        return self.default is REQUIRED


C = TypeVar("C", bound="Config")


@dataclass(frozen=True)
class Config:
    """Base of the typed configs: a frozen dataclass whose fields are :func:`setting` s.

    Construction checks every field (arrays and tuples are stored as lists, the form a results
    file keeps) and then :meth:`validate`, where a subclass checks fields against each other.
    """

    #: What the config configures, for messages ("a line path").
    what: ClassVar[str] = ""

    def __post_init__(self) -> None:
        missing = [s for s in self.settings() if getattr(self, s.name) is REQUIRED]
        if missing:
            names = ", ".join(s.name for s in missing)
            what = self.what or type(self).__name__
            details = "; ".join(f"{s.name}: {s.doc}, {s.unit}" for s in missing)
            esc = f"{what} needs \0{names} ({details})".replace("{", "{{").replace("}", "}}")
            raise SettingError(esc.replace("\0", "{where}"))
        for s in self.settings():
            value = getattr(self, s.name)
            check_value(s.name, value, s.check, s.meaning)
            if isinstance(value, (np.ndarray, tuple, np.generic)):
                object.__setattr__(self, s.name, plain(value))
        self.validate()

    def validate(self) -> None:
        """Checks between fields (raise :class:`SettingError`); none by default."""

    @classmethod
    def settings(cls) -> tuple[Setting, ...]:
        """The declared settings, in order."""
        out = []
        for f in dataclasses.fields(cls):
            meta = f.metadata
            default = f.default if f.default is not dataclasses.MISSING else REQUIRED
            out.append(
                Setting(
                    f.name, default, meta.get("unit", "-"), meta.get("doc", ""), meta.get("check")
                )
            )
        return tuple(out)

    @classmethod
    def check(cls, name: str, value: Any) -> Any:
        """Run the check of the setting ``name`` on ``value`` alone; returns ``value``."""
        meta = cls.__dataclass_fields__[name].metadata  # type: ignore[attr-defined]
        unit = meta.get("unit", "-")
        check_value(
            name,
            value,
            meta.get("check"),
            meta.get("doc", "") + (f", {unit}" if unit != "-" else ""),
        )
        return value

    @classmethod
    def names(cls) -> list[str]:
        """The settings' names."""
        return [f.name for f in dataclasses.fields(cls)]

    @classmethod
    def from_mapping(cls: type[C], values: Mapping[str, Any], where: str = "") -> C:
        """The config from ``values`` (every key a setting of this config), its errors located at
        ``where``; settings not given take their defaults."""
        names = cls.names()
        for key in values:
            if key not in names:
                label = f"key of {where}" if where else f"setting of {cls.what or cls.__name__}"
                raise UnknownNameError(label, key, names)
        try:
            return cls(**values)
        except SettingError as exc:
            raise exc.located(where) from None

    def as_dict(self) -> dict[str, Any]:
        """The settings by name (plain values)."""
        return {name: getattr(self, name) for name in self.names()}

    def replace(self: C, **changes: Any) -> C:
        """A copy with ``changes`` (checked again)."""
        unknown = [k for k in changes if k not in self.names()]
        if unknown:
            raise UnknownNameError(
                f"setting of {self.what or type(self).__name__}", unknown[0], self.names()
            )
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class NoSettings(Config):
    """The config of a kind that has no settings of its own."""


def split_settings(
    values: Mapping[str, Any], *configs: type[Config], where: str = ""
) -> list[dict[str, Any]]:
    """``values`` split among ``configs`` by setting name (one dict per config); a name that none of
    them declares is refused with every valid name."""
    parts: list[dict[str, Any]] = [{} for _ in configs]
    for key, value in values.items():
        for part, config in zip(parts, configs, strict=True):
            if key in config.names():
                part[key] = value
                break
        else:
            valid = [n for config in configs for n in config.names()]
            raise UnknownNameError(f"key of {where}" if where else "setting", key, valid)
    return parts


# -- registries ------------------------------------------------------------------------------------

T = TypeVar("T")


@dataclass(frozen=True)
class Kind(Generic[T]):
    """A named kind in a registry: its meaning, its config class, and its builder."""

    name: str
    doc: str
    config: type[Config]
    build: Callable[..., T]

    @property
    def key_names(self) -> list[str]:
        """The names of the kind's own settings."""
        return self.config.names()


class Registry(Generic[T]):
    """The named kinds of one extension point, chosen by ``selector`` (default ``default``).

    A kind's builder takes its config first, then what the extension point passes (a path
    kind's builder takes the config only; a pace's, the config, the robot, the path, s0 and q0:
    each registry's docstring says).
    """

    def __init__(self, what: str, selector: str, default: str) -> None:
        self.what = what
        self.selector = selector
        self.default = default
        self.kinds: dict[str, Kind[T]] = {}

    def register(
        self, name: str, doc: str, config: type[Config] = NoSettings
    ) -> Callable[[Callable[..., T]], Callable[..., T]]:
        """Decorator: register ``build`` as the kind ``name`` with ``config``'s settings."""

        def decorate(build: Callable[..., T]) -> Callable[..., T]:
            self.kinds[name] = Kind(name, doc, config, build)
            return build

        return decorate

    def names(self) -> list[str]:
        """The registered kinds' names."""
        return list(self.kinds)

    def __getitem__(self, name: Any) -> Kind[T]:
        if not isinstance(name, str) or name not in self.kinds:
            raise UnknownNameError(self.what, str(name), self.names())
        return self.kinds[name]

    def __contains__(self, name: Any) -> bool:
        return isinstance(name, str) and name in self.kinds

    def __iter__(self) -> Iterable[Kind[T]]:  # type: ignore[override]
        return iter(self.kinds.values())

    def all_keys(self) -> set[str]:
        """Every setting any kind declares."""
        return {n for kind in self.kinds.values() for n in kind.key_names}

    def config(self, name: str, values: Mapping[str, Any] | None = None, where: str = "") -> Config:
        """The config of the kind ``name`` from ``values``."""
        return self[name].config.from_mapping(values or {}, where)

    def build(self, name: str, *args: Any, config: Config | None = None, **values: Any) -> T:
        """Build the kind ``name`` from ``config`` or from settings given by keyword, passing
        ``args`` (what the extension point's builders take after the config)."""
        kind = self[name]
        if config is None:
            config = kind.config.from_mapping(values)
        elif values:
            raise InvalidParameterError("give either a config or settings by keyword, not both")
        elif not isinstance(config, kind.config):
            raise InvalidParameterError(
                f"the {self.what} {name!r} takes a {kind.config.__name__}, got"
                f" {type(config).__name__}"
            )
        return kind.build(config, *args)
