"""Meshcat playback of a run: the robot, the path, the moving local frame, the guidance point.

The scene holds the robot's URDF visuals (through Pinocchio's MeshcatVisualizer), the path as a 3-D
line, the local frame at the virtual object as a triad (T red, first normal blue, second normal
green, as in the paper's Fig. 18), the guidance point and its trace, and the projection segment
from p to r(s). Its motion is one meshcat animation, so the page's own controls play, pause, scrub
and loop it; keyframes are spaced so that playback runs at ``speed`` times real time.

:func:`write_html` saves the scene as one self-contained HTML file (no server, no network needed to
open it); :func:`serve` keeps a meshcat server on the loopback interface until interrupted. The
meshcat server is a subprocess bound to 127.0.0.1 (:mod:`pathctl.viz.meshcat_server`) and is always
shut down when the scene is no longer needed; the HTML file needs no server at all
(:mod:`pathctl.viz.static`).
"""

from __future__ import annotations

import contextlib
import io
import math
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import meshcat.geometry as g
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation, AnimationClip, AnimationTrack

from pathctl.exceptions import InvalidParameterError
from pathctl.files import write_text_atomic
from pathctl.frames import Frame
from pathctl.frames.orientation import rotation_to_quaternion
from pathctl.interrupts import received
from pathctl.paths import Curve, FloatArray
from pathctl.robot import Robot
from pathctl.sim.results import Results
from pathctl.viz.meshcat_server import start as start_server
from pathctl.viz.static import recording_visualizer, static_html

#: Colours of the triad, as in the paper's Fig. 18: T red, first normal blue, second normal green.
TRIAD_COLOURS = (0xD62728, 0x1F77B4, 0x2CA02C)


#: The most keyframes a playback may hold (a 30 fps hour).
MAX_KEYFRAMES = 108_000


@dataclass(frozen=True)
class Playback:
    """What :func:`build_playback` put in the scene: the keyframe count and the animated nodes."""

    frames: int
    nodes: list[str]
    #: The meshcat animation itself (its clips by node path, each with its tracks).
    animation: Animation | None = field(default=None, repr=False, compare=False)


@contextlib.contextmanager
def meshcat_server() -> Iterator[meshcat.Visualizer]:
    """A meshcat Visualizer connected to its own server (:mod:`pathctl.viz.meshcat_server`): both
    its sockets on 127.0.0.1, in its own process group, killed on exit whatever happens (errors,
    Ctrl-C, SIGTERM / SIGHUP through the CLI's handlers) and, on Linux, when pathctl dies."""
    server = start_server()
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        yield vis
    finally:
        server.stop()


def _rotations_from_x(u: FloatArray) -> FloatArray:
    """Rotations (m, 3, 3) whose first columns are the unit vectors u (m, 3)."""
    a = np.eye(3)[np.argmin(np.abs(u), axis=1)]
    y = np.cross(u, a)
    y /= np.linalg.norm(y, axis=1)[:, None]
    return np.stack([u, y, np.cross(u, y)], axis=-1)


def _animate(
    anim: Animation,
    node: meshcat.Visualizer,
    R: FloatArray,
    p: FloatArray,
    *,
    scale: FloatArray | None = None,
) -> None:
    """The clip of ``node`` over keyframes 0, 1, ...: rotations R (k, 3, 3) and positions p (k, 3)
    in world axes (m), and optionally a scale (k, 3), written as meshcat's position, quaternion
    (x, y, z, w) and scale tracks in one pass (what ``set_transform`` per keyframe would write)."""
    frames = list(range(len(p)))
    quat = rotation_to_quaternion(R)[:, [1, 2, 3, 0]]
    clip = AnimationClip(fps=anim.default_framerate)
    clip.tracks["position"] = AnimationTrack("position", "vector3", frames, p.tolist())
    clip.tracks["quaternion"] = AnimationTrack("quaternion", "quaternion", frames, quat.tolist())
    if scale is not None:
        clip.tracks["scale"] = AnimationTrack("scale", "vector3", list(frames), scale.tolist())
    anim.clips[node.path] = clip


def _homogeneous(R: FloatArray, p: FloatArray) -> FloatArray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def _arrow(vis: meshcat.Visualizer, length: float, radius: float, colour: int, axis: int) -> None:
    """A cylinder from the node's origin along its local ``axis`` (0 x, 1 y, 2 z)."""
    vis.set_object(g.Cylinder(length, radius), g.MeshLambertMaterial(color=colour))
    # meshcat cylinders lie along their local y axis, centred on the origin.
    R = {0: [[0, -1, 0], [1, 0, 0], [0, 0, 1]], 1: np.eye(3), 2: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]}
    offset = np.zeros(3)
    offset[axis] = length / 2
    vis.set_transform(_homogeneous(np.array(R[axis], dtype=float), offset))


def add_triad(vis: meshcat.Visualizer, length: float) -> None:
    """Three arrows along the node's x (T), y (first normal) and z (second normal) axes."""
    for axis, name in enumerate(("T", "M1", "M2")):
        _arrow(vis[name], length, length / 25, TRIAD_COLOURS[axis], axis)


