"""The scenario and command-line references, generated from what the code declares.

:func:`scenario_reference` walks :data:`pathctl.app.scenario.SECTIONS` and the registries of
:mod:`pathctl.app.registry` (every key's default, unit, meaning and accepted values), and
:func:`cli_reference` walks the argparse parser of :mod:`pathctl.app.cli`; the documentation is
built from their Markdown (and ``pathctl scenarios --keys`` prints the first), so neither can drift
from the code.
"""

from __future__ import annotations

import argparse
from typing import Any

from pathctl.app.registry import REGISTRIES, REQUIRED, Key


def _value(value: Any) -> str:
    if value is REQUIRED:
        return "**required**"
    if value is None:
        return "—"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    return f"`{value!r}`"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _key_table(keys: tuple[Key, ...] | list[Key]) -> list[str]:
    lines = ["| key | default | unit | accepts | meaning |", "| --- | --- | --- | --- | --- |"]
    for key in keys:
        accepts = key.check.describe() if key.check is not None else ""
        lines.append(
            f"| `{key.name}` | {_value(key.default)} | {_cell(key.unit)} | {_cell(accepts)} |"
            f" {_cell(key.doc)} |"
        )
    return lines


def scenario_reference() -> str:
    """Every section and key of a scenario file, as Markdown."""
    from pathctl.app.scenario import SECTIONS, TOP_LEVEL

    out = [
        "Top-level keys: " + ", ".join(f"`{k}`" for k in TOP_LEVEL) + " (`extends` names a shipped"
        " scenario or a file, relative to the scenario's own folder).",
        "",
    ]
    for section, keys in SECTIONS.items():
        out += [f"## [{section}]", "", *_key_table(keys), ""]
        registry = REGISTRIES.get(section)
        if registry is None:
            continue
        out += [
            f"`{registry.selector}` chooses the {registry.what}; each adds its own keys:",
            "",
        ]
        for kind in registry.kinds.values():
            out += [f'### {registry.selector} = "{kind.name}"', "", kind.doc + ".", ""]
            if kind.keys:
                out += [*_key_table(kind.keys), ""]
            else:
                out += ["No keys of its own.", ""]
    return "\n".join(out)


def _usage(parser: argparse.ArgumentParser) -> str:
    return " ".join(parser.format_usage().split())[len("usage: ") :]


def cli_reference() -> str:
    """Every command of ``pathctl`` with its arguments, as Markdown."""
    from pathctl.app.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = [parser.description or "", ""]
    for name, command in sub.choices.items():
        out += [f"## pathctl {name}", "", f"`{_usage(command)}`", "", command.description or "", ""]
        rows = ["| argument | meaning | default |", "| --- | --- | --- |"]
        for action in command._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            flag = ", ".join(action.option_strings) or action.dest
            default = action.default
            shown = "" if default in (None, False, [], argparse.SUPPRESS) else f"`{default}`"
            rows.append(f"| `{flag}` | {_cell(action.help or '')} | {shown} |")
        out += [*rows, ""]
    return "\n".join(out)
