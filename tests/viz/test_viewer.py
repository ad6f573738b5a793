"""The meshcat playback: a self-contained HTML page rendered by a real headless Chromium, and the
live viewer served on loopback and shut down."""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from pathctl.app.cli import main
from pathctl.app.scenario import Scenario
from pathctl.app.scene import write_html
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import Helix
from pathctl.sim.results import Results

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def rtr_run(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("view") / "results.npz"
    Scenario.load("default", ["simulation.duration=3.0"]).run().save(path)
    return path


@pytest.fixture(scope="module")
def rtr_html(rtr_run) -> Path:
    return write_html(Results.load(rtr_run), rtr_run.with_name("animation.html"))


def screenshot(page: Path, out: Path, virtual_ms: int) -> np.ndarray:
    """Render ``page`` in headless Chromium after ``virtual_ms`` of virtual time; the RGB array."""
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("CI must install Debian's chromium for the browser tests (.ci/run)")
        pytest.skip("no chromium on this machine: `apt-get install chromium` to run browser tests")
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                CHROMIUM,
                "--headless",
                "--no-sandbox",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                f"--user-data-dir={profile}",
                "--enable-unsafe-swiftshader",
                "--use-angle=swiftshader",
                "--window-size=800,600",
                f"--virtual-time-budget={virtual_ms}",
                f"--screenshot={out}",
                page.resolve().as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=120,
        )
    return imread(out)[:, :, :3]


def test_html_is_self_contained(rtr_html):
    text = rtr_html.read_text()
    assert rtr_html.stat().st_size > 500_000  # the three.js bundle is inlined
    assert not re.search(r"<script[^>]*\bsrc\s*=", text, re.IGNORECASE)  # nothing fetched


def test_browser_renders_the_animation(rtr_html, tmp_path):
    early = screenshot(rtr_html, tmp_path / "early.png", 500)
    late = screenshot(rtr_html, tmp_path / "late.png", 2500)
    # The WebGL canvas shows a scene, not a blank page: many colours, not one.
    for img in (early, late):
        colours = np.unique((img.reshape(-1, 3) * 255).astype(int), axis=0)
        assert len(colours) > 200
        assert img.std() > 0.05
    # The arm moves between the two instants.
    changed = np.abs(early - late).max(axis=2) > 0.05
    assert changed.mean() > 0.001


def test_panda_meshes_display(tmp_path):
    res = Scenario.load("panda-helix", ["simulation.duration=0.5"]).run()
    page = write_html(res, tmp_path / "panda.html")
    assert page.stat().st_size > 2_000_000  # panda's meshes are inlined
    img = screenshot(page, tmp_path / "panda.png", 500)
    assert len(np.unique((img.reshape(-1, 3) * 255).astype(int), axis=0)) > 200


def test_wrong_robot_is_refused(rtr_run, capsys):
    with pytest.raises(InvalidParameterError, match="computed with robot 'rtr'"):
        write_html(Results.load(rtr_run), rtr_run.with_name("x.html"), robot="panda")
    assert main(["view", str(rtr_run), "--robot", "panda", "--html", "x.html"]) == 2
    assert "--robot rtr" in capsys.readouterr().err


