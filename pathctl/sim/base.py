"""What every simulated run shares: the clean stop, the limit checks, the per-instant record and
the run's metadata. The simulators (:mod:`~pathctl.sim.continuous`, :mod:`~pathctl.sim.sampled`)
build on these and on :class:`~pathctl.control.PathFollower`, so no simulator repeats them."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from pathctl.config import NONNEGATIVE, POSITIVE, Choice, Config, Number, setting
from pathctl.control import Command, PathFollower
from pathctl.exceptions import PathctlError
from pathctl.paths import FloatArray


class SimulationStop(PathctlError):
    """Raised inside a run to end it; the run keeps what it recorded, with this :attr:`status`."""

    status = "stopped"


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C (or a termination signal turned into it) during a run: the run stops, and this
    carries what it recorded up to then as :attr:`results` (status ``"interrupted"``).

    It is a ``KeyboardInterrupt``, so a loop of runs (a comparison, a study, a sweep's worker) ends
    with it instead of going on with a cut run; a caller that wants the partial record catches it.
    """

    def __init__(self, results: Any) -> None:
        super().__init__(results.reason)
        self.results = results


def check_limits(
    t: float, margin: float, manipulability: float, margin_stop: float, mu_stop: float
):
    """Stop the run (:class:`SimulationStop`) when the margin to the orthogonal singularity is under
    ``margin_stop`` or the manipulability under ``mu_stop`` (a NaN margin, the non-orthogonal
    formulation's, never stops it)."""
    if margin < margin_stop:
        raise SimulationStop(
            f"at t = {t:.6g} s the margin to the orthogonal singularity, {margin:.3g},"
            f" fell under margin_stop = {margin_stop:g}"
        )
    if manipulability < mu_stop:
        raise SimulationStop(
            f"at t = {t:.6g} s the arm reached a kinematic singularity (manipulability"
            f" {manipulability:.3g} < mu_stop = {mu_stop:g})"
        )


#: What a run does when a recorded configuration leaves the joint limits.
JOINT_LIMIT_MODES = ("flag", "stop")


#: The longest simulated run in seconds (11.6 days): a longer one is a typo or a unit slip.
MAX_DURATION = 1e6


@dataclass(frozen=True)
class RunConfig(Config):
    """What every simulated run takes, continuous or sampled: its length, its record and when it
    stops early (:func:`~pathctl.sim.simulate`, :func:`~pathctl.sim.simulate_sampled`)."""

    what = "a run"
    duration: float = setting(
        30.0,
        unit="s",
        doc=f"simulated time (at most {MAX_DURATION:g} s)",
        check=Number(0, MAX_DURATION, open_lo=True),
    )
    output_rate: float = setting(
        100.0,
        unit="Hz",
        doc="recording rate; each recorded instant evaluates the cascade once (about one"
        " right-hand side): at 100 Hz the default 30-s run spends two thirds of its loop recording",
        check=POSITIVE,
    )
    margin_stop: float = setting(
        1e-9, doc="stop when the singularity margin falls under this", check=NONNEGATIVE
    )
    mu_stop: float = setting(
        1e-6, unit="SI", doc="stop when the manipulability falls under this", check=NONNEGATIVE
    )
    joint_limits: str = setting(
        "flag",
        doc='"flag": report joints that leave their limits in the summary; "stop": end the run there',
        check=Choice(JOINT_LIMIT_MODES),
    )
    max_wall: float | None = setting(
        None,
        unit="s",
        doc="stop the run after this much wall time (default: no limit)",
        check=POSITIVE,
    )
    max_records: int = setting(
        200_000,
        doc="the most instants a record holds (the recording rate halves past it)",
        check=Number(1, integer=True),
    )
    collisions: str = setting(
        "flag",
        doc='"flag": report contact (the arm with itself or an obstacle) in the summary; "stop":'
        " end the run there",
        check=Choice(JOINT_LIMIT_MODES),
    )
    stall_time: float = setting(
        2.0,
        unit="s",
        doc="end the run as stalled when the pace is held under stall_scale of nominal for this"
        " long (0: never)",
        check=NONNEGATIVE,
    )
    path_tolerance: float = setting(
        0.02,
        unit="m",
        doc="end the run as off-path when the guidance point strays from the path farther than"
        " twice its start's distance and than 5x this (at once) or this (at the run's end; 0:"
        " never)",
        check=NONNEGATIVE,
    )
    stall_scale: float = setting(
        0.01,
        doc="the fraction of the nominal pace (α φ) under which the pace counts as held (a ur10"
        " whose limits held it at 0.0015 for 6 s had barely moved)",
        check=Number(0, 1, open_lo=True, open_hi=True),
    )

    def record_times(self) -> tuple[FloatArray, int]:
        """The instants (s) a continuous run records at and the factor by which they are thinned
        at the source: 1, unless ``duration x output_rate`` is over 4 ``max_records``, when every
        2^k-th instant alone is offered (the rows the record's halving would have kept), so that
        neither the instants nor the evaluations grow past a few ``max_records``."""
        n = self.duration * self.output_rate
        thin = 1
        while n / thin > 4 * self.max_records:
            thin *= 2
        t = np.arange(0.0, self.duration, thin / self.output_rate)
        if t[-1] < self.duration - 1e-12:
            t = np.append(t, self.duration)
        return t, thin


