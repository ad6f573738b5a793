"""The documentation: it builds with warnings as errors, and its references come from the code."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from pathctl.app.cli import build_parser
from pathctl.app.docgen import cli_reference, scenario_reference
from pathctl.app.schema import SECTIONS

DOCS = Path(__file__).resolve().parent.parent / "docs"


def test_scenario_reference_lists_every_key_and_kind():
    text = scenario_reference()
    for name, section in SECTIONS.items():
        assert f"## [{name}]" in text
        for key in section.fixed():
            assert f"| `{key.name}` |" in text
        for kind in section.registry or ():
            assert f'### {section.registry.selector} = "{kind.name}"' in text
            for key in kind.config.settings():
                assert f"| `{key.name}` |" in text
    assert "a number > 0" in text  # the accepted values come from the keys' checks


def test_cli_reference_lists_every_command_and_option():
    text = cli_reference()
    parser = build_parser()
    sub = next(a for a in parser._actions if hasattr(a, "choices") and a.choices)
    for name, command in sub.choices.items():
        assert f"## pathctl {name}" in text
        for action in command._actions:
            for flag in action.option_strings:
                if flag not in ("-h", "--help"):
                    assert flag in text


def test_docs_build_with_warnings_as_errors(tmp_path):
    """The [test] extra installs the docs' tools, so this runs after the README's install; the
    build executes the notebooks, so a notebook that breaks fails it."""
    sphinx = shutil.which("sphinx-build") or str(Path(sys.executable).with_name("sphinx-build"))
    done = subprocess.run(
        [sphinx, "-W", "-q", "-b", "html", str(DOCS), str(tmp_path / "html")],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    page = (tmp_path / "html" / "reference" / "scenario.html").read_text()
    assert "bandwidth" in page and "check_reach" in page
    for name, printed in (
        ("paper", "|e_xi(30 s)| = "),
        ("own-robot", "guidance frame: tip (suggested: tip)"),
        ("own-loop", "|e_xi(10 s)| = "),
    ):  # each notebook ran: its printed output is on its page
        notebook = (tmp_path / "html" / "notebooks" / f"{name}.html").read_text()
        assert printed in notebook.replace("&lt;", "<").replace("&gt;", ">"), name
