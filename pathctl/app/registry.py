"""Registries of the named kinds a scenario chooses from, each declaring its own keys.

A scenario section that selects a kind — ``[path] type``, ``[frame] variant``, ``[pace] type``,
``[control] dynamic`` — accepts the section's common keys plus the keys that the chosen kind
declares, and nothing else: a helix refuses ``radius``. Each :class:`Key` says its default, unit
and meaning, which is what ``pathctl scenarios --keys`` prints and the docs' scenario reference is
generated from.

Extend pathctl by registering a kind::

    from pathctl.app.registry import PATHS, Key

    @PATHS.register("spiral", "an Archimedean spiral", Key("pitch", 0.1, "m", "rise per turn"))
    def _spiral(c):
        return MySpiral(c["pitch"])

after which ``type = "spiral"`` works in any scenario.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pathctl.app.types import check_key
from pathctl.exceptions import InvalidParameterError, UnknownNameError


class _Required:
    def __repr__(self) -> str:
        return "required"


#: The default of a key that has none: the scenario must give it.
REQUIRED: Any = _Required()


@dataclass(frozen=True)
class Key:
    """One scenario key: its name, default (:data:`REQUIRED` or None for optional), unit, meaning,
    and the check of its type and range (:mod:`pathctl.app.types`), made before anything is built."""

    name: str
    default: Any
    unit: str
    doc: str
    check: Any = None


@dataclass(frozen=True)
class Kind:
    """A named kind in a registry: its keys and the function that builds it from a section."""

    name: str
    doc: str
    keys: tuple[Key, ...]
    build: Callable[..., Any]

    @property
    def key_names(self) -> list[str]:
        return [k.name for k in self.keys]

    def defaults(self) -> dict[str, Any]:
        return {k.name: k.default for k in self.keys}


@dataclass
class Registry:
    """Kinds by name for one selector key of one section (``[path] type``, say)."""

    what: str
    section: str
    selector: str
    kinds: dict[str, Kind] = field(default_factory=dict)

    def register(self, name: str, doc: str, *keys: Key) -> Callable:
        """Decorator: register ``build`` as the kind ``name`` with ``keys``."""

        def decorate(build: Callable) -> Callable:
            self.kinds[name] = Kind(name, doc, tuple(keys), build)
            return build

        return decorate

    def names(self) -> list[str]:
        return list(self.kinds)

    def __getitem__(self, name: Any) -> Kind:
        if not isinstance(name, str) or name not in self.kinds:
            raise UnknownNameError(self.what, str(name), self.names())
        return self.kinds[name]

    def __contains__(self, name: Any) -> bool:
        return isinstance(name, str) and name in self.kinds

    def all_keys(self) -> set[str]:
        return {k.name for kind in self.kinds.values() for k in kind.keys}

    def check(self, given: dict[str, Any], common: dict[str, Key]) -> dict[str, Any]:
        """``given`` (a section) completed with defaults, after refusing keys that neither the
        section nor the chosen kind declares, and required keys left out."""
        kind = self[given.get(self.selector, common[self.selector].default)]
        own = kind.defaults()
        for key, value in given.items():
            if key in common or key in own:
                continue
            if value is None:  # a completed config of an older pathctl: an unset optional key
                continue
            valid = [*common, *own]
            raise UnknownNameError(
                f"key of [{self.section}] for {self.selector} = {kind.name!r}", key, valid
            )
        out = {k: v.default for k, v in common.items()}
        out.update(own)
        out.update({k: v for k, v in given.items() if k in common or k in own})
        keys = {**common, **{k.name: k for k in kind.keys}}
        for name, value in out.items():
            if value is not REQUIRED:
                check_key(f"[{self.section}] {name}", value, keys[name].check)
        missing = [k for k, v in out.items() if v is REQUIRED]
        if missing:
            raise InvalidParameterError(
                f"a {kind.name} {self.what} needs [{self.section}] {', '.join(missing)}"
                f" ({'; '.join(_describe(k) for k in kind.keys if k.name in missing)})"
            )
        return out


def _describe(key: Key) -> str:
    unit = f", {key.unit}" if key.unit else ""
    return f"{key.name}: {key.doc}{unit}"


#: ``[path] type``: the curve r(s). Builders take the completed section.
PATHS = Registry("path type", "path", "type")
#: ``[frame] variant``: the local frame. Builders take (section, curve, s0, span).
FRAMES = Registry("frame", "frame", "variant")
#: ``[pace] type``: s_d(t). Builders take (section, robot, curve, s0, q0) -> (pace, report).
PACES = Registry("pace type", "pace", "type")
#: ``[control] dynamic``: the dynamic law. Builders take (section, robot, q0) -> (law, a0 or None).
DYNAMICS = Registry("dynamic controller", "control", "dynamic")

REGISTRIES = {r.section: r for r in (PATHS, FRAMES, PACES, DYNAMICS)}
