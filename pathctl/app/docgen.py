"""The scenario and command-line references, generated from what the code declares.

:func:`scenario_reference` walks the sections of :mod:`pathctl.app.schema`, which the components'
own configs make, and the registries of the kinds they choose (every key's default, unit, meaning
and accepted values), and :func:`cli_reference` walks the argparse parser of :mod:`pathctl.app.cli`;
the documentation is built from their Markdown (and ``pathctl scenarios --keys`` prints the first),
so neither can drift from the code.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from typing import Any

from pathctl.config import REQUIRED, Setting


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


def _key_table(keys: Iterable[Setting]) -> list[str]:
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
    from pathctl.app.schema import RENAMED, SECTIONS, TOP_LEVEL

    out = [
        "Top-level keys: " + ", ".join(f"`{k}`" for k in TOP_LEVEL) + " (`extends` names a shipped"
        " scenario or a file, relative to the scenario's own folder).",
        "",
        "File references (`extends`, `[robot] name` and `package_dirs`, `[path] points` and"
        " `file`, `[collisions] srdf`, an obstacle's `mesh`) are relative to the scenario's own"
        " folder, and may leave it (`../shared/base.toml`, a ROS package beside the robot's"
        " folder): a scenario names files as a script does, so one written by someone else"
        " reads what it names (an absolute path too). Only regular files are read, and an"
        " error quotes at most 12 characters of a file's content (the G-code word it could"
        " not read), escaped, never a line of it.",
        "",
        "Keys renamed in this release, still read with a warning: "
        + ", ".join(f"`[{a}] {b}` → `[{c}] {d}`" for (a, b), (c, d) in RENAMED.items())
        + ".",
        "",
    ]
    for name, section in SECTIONS.items():
        out += [f"## [{name}]", "", *_key_table(section.fixed()), ""]
        registry = section.registry
        if registry is None:
            continue
        out += [f"`{registry.selector}` chooses the {registry.what}; each adds its own keys:", ""]
        for kind in registry:
            out += [f'### {registry.selector} = "{kind.name}"', "", kind.doc + ".", ""]
            settings = kind.config.settings()
            out += [*_key_table(settings), ""] if settings else ["No keys of its own.", ""]
    from pathctl.robot.obstacles import Obstacle

    out += [
        "## [[obstacles]]",
        "",
        "Each `[[obstacles]]` table is one obstacle fixed in the world"
        " (`pathctl.robot.obstacles.Obstacle` in Python, the same keys):",
        "",
        *_key_table(Obstacle.settings()),
        "",
    ]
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