#: The start keywords a simulation once took; the follower's :meth:`~pathctl.control.PathFollower
#: .reset` takes them now.
START_KEYWORDS = {"q0": "q", "qdot0": "v", "s0": "s", "a0": "a0"}


def start_of_run(
    follower: PathFollower, deprecated: dict[str, Any], *configs: Config
) -> list[Config]:
    """Get ``follower`` ready for a run and return ``configs``: a follower not yet reset is reset
    at its defaults, one reset before is taken back to that reset (:meth:`~pathctl.control
    .PathFollower.restart`: a run stepped it, or a user's loop did). Keywords once taken by a
    simulation (deprecated in 0.9) are still read, with a :class:`DeprecationWarning`: the start
    (q0, qdot0, s0, a0) resets the follower there, and a config's fields by name change that
    config."""
    out = list(configs)
    if deprecated:
        fields: dict[int, dict[str, Any]] = {}
        start = {
            START_KEYWORDS[k]: deprecated.pop(k) for k in list(deprecated) if k in START_KEYWORDS
        }
        for key, value in deprecated.items():
            owner = next((i for i, c in enumerate(out) if key in c.names()), None)
            if owner is None:
                from pathctl.exceptions import UnknownNameError

                valid = [*START_KEYWORDS, *(n for c in out for n in c.names())]
                raise UnknownNameError("setting of a run", key, valid)
            fields.setdefault(owner, {})[key] = value
        for i, changes in fields.items():
            out[i] = out[i].replace(**changes)
        warnings.warn(
            "a simulation's settings by keyword are deprecated: reset the follower at its start"
            f" and give the configs ({', '.join(type(c).__name__ for c in out)}) whole (read"
            " until the next release)",
            DeprecationWarning,
            stacklevel=3,
        )
        if start or not follower.ready:
            follower.reset(**start)
        else:
            follower.restart()
    elif not follower.ready:
        follower.reset()
    else:
        follower.restart()  # whatever it stepped since its reset, the run starts there
    return out


def check_joint_limits(
    follower: PathFollower,
    t: float,
    q: FloatArray,
    mode: str,
    v: FloatArray | None = None,
    u: FloatArray | None = None,
) -> None:
    """With ``mode = "stop"``, stop the run when q is outside the joint limits, or q̇ or u beyond
    the follower's velocity or effort limits (1e-6 relative slack); with "flag" the violations are
    found afterwards in the summary."""
    if mode != "stop":
        return
    limits = follower.limits
    if limits is not None:
        for kind, x, lim in (("velocity", v, limits.velocity), ("effort", u, limits.effort)):
            if x is None:
                continue
            over = np.abs(x) > lim * (1 + 1e-6)
            if over.any():
                i = int(np.argmax(over))
                raise SimulationStop(
                    f"at t = {t:.6g} s the {kind} of {limits.names[i]} reached {x[i]:.4g}, beyond"
                    f' its limit {lim[i]:.4g} (joint_limits = "stop")'
                )
    outside = follower.robot.limit_violations(q, tol=1e-6)
    if outside:
        name, value, limit = outside[0]
        raise SimulationStop(
            f"at t = {t:.6g} s joint {name} reached {value:.4g}, beyond its limit {limit:.4g}"
            ' (joint_limits = "stop"); the path or the posture asks for it: move the path,'
            " change q(0) or q_rest, or for a redundant arm raise k_limits (the joint-limit barrier)"
        )


def check_contact(follower: PathFollower, t: float, q: FloatArray, mode: str) -> None:
    """With ``mode = "stop"``, stop the run when a pair of the follower's
    :class:`~pathctl.robot.collision.Collisions` touches at q (a signed distance under 0)."""
    collisions = follower.collisions
    if mode != "stop" or collisions is None or not collisions.near(q):
        return
    hit = collisions.closest(q)
    if hit is not None and hit.distance < 0.0:
        raise SimulationStop(
            f"at t = {t:.6g} s {hit.pair} touch, {-hit.distance * 1000:.3g} mm deep"
            ' (collisions = "stop"); move the path or the obstacle'
        )


