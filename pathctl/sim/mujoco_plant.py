"""A second physics engine: the arm of a :class:`~pathctl.robot.Robot` simulated by MuJoCo.

The controller's model is Pinocchio's; this plant is MuJoCo's own reading of the same URDF, so a
run on it checks the cascade against an engine that is not its model (independent dynamics code,
its own integrators, joint damping, friction loss and armature). It implements the
:class:`~pathctl.sim.Plant` protocol and is driven by :func:`~pathctl.sim.simulate_sampled` at the
controller's rate, u applied as generalised forces (``qfrc_applied``) held over each period.

The URDF is turned into an ``mujoco.MjSpec`` with these rules:

- the URDF's geometry is dropped (MuJoCo can neither open ``package://`` meshes nor read every mesh
  format). Given ``collisions`` (a :class:`~pathctl.robot.collision.Collisions`), the geometry
  pathctl checks is added instead, with contact on: each link's convex piece on its body, each
  obstacle on the world body; links touch the obstacles, and the links touch each other in the
  pairs of interest alone (explicit contact pairs). Geoms add no mass (density 0). Without it
  there are no geoms and no contacts. Playback draws the robot from Pinocchio's visual model;
- joints are matched by name, never by order; joints the robot locked (panda's fingers) become fixed
  joints, their child moved to the locked position; continuous joints are MuJoCo hinges whose angle
  maps to Pinocchio's (cos, sin);
- links fixed to their parent (panda's ``hand_tcp``, a locked finger) are merged into it, inertias
  added and children re-attached, as in Pinocchio's model: MuJoCo would raise each to ``min_mass``
  and ``min_inertia`` before fusing it;
- bodies whose mass or inertia is below MuJoCo's minimum (the RTR's point masses) get ``min_inertia``
  (kg·m²) / ``min_mass`` (kg); which ones, is in :attr:`MujocoPlant.report` and the run's metadata;
- joint damping (N·m·s/rad), friction loss (N·m) and armature (kg·m²) come from the URDF's
  ``<dynamics>`` (as MuJoCo reads it) unless given per joint or as one value for all.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pathctl.config import (
    NONNEGATIVE,
    POSITIVE,
    Choice,
    Config,
    SettingError,
    Vector,
    either,
    setting,
)
from pathctl.exceptions import InvalidParameterError, RobotModelError
from pathctl.paths import FloatArray
from pathctl.robot import Robot

if TYPE_CHECKING:
    import mujoco
#: MuJoCo's integrators by the names a scenario uses (``mujoco.mjtIntegrator`` members).
MUJOCO_INTEGRATORS = {
    "RK4": "mjINT_RK4",
    "implicitfast": "mjINT_IMPLICITFAST",
    "Euler": "mjINT_EULER",
}

_PER_JOINT = either(NONNEGATIVE, Vector())


@dataclass(frozen=True)
class MujocoPlantConfig(Config):
    """The same URDF on MuJoCo, an independent engine (:class:`~pathctl.sim.MujocoPlant`)."""

    what = "the mujoco plant"
    #: A plant that simulates contact: its builder takes the arm's collision geometry and the
    #: obstacles (a :class:`~pathctl.robot.collision.Collisions`) as a fifth argument.
    contact: ClassVar[bool] = True
    timestep: float = setting(
        1e-3, unit="s", doc="MuJoCo's timestep (a divisor of the control period)", check=POSITIVE
    )
    integrator: str = setting(
        "RK4",
        doc="MuJoCo's integrator: " + ", ".join(MUJOCO_INTEGRATORS),
        check=Choice(tuple(MUJOCO_INTEGRATORS)),
    )
    joint_damping: Any = setting(
        None,
        unit="N·m·s/rad | N·s/m",
        doc="joint damping: one value or one per joint (default: the URDF's <dynamics>)",
        check=_PER_JOINT,
    )
    frictionloss: Any = setting(
        None,
        unit="N·m | N",
        doc="joint friction loss: one value or one per joint (default: the URDF's)",
        check=_PER_JOINT,
    )
    armature: Any = setting(
        None,
        unit="kg·m² | kg",
        doc="joint armature: one value or one per joint (default: the URDF's, 0)",
        check=_PER_JOINT,
    )
    min_mass: float = setting(
        1e-6, unit="kg", doc="bodies lighter than this are raised to it", check=POSITIVE
    )
    min_inertia: float = setting(
        1e-9, unit="kg·m²", doc="principal inertias under this are raised to it", check=POSITIVE
    )

    def check_period(self, period: float) -> None:
        """Refuse a control period (s) that is not a whole number of timesteps."""
        steps = period / self.timestep
        n = round(steps)
        if n < 1 or abs(steps - n) > 1e-6 * max(1.0, steps):
            k = max(1, round(steps))
            raise SettingError(
                f"{{where}}timestep = {self.timestep:g} s does not divide the control period"
                f" {period:g} s: give a divisor such as {period / k:g} or {period / (2 * k):g} s"
            )


def _child(element: ET.Element, tag: str) -> ET.Element:
    """``element``'s ``<tag>``, which a URDF that Pinocchio read must have."""
    found = element.find(tag)
    if found is None:
        raise RobotModelError(f"the URDF's {element.tag} {element.get('name')!r} has no <{tag}>")
    return found


