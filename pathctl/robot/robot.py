"""A Pinocchio model of a fixed-base manipulator and its guidance point (eqs. 8-11).

:class:`Robot` wraps a ``pinocchio.Model`` and one of its frames, the *guidance frame*, whose origin is
the guidance point p. It gives, in SI units, p = k(q) (eq. 8), the 3 x nv position Jacobian in world
axes (eq. 9; the linear part of the frame Jacobian in LOCAL_WORLD_ALIGNED), J̇q̇, the inertia matrix
M(q), the Coriolis matrix C(q, q̇) with Ṁ = C + Cᵀ (eq. 49), the gravity vector D(q) of eq. (10), inverse
and forward dynamics, joint limits, and the inertial parameters π with a Slotine–Li regressor for
the adaptive law (eq. 11, see :mod:`pathctl.robot.parameters`).

q has ``nq`` entries, q̇ ``nv`` (kinova's continuous joints): q moves by :meth:`integrate`, not q + q̇ dt.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pathctl.arrays import FloatArray
from pathctl.exceptions import (
    InvalidParameterError,
    RobotModelError,
    UnknownNameError,
    native_message,
)
from pathctl.files import check_input_size
from pathctl.robot.describe import RobotCard, default_frame, default_start, describe
from pathctl.robot.loading import (
    DEFAULT_FRAME,
    DEFAULT_LOCKED,
    default_package_dirs,
    example_robot_names,
    example_robot_wrapper,
    gripper_joints,
    lock_values,
    locked_model,
    mimic_joints,
    shipped_robots,
    vector_of,
)
from pathctl.robot.native import from_urdf
from pathctl.robot.physics import check_model, check_urdf, mass_matrix_of

_LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Snapshot(NamedTuple):
    """The guidance frame's kinematics at one q (:meth:`Robot.snapshot`)."""

    p: FloatArray  #: position, m
    R: FloatArray  #: rotation (3 x 3)
    J: FloatArray  #: 6 x nv Jacobian in world axes at the frame's origin (linear, then angular)


