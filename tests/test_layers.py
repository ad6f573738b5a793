"""The layers hold: nothing imports a higher layer (lazily or not), ``import pathctl.paths`` loads
neither Pinocchio nor the app layer, and nothing below the app speaks TOML."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "pathctl"

#: Lowest first: a module may import its own layer and those below it.
ORDER = [
    "exceptions",
    "checks",
    "config",
    "files",
    "interrupts",
    "paths",
    "frames",
    "robot",
    "control",
    "sim",
    "viz",
    "app",
]


def layer(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "pathctl" or len(parts) < 2:
        return None
    return parts[1] if parts[1] in ORDER else None


def upward_imports(root: Path) -> list[str]:
    """Every import, at any depth of a module, of a higher layer than the module's own."""
    found = []
    for path in sorted(root.rglob("*.py")):
        module = ".".join(("pathctl", *path.relative_to(root).with_suffix("").parts))
        own = layer(module)
        if own is None:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            else:
                continue
            for name in names:
                other = layer(name)
                if other and ORDER.index(other) > ORDER.index(own):
                    found.append(f"{path.relative_to(root)}:{node.lineno} imports {name}")
    return found


def test_no_module_imports_a_higher_layer():
    assert upward_imports(PACKAGE) == []


def test_the_check_finds_a_planted_upward_import(tmp_path):
    root = tmp_path / "pathctl"
    (root / "paths").mkdir(parents=True)
    (root / "paths" / "bad.py").write_text(
        "def f():\n    from pathctl.app.scenario import Scenario\n    return Scenario\n"
    )
    (root / "app").mkdir()
    (root / "app" / "fine.py").write_text("from pathctl.paths import Helix\n")
    assert upward_imports(root) == ["paths/bad.py:2 imports pathctl.app.scenario"]


def test_importing_paths_loads_no_pinocchio_and_no_app():
    code = (
        "import sys, pathctl.paths, pathctl.config\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'pinocchio'"
        " or m.startswith(('pathctl.app', 'pathctl.sim', 'pathctl.robot', 'mujoco'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def _messages(tree: ast.AST) -> list[tuple[int, str]]:
    """The text of every exception built in ``tree`` (raise X(...), or a call of a name ending in
    Error or Stop): its string constants and f-string parts."""
    out = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        name = func.id if isinstance(func, ast.Name) else getattr(func, "attr", "")
        if not name.endswith(("Error", "Stop")):
            continue
        for sub in ast.walk(node):
            if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
                out.append((sub.lineno, sub.value))
    return out


def test_no_message_below_the_app_names_a_scenario_section():
    """Errors below the app name settings as a Python user writes them ("Kk = ..."); the app adds
    the section ("[control] Kk = ...") when it reads a file."""
    from pathctl.app.schema import LISTS, SECTIONS

    sections = "|".join([*SECTIONS, *LISTS])  # every section a scenario has, read off the schema
    pattern = re.compile(rf"\[\[?({sections})\]\]?")
    hits = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.relative_to(PACKAGE).parts[0] == "app":
            continue
        for line, text in _messages(ast.parse(path.read_text(encoding="utf-8"))):
            if pattern.search(text):
                hits.append(f"{path.relative_to(PACKAGE)}:{line}: {text.strip()}")
    assert hits == []


def test_the_message_check_finds_a_planted_section():
    tree = ast.parse('raise ValueError(f"bad {x}: set [control] Kk")')
    assert [t for _, t in _messages(tree) if "[control] " in t] == [": set [control] Kk"]
