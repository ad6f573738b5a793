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
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Generic, TypeVar

import numpy as np

from pathctl.checks import (
    FINITE,
    NONNEGATIVE,
    POSITIVE,
    Check,
    Choice,
    Either,
    Flag,
    Gain,
    Matrix,
    Number,
    Points,
    SettingError,
    Text,
    Texts,
    Vector,
    check_value,
    either,
    plain,
)
from pathctl.exceptions import InvalidParameterError, UnknownNameError


class _Required:
    def __repr__(self) -> str:
        return "required"


#: The default of a setting that has none: it must be given.
REQUIRED: Any = _Required()


#: This module's own names (the checks are importable from here too, documented in
#: :mod:`pathctl.checks`).
__all__ = [
    "REQUIRED",
    "Config",
    "Kind",
    "NoSettings",
    "Registry",
    "Setting",
    "Tagged",
    "given",
    "setting",
]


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
        meta = cls.__dataclass_fields__[name].metadata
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


def given(value: Any, kind: type[C], name: str) -> C:
    """``value`` when it is a ``kind`` config, its defaults when None; otherwise a one-line
    refusal naming ``name`` and the type it takes."""
    if value is None:
        return kind()
    if not isinstance(value, kind):
        raise InvalidParameterError(
            f"{name} must be a {kind.__name__} or None, got {type(value).__name__}"
        )
    return value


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


@dataclass(frozen=True)
class Tagged:
    """A kind of a registry chosen by name, with its config: what a scenario's ``[frame] variant =
    "bishop-arbitrary"`` and that section's other keys make, and what :meth:`Registry.choose`
    gives in Python. :meth:`Registry.build` takes it whole."""

    kind: str
    config: Config

    def as_dict(self) -> dict[str, Any]:
        """The kind's settings by name (plain values)."""
        return self.config.as_dict()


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

    def __iter__(self) -> Iterator[Kind[T]]:
        return iter(self.kinds.values())

    def all_keys(self) -> set[str]:
        """Every setting any kind declares."""
        return {n for kind in self.kinds.values() for n in kind.key_names}

    def config(self, name: str, values: Mapping[str, Any] | None = None, where: str = "") -> Config:
        """The config of the kind ``name`` from ``values``."""
        return self[name].config.from_mapping(values or {}, where)

    def choose(self, name: str | Tagged | Config, **values: Any) -> Tagged:
        """The kind ``name`` with its config made from ``values`` (checked: a setting the kind does
        not declare is refused with the valid ones). ``name`` may also be a :class:`Tagged`
        (returned as it is) or a config instance whose class one kind alone uses."""
        if isinstance(name, Tagged):
            if values:
                raise InvalidParameterError("give either a chosen kind or settings, not both")
            self[name.kind]  # noqa: B018 - a kind of this registry, or the error naming them
            return name
        if isinstance(name, Config):
            if values:
                raise InvalidParameterError("give either a config or settings by keyword, not both")
            kinds = [k.name for k in self if type(name) is k.config]
            if len(kinds) != 1:
                raise InvalidParameterError(
                    f"a {type(name).__name__} does not name one {self.what}"
                    + (f" (it configures {', '.join(kinds)})" if kinds else "")
                    + f": give the name, one of {', '.join(self.names())}"
                )
            return Tagged(kinds[0], name)
        kind = self[name]
        return Tagged(kind.name, kind.config.from_mapping(values))

    def build(
        self, name: str | Tagged, *args: Any, config: Config | None = None, **values: Any
    ) -> T:
        """Build the kind ``name`` (or the :class:`Tagged` choice, config included) from ``config``
        or from settings given by keyword, passing ``args`` (what the extension point's builders
        take after the config)."""
        if isinstance(name, Tagged):
            if config is not None or values:
                raise InvalidParameterError("a chosen kind carries its config: give nothing else")
            config = name.config
            name = name.kind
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
