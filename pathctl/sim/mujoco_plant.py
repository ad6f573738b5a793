"""A second physics engine: the arm of a :class:`~pathctl.robot.Robot` simulated by MuJoCo.

The controller's model is Pinocchio's; this plant is MuJoCo's own reading of the same URDF, so a
run on it checks the cascade against an engine that is not its model (independent dynamics code,
its own integrators, joint damping, friction loss and armature). It implements the
:class:`~pathctl.sim.Plant` protocol and is driven by :func:`~pathctl.sim.simulate_sampled` at the
controller's rate, u applied as generalised forces (``qfrc_applied``) held over each period.

The arm is the URDF as MuJoCo reads it, by the rules of :mod:`pathctl.sim.mujoco_model`; the plant
adds its settings: joint damping (N·m·s/rad), friction loss (N·m) and armature (kg·m²) from the
URDF's ``<dynamics>`` (as MuJoCo reads it) unless given per joint or as one value for all, and bodies
whose mass or inertia is below MuJoCo's minimum (the RTR's point masses) raised to ``min_inertia``
(kg·m²) / ``min_mass`` (kg); which ones, is in :attr:`MujocoPlant.report` and the run's metadata.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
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
from pathctl.sim.mujoco_model import add_geometry, mujoco_urdf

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
