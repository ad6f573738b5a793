"""The package as the field's best ship theirs: a version, a license, a citation, a changelog, and a
wheel that holds every file pathctl reads at run time."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
from pathlib import Path

import yaml

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

import pathctl
from tests.helpers import run_cli

ROOT = Path(__file__).resolve().parent.parent


def test_one_version_everywhere():
    done = run_cli("--version")
    assert done.returncode == 0
    assert done.stdout.strip() == f"pathctl {pathctl.__version__}"
    assert importlib.metadata.version("pathctl") == pathctl.__version__
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert "version" not in project and "version" in project["dynamic"]


def test_license_citation_and_changelog():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["version"] == pathctl.__version__
    paper = cff["references"][0]
    assert {a["family-names"] for a in paper["authors"]} == {"Dyba", "Mazur"}
    assert "orthogonal singularities" in paper["title"]
    assert "## [Unreleased]" in (ROOT / "CHANGELOG.md").read_text()


def test_the_wheel_holds_the_robots_scenarios_templates_and_py_typed(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp_path), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    (wheel,) = tmp_path.glob("pathctl-*.whl")
    check = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "check_wheel.py"), str(wheel)],
        capture_output=True,
        text=True,
    )
    assert check.returncode == 0, check.stderr
