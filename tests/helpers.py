"""What many tests share: the installed CLI run as a user runs it, and scenario files from dicts."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

#: The ``pathctl`` entry point installed beside this interpreter (what a user runs).
CLI = str(Path(sys.executable).parent / "pathctl")

#: Overrides that make the default scenario a run of minutes (to signal or kill it mid-run).
MINUTES_LONG = [
    "--set",
    "pace.sdot=0.001",
    "--set",
    "simulation.duration=3000",
    "--set",
    "simulation.rtol=1e-13",
    "--set",
    "simulation.atol=1e-15",
]


def wait_for(predicate: Callable[[], object], timeout: float = 60.0, every: float = 0.05) -> bool:
    """Whether ``predicate()`` became true within ``timeout`` s (polled every ``every`` s)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(every)
    return False


def run_cli(
    *args: str, cwd: Path | None = None, timeout: float = 300
) -> subprocess.CompletedProcess:
    """Run ``pathctl ARGS`` to its end; its output as text."""
    return subprocess.run([CLI, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout)


def start_cli(args: list[str], cwd: Path | None = None, **kw: Any) -> subprocess.Popen:
    """Start ``pathctl ARGS`` in the background, its output piped as text."""
    return subprocess.Popen(
        [CLI, *args], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw
    )


def assert_bad_input(done: subprocess.CompletedProcess, *fragments: str) -> None:
    """Exit status 2, no traceback, and one error line holding every fragment: ``pathctl: error:
    ...`` alone (besides one-line warnings), or argparse's ``pathctl CMD: error: ...`` under its
    usage lines."""
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert "Traceback" not in done.stderr, done.stderr
    lines = [x for x in done.stderr.strip().splitlines() if not x.startswith("pathctl: warning: ")]
    last = lines[-1] if lines else ""
    if last.startswith("pathctl: error: "):
        assert len(lines) == 1, done.stderr
    else:
        assert lines[0].startswith("usage: pathctl") and ": error: " in last, done.stderr
    for fragment in fragments:
        assert fragment in last, (fragment, last)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)


def toml(**sections: dict[str, Any] | Any) -> str:
    """A scenario's TOML text: top-level keys first (``extends``, ``name``), then one table per
    dict (``robot={"name": "ur3"}`` gives ``[robot]`` / ``name = "ur3"``)."""
    top = [f"{k} = {_toml_value(v)}" for k, v in sections.items() if not isinstance(v, dict)]
    out = [*top, ""] if top else []
    for name, table in sections.items():
        if isinstance(table, dict):
            out += [f"[{name}]", *(f"{k} = {_toml_value(v)}" for k, v in table.items()), ""]
    return "\n".join(out)


def write_scenario(file: Path, /, **sections: dict[str, Any] | Any) -> Path:
    """Write :func:`toml` of ``sections`` to ``file`` (folders made); returns ``file``."""
    file.parent.mkdir(parents=True, exist_ok=True)
    file.write_text(toml(**sections))
    return file