class Robot:
    """A fixed-base manipulator and its guidance frame.

    Build it with :meth:`from_urdf`, :meth:`from_example_robot_data` or :meth:`load`. ``frame`` names
    the guidance frame (default: the tool frame at the end of the chain,
    :func:`~pathctl.robot.describe.default_frame`; a model that branches needs one). ``lock`` names
    joints to fix at ``q_lock`` (default their neutral value), e.g. a gripper's fingers.
    """

    def __init__(
        self,
        model: pin.Model,
        frame: str | None = None,
        *,
        name: str | None = None,
        urdf: Path | None = None,
        package_dirs: Sequence[str] = (),
        visual_model: pin.GeometryModel | None = None,
        lock: Sequence[str] = (),
        q_lock: ArrayLike | None = None,
    ) -> None:
        check_model(model)
        self._lock = (tuple(lock), None if q_lock is None else np.asarray(q_lock, dtype=float))
        self.model = model
        self.data = model.createData()
        self.name = name or model.name
        self.urdf = urdf
        self.package_dirs = list(package_dirs)
        self._visual_model = visual_model
        self._lock_values: list[tuple[str, float]] = []
        names = self.frame_names
        frame = frame if frame is not None else default_frame(model, self.name)
        if not isinstance(frame, str) or not model.existFrame(frame):
            raise UnknownNameError("frame", str(frame), names)
        self.frame = frame
        self.frame_id = _frame_id(model, frame)

    # -- construction ---------------------------------------------------------------------------

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        frame: str | None = None,
        *,
        package_dirs: Sequence[str | Path] | None = None,
        lock: Sequence[str] | None = None,
        q_lock: ArrayLike | None = None,
    ) -> Robot:
        """Load a fixed-base arm from a URDF file, its gripper's joints locked at q_lock unless
        ``lock`` names the joints to lock (``[]``: none; :func:`~pathctl.robot.loading
        .gripper_joints`).

        ``package_dirs`` are searched for ``package://`` meshes before the defaults of
        :func:`default_package_dirs` (the URDF's folder and two parents, example-robot-data's share
        folder, ``ROS_PACKAGE_PATH``).
        """
        path = Path(path).expanduser()
        if not path.is_file():
            hint = f"; shipped robots: {', '.join(shipped_robots())}" if shipped_robots() else ""
            raise RobotModelError(f"no URDF file at {path}{hint}")
        path = path.resolve()
        given = [Path(d).expanduser().resolve() for d in package_dirs or ()]
        missing = [str(d) for d in given if not d.is_dir()]
        if missing:
            raise RobotModelError(f"package_dirs: no folder at {', '.join(missing)}")
        dirs = [str(d) for d in given + [d for d in default_package_dirs(path) if d not in given]]
        check_input_size(path, "the URDF")
        mimic = mimic_joints(path)  # reads the XML: a file that is not well-formed stops here
        check_urdf(path)
        try:
            model = from_urdf(pin.buildModelFromUrdf, path)
        except (ValueError, RuntimeError) as exc:
            raise RobotModelError(f"{path} is not a valid URDF: {native_message(exc)}") from exc
        lock = gripper_joints(model) if lock is None else list(lock)
        bad = sorted(set(mimic) - set(lock))
        if bad:
            raise RobotModelError(
                f"{path.name} has mimic joints ({', '.join(bad)}), which pathctl does not model:"
                " lock them (lock=[...]) or remove the <mimic> tags"
            )
        values = lock_values(model, lock, q_lock)
        model, _ = locked_model(model, None, lock, q_lock)
        robot = cls(
            model, frame, name=model.name, urdf=path, package_dirs=dirs, lock=lock, q_lock=q_lock
        )
        robot._lock_values = values
        return robot

    @classmethod
    def from_example_robot_data(
        cls,
        name: str,
        frame: str | None = None,
        *,
        lock: Sequence[str] | None = None,
        q_lock: ArrayLike | None = None,
    ) -> Robot:
        """Load an arm of example-robot-data by name (``panda``, ``ur5``, ``kinova``, ...).

        ``lock`` defaults to the gripper's joints (:func:`~pathctl.robot.loading.gripper_joints`,
        and :data:`~pathctl.robot.loading.DEFAULT_LOCKED`); ``[]`` locks none.
        """
        if name not in example_robot_names():
            raise UnknownNameError(
                "example-robot-data robot (fixed base)", name, example_robot_names(fixed_base=True)
            )
        wrapper = example_robot_wrapper(name)
        if lock is None:
            lock = [*gripper_joints(wrapper.model), *DEFAULT_LOCKED.get(name, ())]
        values = lock_values(wrapper.model, lock, q_lock)
        model, visual = locked_model(wrapper.model, wrapper.visual_model, lock, q_lock)
        urdf = Path(wrapper.urdf).resolve() if getattr(wrapper, "urdf", None) else None
        frame = DEFAULT_FRAME.get(name) if frame is None else frame
        robot = cls(model, frame, name=name, urdf=urdf, visual_model=visual)
        robot._lock_values = values
        return robot

    @classmethod
    def load(cls, robot: str | Path, frame: str | None = None, **kwargs) -> Robot:
        """A robot from a URDF path, a shipped name (``rtr``), or an example-robot-data name
        (:func:`~pathctl.robot.loading.load_robot`; ``kwargs``: lock, q_lock, package_dirs)."""
        from pathctl.robot.loading import load_robot

        return load_robot(name=str(robot), frame=frame, **kwargs)

    # -- sizes, names, limits -------------------------------------------------------------------

    @property
    def nq(self) -> int:
        """Size of a configuration q."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of degrees of freedom (size of q̇, u)."""
        return self.model.nv

    @property
    def frame_names(self) -> list[str]:
        """All frame names of the model (valid guidance frames)."""
        return [f.name for f in self.model.frames]

    @property
    def joint_names(self) -> list[str]:
        """Joint names in order (without Pinocchio's 'universe')."""
        return list(self.model.names)[1:]

    @property
    def lower_limits(self) -> FloatArray:
        """Lower position limits (nq; rad or m)."""
        return np.array(self.model.lowerPositionLimit)

    @property
    def upper_limits(self) -> FloatArray:
        """Upper position limits (nq; rad or m)."""
        return np.array(self.model.upperPositionLimit)

    def position_bounds(self) -> tuple[FloatArray, FloatArray]:
        """Position limits per degree of freedom (nv; rad or m): those of revolute and prismatic
        joints, ±inf for continuous joints and for joints without a limit interval. For joints of
        one degree of freedom, q_i = neutral_i ⊕ x_i is x_i itself, so these bound q too."""
        model = self.model
        lo, hi = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.nq != 1:  # continuous: (cos, sin), an unbounded angle
                continue
            a = model.lowerPositionLimit[joint.idx_q]
            b = model.upperPositionLimit[joint.idx_q]
            if np.isfinite(a) and np.isfinite(b) and a < b:
                lo[joint.idx_v], hi[joint.idx_v] = a, b
        return lo, hi

    @property
    def joint_units(self) -> list[str]:
        """Per degree of freedom, the unit of its position: "m" for prismatic joints, else "rad"."""
        units = []
        for j in range(1, self.model.njoints):
            kind = self.model.joints[j].shortname()
            units.append("m" if "Prismatic" in kind or kind.startswith("JointModelP") else "rad")
        return units

    def position_limit_table(self) -> list[tuple[str, int, float, float]]:
        """(joint name, index in q, lower, upper) for every joint with position limits."""
        lo, hi = self.position_bounds()
        out = []
        for j in range(1, self.model.njoints):
            joint = self.model.joints[j]
            if joint.nq == 1 and np.isfinite(lo[joint.idx_v]):
                out.append((self.model.names[j], joint.idx_q, lo[joint.idx_v], hi[joint.idx_v]))
        return out

    def limit_violations(self, q: ArrayLike, tol: float = 1e-9) -> list[tuple[str, float, float]]:
        """Joints of configuration q outside their position limits: (name, value, the limit)."""
        q = self.check_q(q)
        out = []
        for name, i, a, b in self.position_limit_table():
            if q[i] < a - tol or q[i] > b + tol:
                out.append((name, float(q[i]), float(a if q[i] < a else b)))
        return out

    @property
    def velocity_limits(self) -> FloatArray:
        """Velocity limits (nv; rad/s or m/s)."""
        return np.array(self.model.velocityLimit)

    @property
    def effort_limits(self) -> FloatArray:
        """Effort limits (nv; N·m or N)."""
        return np.array(self.model.effortLimit)

    def neutral(self) -> FloatArray:
        """The neutral configuration (zero angles; cos/sin = (1, 0) for continuous joints)."""
        return np.array(pin.neutral(self.model))

    def default_start(self, collisions: Any = None) -> FloatArray:
        """Where a run starts without a q (:func:`~pathctl.robot.describe.default_start`)."""
        return default_start(self, collisions)

    def check_q(self, q: ArrayLike) -> FloatArray:
        """q as a finite vector of size nq, or a clear error."""
        return vector_of(q, self.nq, "q")

    def check_v(self, v: ArrayLike, name: str = "v") -> FloatArray:
        """A velocity-like vector of size nv, or a clear error."""
        return vector_of(v, self.nv, name)

    def normalize(self, q: ArrayLike) -> FloatArray:
        """q projected on the configuration manifold ((cos, sin) pairs of continuous joints made
        unit); unchanged for revolute and prismatic joints."""
        return np.array(pin.normalize(self.model, self.check_q(q)))

    def integrate(self, q: ArrayLike, v: ArrayLike, dt: float = 1.0) -> FloatArray:
        """q ⊕ v dt on the configuration manifold (exact for continuous joints)."""
        return np.array(pin.integrate(self.model, self.check_q(q), self.check_v(v) * dt))

    def difference(self, q0: ArrayLike, q1: ArrayLike) -> FloatArray:
        """The velocity v (nv) with q0 ⊕ v = q1."""
        return np.array(pin.difference(self.model, self.check_q(q0), self.check_q(q1)))

    # -- kinematics of the guidance point -------------------------------------------------------

    def position(self, q: ArrayLike) -> FloatArray:
        """p = k(q), the guidance point in world coordinates (m), eq. (8)."""
        q = self.check_q(q)
        pin.forwardKinematics(self.model, self.data, q)
        return np.array(pin.updateFramePlacement(self.model, self.data, self.frame_id).translation)

    def positions(self, qs: ArrayLike) -> FloatArray:
        """k(q) for many configurations at once, shape (m, nq) -> (m, 3)."""
        qs = np.asarray(qs, dtype=float)
        if qs.ndim != 2 or qs.shape[1] != self.nq or not np.all(np.isfinite(qs)):
            raise InvalidParameterError(f"qs must be a finite array of shape (m, {self.nq})")
        m, d, fid = self.model, self.data, self.frame_id
        out = np.empty((len(qs), 3))
        for i, q in enumerate(qs):
            pin.forwardKinematics(m, d, q)
            out[i] = pin.updateFramePlacement(m, d, fid).translation
        return out

    def placement(self, q: ArrayLike) -> pin.SE3:
        """The guidance frame's pose in the world."""
        q = self.check_q(q)
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.frame_id).copy()

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """J(q) = ∂k/∂q in world axes, shape (3, nv), eq. (9)."""
        q = self.check_q(q)
        J = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, _LOCAL_WORLD_ALIGNED)
        return np.array(J[:3])

    def jacobian_dot_times_v(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """J̇(q, q̇) q̇ (m/s²): the guidance point's acceleration at zero joint acceleration."""
        q, v = self.check_q(q), self.check_v(v)
        pin.forwardKinematics(self.model, self.data, q, v, np.zeros(self.nv))
        acc = pin.getFrameClassicalAcceleration(
            self.model, self.data, self.frame_id, _LOCAL_WORLD_ALIGNED
        )
        return np.array(acc.linear)

    def kinematics(self, q: ArrayLike, v: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(p, J, J̇) in one pass: the guidance point (m), its 3 x nv Jacobian in world axes and the
        Jacobian's time derivative along q̇ = v (LOCAL_WORLD_ALIGNED, linear rows)."""
        return self.point_kinematics(self.check_q(q), self.check_v(v))

    def snapshot(self, q: ArrayLike) -> Snapshot:
        """The guidance frame's kinematics at q, computed in one pass: position p (m), rotation R
        and the 6 x nv world-aligned Jacobian (linear rows, then angular); what a solver that
        needs p and J at the same q (the reach check, inverse kinematics) reads from."""
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, self.check_q(q))  # also runs forward kinematics
        M = pin.updateFramePlacement(m, d, self.frame_id)
        J = pin.getFrameJacobian(m, d, self.frame_id, _LOCAL_WORLD_ALIGNED)
        return Snapshot(np.array(M.translation), np.array(M.rotation), np.array(J))

    def point_kinematics(
        self, q: FloatArray, v: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`kinematics` on arrays already checked (float, of sizes nq and nv): one pass of
        forward kinematics and Jacobians per (q, v), for the controller's inner loop."""
        m, d = self.model, self.data
        pin.computeJointJacobiansTimeVariation(m, d, q, v)  # also runs forward kinematics
        p = np.array(pin.updateFramePlacement(m, d, self.frame_id).translation)
        J = pin.getFrameJacobian(m, d, self.frame_id, _LOCAL_WORLD_ALIGNED)[:3]
        Jdot = pin.getFrameJacobianTimeVariation(m, d, self.frame_id, _LOCAL_WORLD_ALIGNED)[:3]
        return p, np.array(J), np.array(Jdot)

    def pose_kinematics(
        self, q: FloatArray, v: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(p, R, J, J̇) of the guidance frame: position, rotation, and the 6 x nv Jacobian in world
        axes at the frame's origin (linear rows, then angular) with its time derivative; q and v
        checked already, as for :meth:`point_kinematics`."""
        m, d = self.model, self.data
        pin.computeJointJacobiansTimeVariation(m, d, q, v)
        M = pin.updateFramePlacement(m, d, self.frame_id)
        J = pin.getFrameJacobian(m, d, self.frame_id, _LOCAL_WORLD_ALIGNED)
        Jdot = pin.getFrameJacobianTimeVariation(m, d, self.frame_id, _LOCAL_WORLD_ALIGNED)
        return np.array(M.translation), np.array(M.rotation), np.array(J), np.array(Jdot)

    def inverse_kinematics(
        self, target: ArrayLike, q0: ArrayLike, **options
    ) -> tuple[FloatArray, float]:
        """(q, miss): the guidance point moved to ``target`` (m) from q0 by damped least squares
        (:func:`pathctl.robot.ik.inverse_kinematics`, whose ``options`` these are)."""
        from pathctl.robot.ik import inverse_kinematics

        return inverse_kinematics(self, target, q0, **options)

    def manipulability(self, q: ArrayLike) -> float:
        """Yoshikawa's measure sqrt(det(J Jᵀ)) of the position Jacobian (m^3 for 3 revolute axes)."""
        J = self.jacobian(q)
        return math.sqrt(max(float(np.linalg.det(J @ J.T)), 0.0))

    # -- dynamics (eq. 10: M q̈ + C q̇ + D = u) ------------------------------------------------

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """M(q), symmetric positive definite (nv x nv)."""
        return mass_matrix_of(self.model, self.data, self.check_q(q))

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """C(q, q̇) from the Christoffel symbols, so that Ṁ = C + Cᵀ (eq. 49)."""
        q, v = self.check_q(q), self.check_v(v)
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, q, v))

    def gravity(self, q: ArrayLike) -> FloatArray:
        """D(q), the generalized gravity forces of eq. (10) (N·m or N)."""
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, self.check_q(q)))

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> FloatArray:
        """u = M(q) q̈ + C(q, q̇) q̇ + D(q) (recursive Newton–Euler)."""
        q, v, a = self.check_q(q), self.check_v(v), self.check_v(a, "a")
        return np.array(pin.rnea(self.model, self.data, q, v, a))

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, u: ArrayLike) -> FloatArray:
        """q̈ = M⁻¹ (u - C q̇ - D) (articulated-body algorithm)."""
        q, v, u = self.check_q(q), self.check_v(v), self.check_v(u, "u")
        return np.array(pin.aba(self.model, self.data, q, v, u))

    # -- inertial parameters (eq. 11) --------------------------------------------------------

    @property
    def parameters(self) -> FloatArray:
        """π: per joint [m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (kg, kg·m, kg·m²),
        the inertia about the joint frame's origin; shape (10 nv_joints,)."""
        return np.concatenate(
            [
                np.array(self.model.inertias[i].toDynamicParameters())
                for i in range(1, self.model.njoints)
            ]
        )

    @property
    def parameter_names(self) -> list[str]:
        """Names ``<joint>.<entry>`` of the entries of :attr:`parameters`."""
        entries = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
        return [f"{j}.{e}" for j in self.joint_names for e in entries]

    def regressor(self, q: ArrayLike, v: ArrayLike, v_r: ArrayLike, a_r: ArrayLike) -> FloatArray:
        """Slotine–Li regressor Y(q̈_r, q̇_r, q̇, q) with Y π = M q̈_r + C(q, q̇) q̇_r + D (eq. 11).

        Pinocchio's joint-torque regressor R(q, x, a) gives M a + C(q, x) x + D. C(q, x) x is
        quadratic in x with coefficients symmetric in the two velocities (Christoffel), so
        C(q, v) w = [c(v + w) - c(v - w)] / 4 with c(x) = C(q, x) x: three regressor calls.
        """
        q, v = self.check_q(q), self.check_v(v)
        v_r, a_r = self.check_v(v_r, "v_r"), self.check_v(a_r, "a_r")
        return self.regressor_of(q, v, v_r, a_r)

    def regressor_of(
        self, q: FloatArray, v: FloatArray, v_r: FloatArray, a_r: FloatArray
    ) -> FloatArray:
        """:meth:`regressor` on arrays already checked, for the inner loop."""
        zero = np.zeros(self.nv)
        m, d = self.model, self.data
        Y = np.array(pin.computeJointTorqueRegressor(m, d, q, zero, a_r))
        Y += 0.25 * np.array(pin.computeJointTorqueRegressor(m, d, q, v + v_r, zero))
        Y -= 0.25 * np.array(pin.computeJointTorqueRegressor(m, d, q, v - v_r, zero))
        return Y

    # -- visuals (for the viewer) ---------------------------------------------------------------

    @property
    def visual_model(self) -> pin.GeometryModel:
        """The URDF's visual geometry (meshes resolved through the package directories)."""
        if self._visual_model is None:
            if self.urdf is None:
                raise RobotModelError(f"{self.name} was built without a URDF: no visual geometry")
            try:
                full, visual = from_urdf(
                    pin.buildModelsFromUrdf, self.urdf, self.package_dirs,
                    geometry_types=pin.GeometryType.VISUAL,
                )  # fmt: skip
            except (ValueError, RuntimeError) as exc:
                raise RobotModelError(
                    f"the visual geometry of {self.urdf} does not load (meshes are looked up in"
                    f" {self.package_dirs}): {native_message(exc)}"
                ) from exc
            self._visual_model = locked_model(full, visual, *self._lock)[1]
        return self._visual_model

    @property
    def locked_joints(self) -> tuple[list[str], list[float]]:
        """The joints removed from the model at load time and the positions they are fixed at."""
        return [name for name, _ in self._lock_values], [v for _, v in self._lock_values]

    @property
    def urdf_sha256(self) -> str | None:
        """SHA-256 of the URDF file's bytes (None without a file): which model a result was of."""
        if self.urdf is None or not Path(self.urdf).is_file():
            return None
        return hashlib.sha256(Path(self.urdf).read_bytes()).hexdigest()

    def with_tool(self, tool: Any = None, **settings: Any) -> Robot:
        """This arm guided by a tool's point: a :class:`~pathctl.robot.tool.ToolConfig`, or its
        settings by keyword (``offset=[0, 0, 0.22]``); see :func:`~pathctl.robot.tool.mounted`."""
        from pathctl.robot.tool import ToolConfig, mounted

        return mounted(self, tool if tool is not None else ToolConfig.from_mapping(settings))

    def describe(self, collisions: Any = None) -> RobotCard:
        """The arm's card: joints, limits, frames, a checked start (:mod:`.describe`)."""
        return describe(self, collisions)

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, frame={self.frame!r}, nq={self.nq}, nv={self.nv})"


def _frame_id(model: pin.Model, name: str) -> int:
    """The id of the frame ``name``. A URDF may give a link and a (fixed) joint the same name, and
    both frames sit at the same placement (the joint's child link starts there); the link's
    frame is taken then."""
    ids = [i for i, f in enumerate(model.frames) if f.name == name]
    if len(ids) > 1:
        bodies = [i for i in ids if model.frames[i].type == pin.FrameType.BODY]
        return bodies[0] if bodies else ids[-1]
    return ids[0]
