"""A robot's physics, checked at load: what Pinocchio accepts but no real arm can have.

urdfdom and Pinocchio read a URDF whose link has a negative mass, an inertia that no body can have
(not positive semi-definite, not finite), a joint axis of zero length, or a lower limit above the
upper one; urdfdom even replaces a NaN inertia by zero with a message on stderr. A run on such a
model fails much later with a message that blames a gain, the frame span or the integrator.
:func:`check_urdf` reads the file's own numbers and :func:`check_physics` the model's, and both name
the link or joint at fault.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from pathctl.arrays import FloatArray
from pathctl.exceptions import RobotModelError
from pathctl.files import read_xml

#: Relative slack on the inertia checks (eigenvalues, triangle inequality), for rounded URDFs.
INERTIA_TOL = 1e-6

#: Moving joints a URDF may have (humanoids have some 40; a 500-joint chain took 8 GB).
MAX_JOINTS = 100

_TENSOR = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _inertia_problem(mass: float, tensor: np.ndarray) -> str | None:
    if not math.isfinite(mass):
        return f"mass {mass}"
    if mass < 0:
        return f"negative mass {mass:g} kg"
    if not np.all(np.isfinite(tensor)):
        return "an inertia that is not finite"
    scale = max(float(np.abs(tensor).max()), 1e-300)
    eig = np.linalg.eigvalsh(0.5 * (tensor + tensor.T))
    if eig.min() < -INERTIA_TOL * scale:
        return (
            f"an inertia that is not positive semi-definite (eigenvalues {eig.round(12).tolist()})"
        )
    a, b, c = eig
    if a + b < c * (1 - INERTIA_TOL) - INERTIA_TOL * scale:
        return (
            "principal moments that break the triangle inequality (no body has them:"
            f" {a:.4g} + {b:.4g} < {c:.4g} kg·m²)"
        )
    return None


def _numbers(text: str | None, n: int, what: str) -> list[float]:
    try:
        values = [float(x) for x in (text or "").split()]
    except ValueError:
        raise RobotModelError(f"{what} = {text!r} is not {n} numbers") from None
    if len(values) != n:
        raise RobotModelError(f"{what} = {text!r} is not {n} numbers")
    return values


#: A primitive shape's sizes: (attribute, how many numbers)
_SHAPES = {"box": ("size", 3), "sphere": ("radius", 1), "cylinder": ("radius", 1)}


def _check_shape(path: str | Path, link: str, element: ET.Element) -> None:
    """Refuse a ``<collision>`` or ``<visual>`` primitive whose sizes are not positive finite
    numbers (urdfdom dropped a NaN box with twelve lines of errors, and the run then checked
    fewer pairs; a flat box stopped coal's hull with a QhullError)."""
    geometry = element.find("geometry")
    if geometry is None:
        return
    for shape, (key, n) in _SHAPES.items():
        for found in geometry.iter(shape):
            what = f"{path}: link {link!r} <{element.tag}> {shape} {key}"
            values = _numbers(found.get(key), n, what)
            if shape == "cylinder":
                values += _numbers(found.get("length"), 1, f"{what[: -len(key)]}length")
            if not all(math.isfinite(v) and v > 0 for v in values):
                raise RobotModelError(
                    f"{what} = {found.get(key)!r}"
                    + (f", length = {found.get('length')!r}" if shape == "cylinder" else "")
                    + " must be positive finite numbers (m)"
                )


def check_urdf(path: str | Path) -> None:
    """Refuse a URDF whose numbers no arm can have; the link or joint is named.

    Checked: each ``<inertial>`` (mass finite and >= 0; the inertia finite, positive
    semi-definite and obeying the triangle inequality), each ``<collision>`` and ``<visual>``
    box, sphere and cylinder (sizes positive and finite), each joint's ``<axis>`` (finite, not
    of zero length) and ``<limit>`` (finite, lower <= upper; velocity and effort >= 0).
    """
    try:
        root = read_xml(path)
    except (ET.ParseError, OSError) as exc:
        raise RobotModelError(f"{path} is not a valid URDF: {exc}") from exc
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = link.get("name", "?")
        mass_el, tensor_el = inertial.find("mass"), inertial.find("inertia")
        try:
            mass = float(mass_el.get("value", "0")) if mass_el is not None else 0.0
            values = (
                {k: float(tensor_el.get(k, "0")) for k in _TENSOR} if tensor_el is not None else {}
            )
        except ValueError as exc:
            raise RobotModelError(
                f"{path}: link {name!r} has an inertial that is not numbers"
            ) from exc
        v = {k: values.get(k, 0.0) for k in _TENSOR}
        tensor = np.array(
            [
                [v["ixx"], v["ixy"], v["ixz"]],
                [v["ixy"], v["iyy"], v["iyz"]],
                [v["ixz"], v["iyz"], v["izz"]],
            ]
        )
        problem = _inertia_problem(mass, tensor)
        if problem:
            raise RobotModelError(f"{path}: link {name!r} has {problem}; fix its <inertial>")
    for link in root.iter("link"):
        for element in (*link.iter("collision"), *link.iter("visual")):
            _check_shape(path, link.get("name", "?"), element)
    _check_tree(path, root)
    for joint in root.iter("joint"):
        name, kind = joint.get("name", "?"), joint.get("type", "")
        if kind in ("fixed", "floating"):
            continue
        axis = joint.find("axis")
        if axis is not None:
            xyz = _numbers(axis.get("xyz"), 3, f"{path}: joint {name!r} axis")
            if not all(math.isfinite(x) for x in xyz) or math.hypot(*xyz) < 1e-12:
                raise RobotModelError(
                    f"{path}: joint {name!r} has the axis {axis.get('xyz')!r}; give a direction"
                    ' of non-zero length, e.g. "0 0 1"'
                )
        limit = joint.find("limit")
        if limit is None:
            continue
        values = {}
        for key in ("lower", "upper", "velocity", "effort"):
            if limit.get(key) is not None:
                try:
                    values[key] = float(limit.get(key, ""))
                except ValueError:
                    raise RobotModelError(
                        f"{path}: joint {name!r} limit {key} = {limit.get(key)!r} is not a number"
                    ) from None
                if math.isnan(values[key]):
                    raise RobotModelError(f"{path}: joint {name!r} limit {key} is NaN")
        for key in ("velocity", "effort"):
            if values.get(key, 0.0) < 0:
                raise RobotModelError(
                    f"{path}: joint {name!r} has a negative {key} limit ({values[key]:g})"
                )
        if kind != "continuous" and values.get("lower", 0.0) > values.get("upper", 0.0):
            if "lower" in values or "upper" in values:
                raise RobotModelError(
                    f"{path}: joint {name!r} has lower = {values.get('lower', 0.0):g} above"
                    f" upper = {values.get('upper', 0.0):g}; swap them"
                )


def _check_tree(path: str | Path, root: ET.Element) -> None:
    """Refuse a URDF that is not a tree (a link that is the child of two joints: a kinematic
    loop), or that has more than :data:`MAX_JOINTS` moving joints."""
    parents: dict[str, str] = {}
    for joint in root.findall("joint"):  # the tree's (a <transmission> names joints too)
        child = joint.find("child")
        link = child.get("link", "") if child is not None else ""
        name = joint.get("name", "?")
        if link in parents:
            raise RobotModelError(
                f"{path}: link {link!r} is the child of two joints ({parents[link]!r} and"
                f" {name!r}), a kinematic loop, which URDF cannot hold: keep one of them (a"
                " closed chain is not modelled)"
            )
        parents[link] = name
    moving = sum(j.get("type") not in ("fixed", None) for j in root.findall("joint"))
    if moving > MAX_JOINTS:
        raise RobotModelError(
            f"{path} has {moving} moving joints, past the {MAX_JOINTS} pathctl models (its"
            " collision pairs grow as their square): lock or fix those the task does not use"
        )


def check_physics(model: pin.Model) -> None:
    """Refuse a Pinocchio model whose bodies or joints no arm can have (the body or joint named):
    a mass or inertia as in :func:`check_urdf`, a lower position limit above the upper one, a
    negative velocity or effort limit."""
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        problem = _inertia_problem(float(inertia.mass), np.asarray(inertia.inertia))
        if problem:
            raise RobotModelError(
                f"{model.name}: the body of joint {model.names[i]!r} has {problem}"
            )
        joint = model.joints[i]
        if joint.nq == 1:
            lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
            if lo > hi:
                raise RobotModelError(
                    f"{model.name}: joint {model.names[i]!r} has a lower limit {lo:g} above its"
                    f" upper limit {hi:g}"
                )
        for what, limits in (("velocity", model.velocityLimit), ("effort", model.effortLimit)):
            value = float(limits[joint.idx_v])
            if value < 0 or math.isnan(value):
                raise RobotModelError(
                    f"{model.name}: joint {model.names[i]!r} has a {what} limit of {value:g}"
                )


def check_model(model: pin.Model) -> None:
    """Refuse a model pathctl cannot control (a floating base, a joint of several degrees of
    freedom, fewer than 3 of them) or that no arm can be (:func:`check_physics`)."""
    kinds = [j.shortname() for j in model.joints[1:]]
    floating = [k for k in kinds if k in ("JointModelFreeFlyer", "JointModelPlanar")]
    if floating:
        raise RobotModelError(
            f"{model.name} has a floating base ({floating[0]}); pathctl controls fixed-base arms"
        )
    multi = [model.names[i] for i in range(1, model.njoints) if model.joints[i].nv != 1]
    if multi:
        raise RobotModelError(
            f"{model.name} has joints with more than one degree of freedom ({', '.join(multi)});"
            " pathctl handles revolute, continuous and prismatic joints"
        )
    if model.nv < 3:
        raise RobotModelError(
            f"{model.name} has {model.nv} degrees of freedom; following a 3-D path needs at least 3"
        )
    check_physics(model)


def mass_matrix_of(model: pin.Model, data: pin.Data, q: FloatArray) -> FloatArray:
    """M(q) by Pinocchio's CRBA, whole: it computes the upper triangle only, and the lower one is
    filled from it here by one indexed copy (np.triu twice took 4.5x as long)."""
    M = pin.crba(model, data, q)
    lower = _LOWER.get(model.nv)
    if lower is None:
        rows, cols = np.tril_indices(model.nv, -1)
        lower = _LOWER[model.nv] = ((rows, cols), (cols, rows))
    M[lower[0]] = M[lower[1]]
    return M


#: the indices of M's lower triangle and of their mirror in the upper one, per nv
_LOWER: dict[int, tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]] = {}