def joins(follower: PathFollower) -> tuple[FloatArray, FloatArray]:
    """The path's breakpoints split by what they do to the right-hand side: (rough, smooth).
    The frame's invariants and their s-derivatives use r(s) up to the order min_smoothness + 1
    (Bishop: the third derivative, Serret–Frenet: the fourth), so the right-hand side is C1 across
    a join of class min_smoothness + 2 or more (smooth: a quintic spline's knots under Bishop) and
    loses that at the others (rough: a cubic spline's knots, a line-arc path's joins), where the
    integrator restarts."""
    path = follower.path
    breaks, classes = path.breakpoints, path.join_smoothness()
    smooth = classes >= follower.frame.min_smoothness + 2
    return breaks[~smooth], breaks[smooth]


def check_command(cmd: Command, margin_stop: float, mu_stop: float) -> None:
    """:func:`check_limits` on a command."""
    check_limits(cmd.t, cmd.margin, cmd.kinematic.manipulability, margin_stop, mu_stop)


def record(follower: PathFollower, q: FloatArray, v: FloatArray, cmd: Command) -> dict[str, Any]:
    """All recorded signals (:data:`pathctl.sim.results.SIGNALS`) at one instant, from the true
    state (q, v) and the command computed there. V is eq. (46) or (54) (+ |e_o|²/2, pose task);
    its velocity term ½ ė_qᵀ M ė_q is the kinetic energy at the velocity error ė_q (Pinocchio)."""
    kin = cmd.kinematic
    e_qdot = v - cmd.qdot_ref
    robot = follower.robot
    V = 0.5 * float(cmd.e_xi @ cmd.e_xi) + pin.computeKineticEnergy(
        robot.model, robot.data, q, e_qdot
    )
    V += follower.dynamic.lyapunov(cmd.a_hat)
    pose = {}
    if follower.collisions is not None:
        d = follower.collisions.distances(q)
        pose = {"distances": d, "clearance": float(d.min()) if len(d) else math.inf}
    if cmd.e_o is not None:
        V += 0.5 * float(cmd.e_o @ cmd.e_o)
        pose.update(e_o=cmd.e_o, R_tool=kin.R_tool, omega=kin.omega)
    return {
        "t": cmd.t,
        "q": q,
        "qdot": v.copy(),
        "s": cmd.s,
        "sdot": cmd.sdot,
        "xi": kin.xi,
        "xi_d": kin.xi_d,
        "e_xi": cmd.e_xi,
        "d": kin.d,
        "delta": kin.delta,
        "margin": cmd.margin,
        "u": cmd.u,
        "qdot_ref": cmd.qdot_ref,
        "qddot_ref": cmd.qddot_ref,
        "scale": cmd.scale,
        "a_hat": cmd.a_hat.copy(),
        "p": kin.p,
        "r": kin.r,
        "S": kin.S,
        "manipulability": kin.manipulability,
        "damping": kin.damping,
        "V": V,
        **pose,
    }


def _friction_model(follower: PathFollower) -> dict[str, list[float]]:
    """The joint damping and friction the dynamic law compensates (zeros where it does not)."""
    friction = getattr(follower.dynamic, "friction", None)
    nv = follower.robot.nv
    if friction is None:
        return {"damping": [0.0] * nv, "friction": [0.0] * nv}
    return {"damping": friction.damping.tolist(), "friction": friction.coulomb.tolist()}


def run_info(follower: PathFollower, meta: dict | None, **fields) -> dict:
    """A run's metadata: ``meta``, ``fields``, and what the follower knows (joints, frame axes,
    formulation, the dynamic law's own entries such as the adaptive unknowns)."""
    info = dict(meta or {})
    robot = follower.robot
    info.setdefault("robot", robot.name)
    info.setdefault("guidance_frame", robot.frame)
    info.setdefault("urdf", str(Path(robot.urdf).resolve()) if robot.urdf else None)
    info.setdefault("urdf_sha256", robot.urdf_sha256)
    info.update(
        fields,
        joint_names=robot.joint_names,
        joint_units=robot.joint_units,
        joint_nq=[robot.model.joints[j].nq for j in range(1, robot.model.njoints)],
        k_limits=float(follower.kinematic.config.k_limits),
        position_limits=[[n, i, lo, hi] for n, i, lo, hi in robot.position_limit_table()],
        frame_axes=list(follower.frame.axis_names),
        formulation=follower.formulation,
        limits=None if follower.limits is None else follower.limits.as_dict(),
        limits_kept=follower.limiting,
        collisions=None if follower.collisions is None else follower.collisions.metadata(),
        controller_friction=_friction_model(follower),
    )
    info.update(follower.dynamic.metadata())
    return info
