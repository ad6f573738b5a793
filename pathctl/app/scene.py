"""The scene a results file names: the robot and the path it was computed on, read from its
recorded scenario (or named by the user for a run made from Python), and the viewer's two outputs
on it (:func:`write_html`, :func:`serve`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError, PathctlError
from pathctl.paths import Curve
from pathctl.robot import Robot
from pathctl.sim import Results
from pathctl.viz import viewer


def robot_for(results: Results, robot: str | None = None, frame: str | None = None) -> Robot:
    """The robot a results file was computed with: from its scenario (checked against ``robot``
    when given), or, for results without one (a run made from Python), ``robot`` itself: a URDF
    path, a shipped name or an example-robot-data name, with its guidance ``frame``."""
    meta = results.meta
    if "scenario" in meta and robot is None:
        model = Scenario(meta["scenario"]).make_robot()
        recorded_sha = meta.get("urdf_sha256")
        if recorded_sha and model.urdf_sha256 not in (None, recorded_sha):
            raise InvalidParameterError(
                f"the results were computed on a URDF with SHA-256 {str(recorded_sha)[:12]}...,"
                f" but {model.urdf} now has {str(model.urdf_sha256)[:12]}... (edited, or another"
                " file): give the URDF the run was made with, --robot PATH"
            )
    elif "scenario" in meta:
        recorded = str(meta.get("robot"))
        if robot != recorded and Path(str(robot)).stem != recorded and robot != meta.get("urdf"):
            raise InvalidParameterError(
                f"the results were computed with robot {recorded!r}, not {robot!r}; view them with"
                f" --robot {recorded} (or without --robot)"
            )
        model = Scenario(meta["scenario"]).make_robot()
    elif robot is None:
        raise PathctlError(
            "this results file has no scenario in its metadata (a run made from Python): name its"
            " robot with --robot NAME_OR_URDF (and --frame F for its guidance frame)"
        )
    else:
        model = Robot.load(robot, frame or meta.get("guidance_frame"))
    if results["q"].shape[1] != model.nq:
        raise InvalidParameterError(
            f"the results hold configurations of size {results['q'].shape[1]}, but {model.name}"
            f" has nq = {model.nq}"
        )
    names = meta.get("joint_names")
    if names is not None and list(names) != model.joint_names:
        raise InvalidParameterError(
            f"the results name the joints {', '.join(map(repr, names[:8]))}, but {model.name}'s"
            f" are {', '.join(map(repr, model.joint_names[:8]))}: give the robot the run was"
            " made with, --robot NAME_OR_URDF"
        )
    return model


def scene_for(
    results: Results, robot: str | None = None, frame: str | None = None
) -> tuple[Robot, Curve | None]:
    """(robot, path) of a results file: :func:`robot_for`, and the recorded scenario's path."""
    model = robot_for(results, robot, frame)
    curve = Scenario(results.meta["scenario"]).make_curve() if "scenario" in results.meta else None
    return model, curve


def write_html(
    results: Results,
    path: str | Path,
    *,
    robot: str | None = None,
    frame: str | None = None,
    **options: Any,
) -> Path:
    """:func:`pathctl.viz.viewer.write_html` on the scene of ``results`` (:func:`scene_for`)."""
    return viewer.write_html(results, path, *scene_for(results, robot, frame), **options)


def serve(
    results: Results, *, robot: str | None = None, frame: str | None = None, **options: Any
) -> None:
    """:func:`pathctl.viz.viewer.serve` on the scene of ``results`` (:func:`scene_for`)."""
    viewer.serve(results, *scene_for(results, robot, frame), **options)
