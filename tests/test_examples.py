"""Every script in examples/ runs as a user would run it, and reaches what its docstring says."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run(name: str, *args: str) -> str:
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    return out.stdout


def errors(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"\|e_xi(?:\(\d+ s\))?\| = ([0-9.e+-]+) m", text)]


def test_every_example_is_tested():
    tested = {"own_loop.py", "velocity_loop.py", "adaptive_mismatch.py", "avoid_obstacle.py"}
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


def test_own_loop_reaches_the_path_at_1khz():
    """The issue's bar: a user loop steps the RTR default scenario on an independent plant at
    1 kHz and brings |e_ξ| below 1e-4 m in 30 s."""
    (err,) = errors(run("own_loop.py"))
    assert err < 1e-4


@pytest.mark.parametrize("noise", ["1e-4"])
def test_own_loop_with_noise_and_saturation_stays_near(noise):
    (err,) = errors(run("own_loop.py", "--noise", noise, "--duration", "10"))
    assert err < 0.05


def test_velocity_loop_converges():
    (err,) = errors(run("velocity_loop.py"))
    assert err < 1e-4


def test_avoid_obstacle_keeps_the_margin_and_the_path():
    kept, blind = run("avoid_obstacle.py"), run("avoid_obstacle.py", "--no-avoid")
    closest = [
        float(re.search(r"closest approach = ([0-9.e+-]+) mm", t).group(1)) for t in (kept, blind)
    ]
    assert closest[0] >= 19.8 and closest[1] < 0.0  # unavoided, the forearm cuts the table
    assert errors(kept)[0] < 1e-4


def test_adaptive_law_beats_computed_torque_on_a_heavier_plant():
    text = run("adaptive_mismatch.py")
    plain, adaptive = errors(text)
    assert plain > 0.1 and adaptive < 1e-3
    assert float(re.search(r"a_hat = ([0-9.]+)", text).group(1)) == pytest.approx(1.2, abs=1e-3)


DOCS = EXAMPLES.parent / "docs"


def test_the_own_loop_tutorial_runs_as_printed(capsys):
    """The tutorial "The controller in your own loop" code, executed verbatim."""
    section = (DOCS / "tutorials" / "own-loop.md").read_text()
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(code.splitlines()) <= 20
    exec(compile(code, "own-loop.md", "exec"), {})
    assert float(capsys.readouterr().out) < 1e-4


def test_bring_your_own_robot_tutorial_as_printed(tmp_path):
    """The tutorial "Bring your own robot" followed verbatim in an empty folder: its URDF and
    scenario saved where it says, its commands run with the installed CLI; the run converges, stays
    inside the joint limits, and the replay is written."""
    section = (DOCS / "tutorials" / "own-robot.md").read_text()
    urdf = re.search(r"```xml\n(.*?)```", section, re.S).group(1)
    toml = re.search(r"```toml\n(.*?)```", section, re.S).group(1)
    commands = re.search(r"```bash\n(.*?)```", section, re.S).group(1).strip().splitlines()
    # the tutorial's URDF is the one the tests use as a robot no scenario ships
    assert urdf == (EXAMPLES.parent / "tests" / "data" / "arm4.urdf").read_text()
    (tmp_path / "my-arm").mkdir()
    (tmp_path / "my-arm" / "arm4.urdf").write_text(urdf)
    (tmp_path / "my-arm" / "circle.toml").write_text(toml)
    cli = Path(sys.executable).parent / "pathctl"
    outputs = []
    for line in commands:
        args = line.split()
        assert args[0] == "pathctl"
        done = subprocess.run(
            [str(cli), *args[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=600
        )
        assert done.returncode == 0, done.stderr
        outputs.append(done.stdout)
    final = float(re.search(r"\|e_xi\| final\s+([0-9.e+-]+) m", outputs[0]).group(1))
    assert final < 1e-6
    assert "joint limits      respected throughout" in outputs[0]
    out = tmp_path / "my-arm" / "out"
    for name in ("results.npz", "convergence.png", "joints.png", "path.png", "animation.html"):
        assert (out / name).stat().st_size > 0
    assert (out / "replay.html").stat().st_size > 10_000
    # the results name the URDF by absolute path and hash: viewable from any folder
    from pathctl.sim.results import Results

    meta = Results.load(out / "results.npz").meta
    assert meta["urdf"] == str((tmp_path / "my-arm" / "arm4.urdf").resolve())
    assert len(meta["urdf_sha256"]) == 64


@pytest.mark.parametrize("page", ["sweeps.md", "mujoco.md"])
def test_tutorial_code_runs_as_printed(page, tmp_path):
    """Every shell line and Python block of the tutorial, in order, in an empty folder."""
    text = (DOCS / "tutorials" / page).read_text()
    blocks = re.findall(r"```(bash|python)\n(.*?)```", text, re.S)
    assert blocks
    for kind, code in blocks:
        if kind == "bash":
            for line in code.strip().splitlines():
                done = subprocess.run(
                    line,
                    shell=True,
                    cwd=tmp_path,
                    capture_output=True,
                    text=True,
                    timeout=600,
                    env={
                        **os.environ,
                        "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}",
                    },
                )
                assert done.returncode == 0, (line, done.stderr)
        else:
            done = subprocess.run(
                [sys.executable, "-c", code],
                cwd=tmp_path,
                capture_output=True,
                text=True,
                timeout=600,
            )
            assert done.returncode == 0, done.stderr
            assert done.stdout.strip()
