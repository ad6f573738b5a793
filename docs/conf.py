"""Sphinx configuration of pathctl's documentation.

The scenario and command-line references are generated at build time from the code
(:mod:`pathctl.app.docgen`) into ``docs/_generated/``, so they cannot drift from what pathctl
accepts. Build with ``sphinx-build -W -b html docs docs/_build/html``.
"""

from __future__ import annotations

from pathlib import Path

from pathctl.app.docgen import cli_reference, scenario_reference

project = "pathctl"
author = "the pathctl developers"
extensions = [
    "myst_nb",  # MyST Markdown, and the notebooks of docs/notebooks/, executed at every build
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "_generated", "**.ipynb_checkpoints"]
nb_execution_mode = "force"  # every build runs every notebook: a notebook that breaks fails it
nb_execution_raise_on_error = True
nb_execution_timeout = 600
html_theme = "furo"
html_static_path = ["_static"]
html_title = "pathctl"
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": True}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
myst_heading_anchors = 3
suppress_warnings = ["myst.xref_missing"]

_generated = Path(__file__).parent / "_generated"
_generated.mkdir(exist_ok=True)
(_generated / "scenario.md").write_text(scenario_reference() + "\n")
(_generated / "cli.md").write_text(cli_reference() + "\n")


def _figures() -> None:
    """The paper's figures the concept pages show, drawn by ``pathctl reproduce`` (about 6 s)."""
    from pathctl.app.reproduce import reproduce_group

    out = _generated / "figures"
    for group in ("frames", "off-path"):
        reproduce_group(group, out, progress=False)


_figures()


def _escape_bars(app, what, name, obj, options, lines) -> None:
    """Docstrings write |x| for norms and absolute values; reST would read a substitution."""
    for i, line in enumerate(lines):
        if "|" in line and not line.lstrip().startswith(("+", "|=")):
            lines[i] = line.replace("|", "\\|")


def setup(app) -> None:
    app.connect("autodoc-process-docstring", _escape_bars)
