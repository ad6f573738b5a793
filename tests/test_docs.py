"""The documentation: it builds with warnings as errors, and its references come from the code."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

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


@pytest.mark.skipif(
    shutil.which("sphinx-build") is None
    and not Path(sys.executable).with_name("sphinx-build").exists(),
    reason="sphinx not installed ([docs])",
)
def test_docs_build_with_warnings_as_errors(tmp_path):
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