def add_path(vis: meshcat.Visualizer, points: FloatArray, colour: int = 0x444444) -> None:
    """Draw the path through ``points`` (N x 3, m) as a line in ``vis``."""
    vis.set_object(g.Line(g.PointsGeometry(points.T), g.LineBasicMaterial(color=colour)))


def _path_points(curve: Curve, lo: float, hi: float, n: int = 1500) -> FloatArray:
    lo, hi = max(lo, curve.s_min), min(hi, curve.s_max)
    return curve(np.linspace(lo, hi, n))


def set_camera(vis: meshcat.Visualizer, points: FloatArray) -> None:
    """Aim the default camera at the middle of ``points`` (the path, the trace, the arm's joints)
    and back it off until they are all in view."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    d = max(0.5 * float(np.linalg.norm(hi - lo)), 0.3) * 1.7
    # the orbit controls turn about the camera rig's origin: move the rig to the scene's middle;
    # the camera's own position is in meshcat's y-up frame, (x, up, -y)
    vis["/Cameras/default"].set_transform(_homogeneous(np.eye(3), centre))
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.8 * d, 0.5 * d, 0.8 * d])


def _arm_points(robot: Robot, qs: FloatArray) -> FloatArray:
    """The joints' origins of ``robot`` at configurations ``qs`` (m), for the camera."""
    data = robot.model.createData()
    out = []
    for q in qs:
        pin.forwardKinematics(robot.model, data, q)
        out += [np.array(m.translation) for m in data.oMi]
    return np.array(out)