def _attribute(element: ET.Element, key: str) -> str:
    value = element.get(key)
    if value is None:
        raise RobotModelError(f"the URDF's <{element.tag}> has no {key!r} attribute")
    return value


def _origin(element: ET.Element) -> pin.SE3:
    """The placement an element's ``<origin>`` gives (a joint's, an inertial's); identity without."""
    origin = element.find("origin")
    xyz = (
        [0.0, 0.0, 0.0]
        if origin is None
        else [float(x) for x in origin.get("xyz", "0 0 0").split()]
    )
    rpy = (
        [0.0, 0.0, 0.0]
        if origin is None
        else [float(x) for x in origin.get("rpy", "0 0 0").split()]
    )
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))


def _lock(joint: ET.Element, value: float) -> None:
    """Make ``joint`` fixed at ``value`` (rad or m): its origin composed with the joint's motion."""
    kind = joint.get("type")
    axis_el = joint.find("axis")
    axis = np.array(
        [1.0, 0.0, 0.0]
        if axis_el is None
        else [float(x) for x in _attribute(axis_el, "xyz").split()]
    )
    axis = axis / np.linalg.norm(axis)
    motion = pin.SE3.Identity()
    if kind == "prismatic":
        motion = pin.SE3(np.eye(3), axis * value)
    elif kind in ("revolute", "continuous"):
        motion = pin.SE3(pin.exp3(axis * value), np.zeros(3))
    _set_origin(joint, _origin(joint) * motion)
    joint.set("type", "fixed")
    for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller", "calibration"):
        for el in joint.findall(tag):
            joint.remove(el)


def _set_origin(joint: ET.Element, placement: pin.SE3) -> None:
    origin = joint.find("origin")
    if origin is None:
        origin = ET.SubElement(joint, "origin")
    origin.set("xyz", " ".join(f"{x:.17g}" for x in placement.translation))
    origin.set("rpy", " ".join(f"{x:.17g}" for x in pin.rpy.matrixToRpy(placement.rotation)))