def _port_open(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex(("127.0.0.1", port)) == 0


def test_view_serves_on_loopback_and_stops(rtr_run):
    # Hold meshcat's default port so that the viewer has to find another one.
    blocker = socket.socket()
    try:
        blocker.bind(("127.0.0.1", 7000))
        blocker.listen(1)
        held = True
    except OSError:
        held = False  # busy already (another server): the same case, but it may free up meanwhile
    proc = subprocess.Popen(
        [sys.executable, "-m", "pathctl", "view", str(rtr_run), "--seconds", "60"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert "meshcat viewer at http://127.0.0.1:" in line, line + proc.stderr.read()
        url = line.split()[3]
        port = int(url.split(":")[2].split("/")[0])
        if held:
            assert port != 7000
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200 and b"MeshCat" in page.read()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
        assert not _port_open(port)  # the server went down with the command
    finally:
        if proc.poll() is None:
            proc.kill()
        if held:
            blocker.close()


def test_run_writes_the_playback(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "--set", "simulation.duration=1.0", "--no-plots", "--out", str(out)]) == 0
    assert (out / "animation.html").stat().st_size > 500_000


def test_frames_scene(tmp_path):
    assert main(["frames", "--s-max", "6", "--out", str(tmp_path)]) == 0
    img = screenshot(tmp_path / "frames.html", tmp_path / "frames.png", 1000)
    assert img.std() > 0.05


def test_pose_run_draws_the_tool_frame():
    from pathctl.app.scene import robot_for
    from pathctl.viz.viewer import build_playback, meshcat_server

    res = Scenario.load("ur5-helix-pose", ["simulation.duration=0.5"]).run()
    curve = Scenario(res.meta["scenario"]).make_curve()
    with meshcat_server() as vis:
        playback = build_playback(vis, res, robot_for(res), curve)
    assert playback.frames == 16
    assert {"/meshcat/tool", "/meshcat/frame", "/meshcat/point"} <= set(playback.nodes)
    plain = Scenario.load("default", ["simulation.duration=0.5"]).run()
    with meshcat_server() as vis:
        nodes = build_playback(vis, plain, robot_for(plain), Helix()).nodes
    assert "/meshcat/tool" not in nodes and "/meshcat/frame" in nodes


def test_keyframes_match_meshcat_per_frame_transforms(rtr_run):
    """The tracks written in bulk (quaternions by Shepperd's method) equal what meshcat's own
    ``set_transform`` per keyframe writes (its quaternion_from_matrix), up to the quaternion's sign."""
    import meshcat.transformations as tf
    import pinocchio as pin
    from meshcat.animation import Animation

    from pathctl.app.scene import scene_for
    from pathctl.viz.static import recording_visualizer
    from pathctl.viz.viewer import build_playback

    results = Results.load(rtr_run)
    robot, curve = scene_for(results, None)
    vis = recording_visualizer()
    playback = build_playback(vis, results, robot, curve, fps=10)
    anim = Animation(default_framerate=10)
    visual, data = robot.visual_model, robot.model.createData()
    vdata = pin.GeometryData(visual)
    t = results["t"]
    times = np.arange(0.0, t[-1] + 1e-9, 0.1)
    for k, tk in enumerate(times):
        i = min(int(np.searchsorted(t, tk)), len(t) - 1)
        pin.forwardKinematics(robot.model, data, results["q"][i])
        pin.updateGeometryPlacements(robot.model, data, visual, vdata)
        with anim.at_frame(vis, k) as frame:
            for obj in visual.geometryObjects:
                name = f"robot/visuals/{obj.name}"
                frame[name].set_transform(vdata.oMg[visual.getGeometryId(obj.name)].homogeneous)
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = results["S"][i], results["r"][i]
            frame["frame"].set_transform(T)
    ours = {path.lower(): clip for path, clip in playback.animation.clips.items()}
    assert len(times) == playback.frames
    for path, clip in anim.clips.items():
        mine = ours[path.lower()]
        for prop in ("position", "quaternion"):
            a = np.array(clip.tracks[prop].values)
            b = np.array(mine.tracks[prop].values)
            assert clip.tracks[prop].frames == mine.tracks[prop].frames
            if prop == "quaternion":
                b *= np.sign(np.sum(a * b, axis=1))[:, None]
                assert np.allclose(np.linalg.norm(a, axis=1), 1.0)
            np.testing.assert_allclose(b, a, atol=1e-12, err_msg=f"{path.lower()} {prop}")
    assert tf.quaternion_from_matrix(np.eye(4))[0] == 1.0  # (w, x, y, z) in meshcat's convention


def test_commands_are_packed_as_meshcat_packs_them(rtr_run):
    """msgpack's C packer (pathctl) and meshcat's umsgpack give the same bytes for every command
    of a scene: meshes, typed arrays (extensions), properties and the animation."""
    import umsgpack

    from pathctl.app.scene import scene_for
    from pathctl.viz.static import pack, recording_visualizer
    from pathctl.viz.viewer import build_playback

    results = Results.load(rtr_run)
    robot, curve = scene_for(results, None)
    vis = recording_visualizer()
    sent = []
    window_send = vis.window.send
    vis.window.send = lambda command: (sent.append(command.lower()), window_send(command))
    build_playback(vis, results, robot, curve)
    assert len(sent) == len(vis.window.commands) > 10
    assert any(isinstance(v, umsgpack.Ext) for c in sent for v in _leaves(c))  # typed arrays
    for lowered, ours in zip(sent, vis.window.commands, strict=True):
        assert ours == pack(lowered) == umsgpack.packb(lowered)


def _leaves(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _leaves(v)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            yield from _leaves(v)
    else:
        yield obj


def test_the_camera_is_aimed_at_the_arm_and_its_path():
    """The page opens on the scene, not on the world origin: the camera rig sits at the middle of
    the path, the trace and the arm's joints, and backs off enough to see all of them."""
    import msgpack

    from pathctl.app.scene import scene_for
    from pathctl.viz.static import recording_visualizer
    from pathctl.viz.viewer import _arm_points, build_playback

    res = Scenario.load("panda-helix", ["simulation.duration=0.5"]).run()
    robot, curve = scene_for(res)
    vis = recording_visualizer()
    build_playback(vis, res, robot, curve)
    sent = [msgpack.unpackb(c, raw=False) for c in vis.window.commands]
    rig = [c for c in sent if c.get("type") == "set_transform" and c["path"] == "/Cameras/default"]
    assert rig, "the camera rig was not placed"
    matrix = np.asarray(rig[-1]["matrix"], dtype=float).reshape(4, 4).T  # column-major
    pts = np.vstack([res["p"], _arm_points(robot, res["q"][::5])])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    assert np.all(matrix[:3, 3] > lo - 1e-6) and np.all(matrix[:3, 3] < hi + 1.0)
    assert np.linalg.norm(matrix[:3, 3]) > 0.1  # panda's scene is not centred on the origin
    eye = [c for c in sent if c.get("path") == "/Cameras/default/rotated/<object>"]
    assert np.linalg.norm(eye[-1]["value"]) >= 0.5 * np.linalg.norm(hi - lo)