def build_playback(
    vis: meshcat.Visualizer,
    results: Results,
    robot: Robot,
    curve: Curve | None,
    *,
    speed: float = 1.0,
    fps: int = 30,
    loop: bool = True,
) -> Playback:
    """Fill ``vis`` with the scene of a run and its animation. The path is drawn from ``curve``
    (1 m beyond the arc lengths visited), or, without one, as the recorded points r(s(t))."""
    if not (math.isfinite(speed) and speed > 0):
        raise InvalidParameterError(f"speed must be a positive factor, got {speed!r}")
    from pinocchio.visualize import MeshcatVisualizer

    t, q = results["t"], results["q"]
    visual = robot.visual_model
    viz = MeshcatVisualizer(robot.model, pin.GeometryModel(), visual)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName="robot")
    s = results["s"]
    if curve is not None:
        pts = _path_points(curve, float(s.min()) - 1.0, float(s.max()) + 1.0)
    else:
        pts = results["r"]
    add_path(vis["path"], pts)
    add_path(vis["trace"], results["p"], colour=0xFF7F0E)
    size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    add_triad(vis["frame"], 0.12 * max(size, 0.3))
    pose = "R_tool" in results.arrays
    if pose:  # the tool frame beside the path frame: a smaller triad at the guidance point
        add_triad(vis["tool"], 0.08 * max(size, 0.3))
    vis["point"].set_object(g.Sphere(0.012 * max(size, 0.3)), g.MeshLambertMaterial(color=0xFF7F0E))
    _arrow(vis["projection"]["segment"], 1.0, 0.004 * max(size, 0.3), 0x9467BD, 0)
    arm = _arm_points(robot, q[:: max(1, len(q) // 20)])
    set_camera(vis, np.vstack([pts, results["p"], arm]))
    from pathctl.viz.obstacles import MARK, add_obstacles, closest_marks

    add_obstacles(vis, results.meta)

    data, vdata = robot.model.createData(), pin.GeometryData(visual)
    names = [viz.getViewerNodeName(obj, pin.GeometryType.VISUAL) for obj in visual.geometryObjects]
    if not (isinstance(fps, int) and fps > 0):
        raise InvalidParameterError(f"fps must be a positive whole number, got {fps!r}")
    frames = float(t[-1]) * fps / speed + 1
    if frames > MAX_KEYFRAMES:
        raise InvalidParameterError(
            f"a {t[-1]:g} s run at speed {speed:g} and {fps} fps needs {frames:.3g} keyframes (at most"
            f" {MAX_KEYFRAMES:,}); raise the speed or lower the fps"
        )
    times = np.arange(0.0, t[-1] + 1e-9, speed / fps)
    idx = np.minimum(np.searchsorted(t, times), len(t) - 1)
    # Placements of every visual at every keyframe: (rotation, position) arrays per node.
    gids = [visual.getGeometryId(obj.name) for obj in visual.geometryObjects]
    rot = np.empty((len(gids), len(times), 3, 3))
    pos = np.empty((len(gids), len(times), 3))
    for k, i in enumerate(idx):
        pin.forwardKinematics(robot.model, data, q[i])
        pin.updateGeometryPlacements(robot.model, data, visual, vdata)
        for j, gid in enumerate(gids):
            M = vdata.oMg[gid]
            rot[j, k], pos[j, k] = M.rotation, M.translation
    anim = Animation(default_framerate=fps)
    for j, name in enumerate(names):
        _animate(anim, vis[name], rot[j], pos[j])
    p, r = results["p"][idx], results["r"][idx]
    _animate(anim, vis["frame"], results["S"][idx], r)
    _animate(anim, vis["point"], np.broadcast_to(np.eye(3), (len(idx), 3, 3)), p)
    if pose:
        _animate(anim, vis["tool"], results["R_tool"][idx], p)
    gap = r - p
    length = np.linalg.norm(gap, axis=1)
    far = length > 1e-9
    R = np.broadcast_to(np.eye(3), (len(idx), 3, 3)).copy()
    R[far] = _rotations_from_x(gap[far] / length[far, None])
    scale = np.column_stack([np.maximum(length, 1e-6), np.ones((len(idx), 2))])
    _animate(anim, vis["projection"], R, p, scale=scale)
    marks = closest_marks(robot, results.meta, q[idx])
    if marks is not None:  # the closest pair under the margin: a red bar between its points
        _arrow(vis["closest"]["segment"], 1.0, 0.006 * max(size, 0.3), MARK, 0)
        span = marks[1] - marks[0]
        length = np.linalg.norm(span, axis=1)
        R = np.broadcast_to(np.eye(3), (len(idx), 3, 3)).copy()
        on = length > 1e-9
        R[on] = _rotations_from_x(span[on] / length[on, None])
        bar = np.column_stack(
            [np.maximum(length, 1e-6), np.where(on, 1.0, 1e-6), np.where(on, 1.0, 1e-6)]
        )
        _animate(anim, vis["closest"], R, marks[0], scale=bar)
    vis.set_animation(anim, play=True, repetitions=10_000 if loop else 1)
    return Playback(len(times), sorted(path.lower() for path in anim.clips), anim)


def write_html(
    results: Results,
    path: str | Path,
    model: Robot,
    curve: Curve | None = None,
    *,
    speed: float = 1.0,
    fps: int = 30,
) -> Path:
    """One self-contained HTML file with the scene of ``results`` (the arm ``model`` and the path
    ``curve``, when known) and its animation; it opens without a server."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    vis = recording_visualizer()
    build_playback(vis, results, model, curve, speed=speed, fps=fps)
    write_text_atomic(path, static_html(vis))
    return path


def serve(
    results: Results,
    model: Robot,
    curve: Curve | None = None,
    *,
    speed: float = 1.0,
    fps: int = 30,
    open_browser: bool = False,
    duration: float | None = None,
) -> None:
    """Serve the playback on 127.0.0.1 until Ctrl-C (or ``duration`` seconds); prints the URL."""
    with meshcat_server() as vis:
        playback = build_playback(vis, results, model, curve, speed=speed, fps=fps)
        hold(vis, f"{playback.frames} frames, {speed:g}x real time", open_browser, duration)


def hold(
    vis: meshcat.Visualizer, what: str, open_browser: bool = False, duration: float | None = None
) -> None:
    """Print the viewer's URL and keep its server up until Ctrl-C (or ``duration`` seconds)."""
    print(f"meshcat viewer at {vis.url()}  ({what}; Ctrl-C to stop)", flush=True)
    if open_browser:
        vis.open()
    try:
        end = math.inf if duration is None else time.monotonic() + duration
        while time.monotonic() < end:
            time.sleep(0.2)
    except KeyboardInterrupt:
        received()  # the viewer stops here (its server is stopped by the caller's clean-up)
        print("stopping the viewer", flush=True)


def frames_scene(
    vis: meshcat.Visualizer,
    frames: Mapping[str, Frame],
    s: FloatArray,
    *,
    spacing: float | None = None,
    triads: int = 24,
    fps: int = 30,
    speed: float = 1.0,
) -> None:
    """A path and its frames, no robot: one copy of the curve per frame, side by side, with fixed
    triads along it and one triad travelling along s (for Section 5.4's comparison)."""
    curve = next(iter(frames.values())).curve
    pts = curve(s)
    size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    spacing = 1.3 * size if spacing is None else spacing
    marks = np.linspace(s[0], s[-1], triads)
    anim = Animation(default_framerate=fps)
    times = np.arange(0.0, (s[-1] - s[0]) / (0.2 * speed) + 1e-9, 1.0 / fps)
    for k, (label, frame) in enumerate(frames.items()):
        node = vis["frames"][label.replace(" ", "_").replace("/", "-")]
        offset = np.array([0.0, k * spacing, 0.0])
        node.set_transform(_homogeneous(np.eye(3), offset))
        add_path(node["path"], pts)
        f = frame(marks)
        for j in range(triads):
            add_triad(node["triads"][str(j)], 0.08 * size)
            node["triads"][str(j)].set_transform(_homogeneous(f.S[j], f.r[j]))
        add_triad(node["moving"], 0.14 * size)
        for i, tk in enumerate(times):
            sk = min(s[0] + 0.2 * speed * tk, s[-1])
            fk = frame(sk)
            with anim.at_frame(vis, i) as af:
                af["frames"][label.replace(" ", "_").replace("/", "-")]["moving"].set_transform(
                    _homogeneous(fk.S, fk.r)
                )
    set_camera(vis, np.vstack([pts, pts + [0.0, (len(frames) - 1) * spacing, 0.0]]))
    vis.set_animation(anim, play=True, repetitions=10_000)