_TENSOR = (("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2), ("izz", 2, 2))


def _inertia(link: ET.Element) -> pin.Inertia:
    """A link's ``<inertial>`` (kg, m, kg·m² about the centre of mass, in the frame its origin
    names) as a Pinocchio inertia in the link's frame; zero when it has none."""
    inertial = link.find("inertial")
    if inertial is None:
        return pin.Inertia.Zero()
    mass = inertial.find("mass")
    tensor = inertial.find("inertia")
    values = np.zeros((3, 3))
    if tensor is not None:
        for key, i, j in _TENSOR:
            values[i, j] = values[j, i] = float(tensor.get(key, "0"))
    at = _origin(inertial)
    return pin.Inertia(
        0.0 if mass is None else float(mass.get("value", "0")),
        at.translation,
        at.rotation @ values @ at.rotation.T,
    )


def _set_inertia(link: ET.Element, inertia: pin.Inertia) -> None:
    for el in link.findall("inertial"):
        link.remove(el)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=" ".join(f"{x:.17g}" for x in inertia.lever), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=f"{inertia.mass:.17g}")
    tensor = inertia.inertia
    ET.SubElement(inertial, "inertia", {key: f"{tensor[i, j]:.17g}" for key, i, j in _TENSOR})


def _fuse_fixed(root: ET.Element) -> None:
    """Merge every link fixed to its parent into the parent, as Pinocchio's model does: the inertias
    added (``pin.Inertia`` algebra), the child's children re-attached to the parent with the origins
    composed (exact: a fixed joint is a constant placement). MuJoCo's compiler fuses such bodies too,
    but raises each one to ``boundmass``/``boundinertia`` first: panda's massless ``link8`` and
    ``hand_tcp`` would add 1e-6 kg each, finger_edu's rod-like lower link 1e-9 kg·m²."""
    links = {link.get("name"): link for link in root.findall("link")}
    while True:
        joints = root.findall("joint")
        fixed = next((j for j in joints if j.get("type") == "fixed"), None)
        if fixed is None:
            return
        name = _attribute(_child(fixed, "child"), "link")
        parent = _attribute(_child(fixed, "parent"), "link")
        placement = _origin(fixed)
        child = links.pop(name)
        _set_inertia(links[parent], _inertia(links[parent]) + placement.act(_inertia(child)))
        for joint in joints:
            if _attribute(_child(joint, "parent"), "link") == name:
                _child(joint, "parent").set("link", parent)
                _set_origin(joint, placement * _origin(joint))
        root.remove(fixed)
        root.remove(child)


def mujoco_urdf(robot: Robot) -> str:
    """The robot's URDF as MuJoCo will read it: no geometry, locked joints fixed at their value."""
    if robot.urdf is None:
        raise RobotModelError(f"{robot.name} was built without a URDF: MuJoCo needs one")
    root = ET.parse(robot.urdf).getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for el in root.findall("gazebo") + root.findall("transmission"):
        root.remove(el)
    names, q_lock = robot.locked_joints
    by_name = {j.get("name"): j for j in root.iter("joint")}
    for name, value in zip(names, q_lock, strict=True):
        _lock(by_name[name], value)
    _fuse_fixed(root)
    return ET.tostring(root, encoding="unicode")


def _per_joint(value: Any, names: list[str], what: str) -> list[float] | None:
    if value is None:
        return None
    arr = (
        np.broadcast_to(np.asarray(value, dtype=float), (len(names),))
        if np.ndim(value) == 0
        else np.asarray(value, dtype=float)
    )
    if arr.shape != (len(names),) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InvalidParameterError(
            f"{what} must be one number >= 0 or {len(names)} of them (one per joint:"
            f" {', '.join(names)}), got {value!r}"
        )
    return arr.tolist()


def _mj_body(spec: mujoco.MjSpec, robot: Robot, joint: int) -> Any:
    """The MuJoCo body that moves with Pinocchio's joint ``joint`` (the world for 0): the body of
    the joint's child link (fixed links were fused into it)."""
    if joint == 0:
        return spec.worldbody
    names = {b.name for b in spec.bodies}
    for frame in robot.model.frames:
        if frame.parentJoint == joint and frame.type == pin.FrameType.BODY and frame.name in names:
            return spec.body(frame.name)
    raise RobotModelError(f"MuJoCo's model has no body for joint {robot.model.names[joint]!r}")


def _add_geom(spec: mujoco.MjSpec, body: Any, name: str, shape: Any, placement: pin.SE3) -> Any:
    """A MuJoCo geom for a coal shape at ``placement`` in ``body``'s frame."""
    import coal
    import mujoco

    geom = body.add_geom()
    geom.name = name
    geom.pos = np.array(placement.translation)
    geom.quat = pin.Quaternion(placement.rotation).coeffs()[[3, 0, 1, 2]]
    geom.density = 0.0
    if isinstance(shape, coal.Box):
        geom.type, geom.size = mujoco.mjtGeom.mjGEOM_BOX, np.array(shape.halfSide)
    elif isinstance(shape, coal.Sphere):
        geom.type, geom.size = mujoco.mjtGeom.mjGEOM_SPHERE, np.array([shape.radius, 0, 0])
    elif isinstance(shape, coal.Cylinder):
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = np.array([shape.radius, shape.halfLength, 0])
    elif isinstance(shape, coal.Capsule):
        geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
        geom.size = np.array([shape.radius, shape.halfLength, 0])
    else:  # a convex hull: its vertices (MuJoCo collides with their hull too)
        mesh = spec.add_mesh()
        mesh.name = f"{name}_mesh"
        mesh.uservert = np.asarray(shape.points(), dtype=float).ravel().tolist()
        geom.type, geom.meshname = mujoco.mjtGeom.mjGEOM_MESH, mesh.name
    return geom


def add_geometry(spec: mujoco.MjSpec, robot: Robot, collisions: Any) -> None:
    """The geometry of ``collisions`` added to the spec with contact on (see the module's
    docstring): links (contype 1, conaffinity 2) touch obstacles (2, 1) but not each other except
    in the pairs of interest, which are explicit pairs."""
    names = []
    for i, g in enumerate(collisions.model.geometryObjects):
        obstacle = i >= collisions.n_links
        body = spec.worldbody if obstacle else _mj_body(spec, robot, g.parentJoint)
        name = f"pathctl/{g.name}"
        geom = _add_geom(spec, body, name, g.geometry, g.placement)
        geom.contype, geom.conaffinity = (2, 1) if obstacle else (1, 2)
        names.append(name)
    for a, b in collisions.pairs:
        if b < collisions.n_links:
            pair = spec.add_pair()
            pair.geomname1, pair.geomname2 = names[a], names[b]


class MujocoPlant:
    """The arm on MuJoCo (see the module docstring); a :class:`~pathctl.sim.Plant`.

    Its settings are :class:`~pathctl.sim.plants.MujocoPlantConfig`'s (timestep, integrator,
    joint_damping, frictionloss, armature, min_mass, min_inertia), given as a ``config`` or by
    keyword; ``mass_factor`` scales every body's mass and inertia.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        mass_factor: float = 1.0,
        config: MujocoPlantConfig | None = None,
        collisions: Any = None,
        **settings: Any,
    ) -> None:
        import mujoco

        if config is None:
            config = MujocoPlantConfig.from_mapping(settings)
        elif settings:
            raise InvalidParameterError("give either a MujocoPlantConfig or settings by keyword")
        self.config = config
        if not (math.isfinite(mass_factor) and mass_factor > 0):
            raise InvalidParameterError(f"mass_factor must be > 0, got {mass_factor!r}")
        timestep, integrator = config.timestep, config.integrator
        damping, frictionloss, armature = config.joint_damping, config.frictionloss, config.armature
        min_mass, min_inertia = config.min_mass, config.min_inertia
        self.robot = robot
        spec = mujoco.MjSpec.from_string(mujoco_urdf(robot))
        spec.option.timestep = float(timestep)
        spec.option.integrator = getattr(mujoco.mjtIntegrator, MUJOCO_INTEGRATORS[integrator])
        spec.option.gravity = np.array(robot.model.gravity.linear)
        if collisions is None:
            spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        else:
            add_geometry(spec, robot, collisions)
        self.report = self._bound_inertia(spec, min_mass, min_inertia)
        if mass_factor != 1.0:
            for body in spec.bodies[1:]:
                body.mass *= mass_factor
                body.inertia = np.asarray(body.inertia) * mass_factor
        names = robot.joint_names
        joints = {j.name: j for j in spec.joints}
        missing = [n for n in names if n not in joints]
        if missing:
            raise RobotModelError(f"MuJoCo's model of {robot.name} has no joint {missing[0]!r}")
        extra = sorted(set(joints) - set(names))
        if extra:
            raise RobotModelError(
                f"MuJoCo's model of {robot.name} has joints pathctl does not drive: {', '.join(extra)}"
            )
        for key, value in (
            ("damping", damping),
            ("frictionloss", frictionloss),
            ("armature", armature),
        ):
            values = _per_joint(value, names, key)
            if values is not None:
                for name, v in zip(names, values, strict=True):
                    current = getattr(joints[name], key)
                    if np.ndim(current):  # MuJoCo 4: damping holds polynomial coefficients
                        coeffs = np.zeros_like(np.asarray(current, dtype=float))
                        coeffs[0] = v
                        setattr(joints[name], key, coeffs)
                    else:
                        setattr(joints[name], key, v)
        try:
            self.model = spec.compile()
        except ValueError as exc:
            raise RobotModelError(f"MuJoCo cannot compile {robot.name}'s URDF: {exc}") from exc
        self.data = mujoco.MjData(self.model)
        self.nq, self.nv = robot.model.nq, robot.model.nv  # the Plant protocol: Pinocchio's sizes
        self._map = []  # (pin idx_q, pin nq, pin idx_v, mj qposadr, mj dofadr) per joint, by name
        for j, name in enumerate(names, start=1):
            pj = robot.model.joints[j]
            mj = self.model.joint(name)
            self._map.append((pj.idx_q, pj.nq, pj.idx_v, int(mj.qposadr[0]), int(mj.dofadr[0])))
        self.report.update(
            inertia_raised=self._raised(),
            engine="mujoco",
            mujoco_version=mujoco.__version__,
            timestep=float(timestep),
            integrator=integrator,
            damping=[float(np.ravel(self.model.dof_damping[m[4]])[0]) for m in self._map],
            frictionloss=[float(self.model.dof_frictionloss[m[4]]) for m in self._map],
            armature=[float(self.model.dof_armature[m[4]]) for m in self._map],
        )
        self._t = 0.0
        #: How the plant integrates, for a run's metadata.
        self.description = f"MuJoCo {mujoco.__version__}, {integrator} at {timestep:g} s"

    @staticmethod
    def _bound_inertia(spec: mujoco.MjSpec, min_mass: float, min_inertia: float) -> dict:
        """Have MuJoCo's compiler raise masses and principal inertias under the bounds (the
        bodies it raised are read back after compiling, :meth:`_raised`)."""
        spec.compiler.boundmass = float(min_mass)
        spec.compiler.boundinertia = float(min_inertia)
        return {"min_mass": min_mass, "min_inertia": min_inertia}

    def _raised(self) -> dict[str, dict[str, Any]]:
        """Moving bodies whose compiled mass or a principal inertia sits at the bound."""
        m, out = self.model, {}
        lo_m, lo_i = self.report["min_mass"], self.report["min_inertia"]
        for b in range(1, m.nbody):
            mass, inertia = float(m.body_mass[b]), m.body_inertia[b]
            if abs(mass - lo_m) <= 1e-12 * lo_m or np.any(np.abs(inertia - lo_i) <= 1e-12 * lo_i):
                out[m.body(b).name] = {"mass": mass, "inertia": inertia.tolist()}
        return out

    def contact_force(self) -> float:
        """The largest normal force among MuJoCo's contacts now (N; 0 without contact)."""
        import mujoco

        force, largest = np.zeros(6), 0.0
        for i in range(self.data.ncon):
            mujoco.mj_contactForce(self.model, self.data, i, force)
            largest = max(largest, abs(float(force[0])))
        return largest

    # -- conversions -----------------------------------------------------------------------------

    def qpos(self, q: FloatArray) -> FloatArray:
        """Pinocchio's q (nq) as MuJoCo's qpos."""
        out = np.zeros(self.model.nq)
        for iq, nq, _, adr, _ in self._map:
            out[adr] = q[iq] if nq == 1 else math.atan2(q[iq + 1], q[iq])
        return out

    def q(self) -> FloatArray:
        """MuJoCo's qpos as Pinocchio's q."""
        q = np.zeros(self.robot.nq)
        for iq, nq, _, adr, _ in self._map:
            angle = self.data.qpos[adr]
            if nq == 1:
                q[iq] = angle
            else:
                q[iq], q[iq + 1] = math.cos(angle), math.sin(angle)
        return q

    def _to_mj_v(self, v: FloatArray) -> FloatArray:
        out = np.zeros(self.model.nv)
        for _, _, iv, _, dof in self._map:
            out[dof] = v[iv]
        return out

    def _from_mj_v(self, mv: FloatArray) -> FloatArray:
        v = np.zeros(self.robot.nv)
        for _, _, iv, _, dof in self._map:
            v[iv] = mv[dof]
        return v

    # -- the Plant protocol ------------------------------------------------------------------------

    def reset(self, q: ArrayLike, v: ArrayLike, t: float = 0.0) -> None:
        import mujoco

        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.qpos(self.robot.check_q(q))
        self.data.qvel[:] = self._to_mj_v(self.robot.check_v(v))
        self.data.time = float(t)
        self._t = float(t)
        mujoco.mj_forward(self.model, self.data)

    def state(self) -> tuple[float, FloatArray, FloatArray]:
        return self._t, self.q(), self._from_mj_v(self.data.qvel)

    def apply(self, u: ArrayLike) -> None:
        self.data.qfrc_applied[:] = self._to_mj_v(np.asarray(u, dtype=float))

    def check_period(self, period: float) -> None:
        """Refuse a control period (s) that is not a whole number of this plant's timesteps."""
        self.config.check_period(period)

    def advance(self, dt: float) -> None:
        import mujoco

        n = int(round(dt / self.model.opt.timestep))
        if n < 1 or abs(dt / self.model.opt.timestep - n) > 1e-6 * max(1.0, n):
            self.check_period(dt)
        for _ in range(n):
            mujoco.mj_step(self.model, self.data)
        self._t += dt

    # -- dynamics, for the equivalence checks -------------------------------------------------------

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """MuJoCo's joint-space inertia M(q) (``mj_fullM``), in Pinocchio's joint order."""
        import mujoco

        self.reset(q, np.zeros(self.robot.nv))
        full = np.zeros((self.model.nv, self.model.nv))
        try:
            mujoco.mj_fullM(self.model, self.data, full)  # MuJoCo 4: (model, data, dst)
        except TypeError:
            mujoco.mj_fullM(self.model, full, self.data.qM)  # MuJoCo 3: (model, dst, qM)
        order = [dof for *_, dof in self._map]
        return full[np.ix_(order, order)]

    def bias(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """MuJoCo's ``qfrc_bias`` = C(q, v) v + D(q) (no damping, no friction loss)."""
        self.reset(q, v)
        return self._from_mj_v(self.data.qfrc_bias)
