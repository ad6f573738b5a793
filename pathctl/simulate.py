"""Closed-loop simulation of eq. (10), M q̈ + C q̇ + D = u, with the cascade of Section 4.

The state is x = (δq, q̇, s, â): δq (nv) is the displacement from the initial configuration q0, so
that q = q0 ⊕ δq is exact on the configuration manifold for revolute, continuous and prismatic
joints (kinova's continuous joints included); s is the virtual object's arc length, whose rate is
the formulation's law (eq. 30 or 18); â are the adaptive estimates (eq. 52). The plant's
acceleration comes from Pinocchio's articulated-body algorithm.

Integration is adaptive (scipy's DOP853 by default, tolerances ``rtol``/``atol`` settable), step by
step, so that a run that fails (a non-finite value, the singularity margin under its threshold, a
kinematic singularity, s leaving the frame's span) stops cleanly and keeps everything recorded up to
that instant. Signals are recorded at ``output_rate`` Hz from the integrator's dense output.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike
from scipy.integrate import DOP853, LSODA, RK45, Radau

from pathctl.control import AdaptiveController, ComputedTorque, KinematicController
from pathctl.curves import FloatArray
from pathctl.errors import InvalidParameterError, PathctlError, UnknownNameError
from pathctl.results import Results, stack_records

METHODS = {"DOP853": DOP853, "RK45": RK45, "Radau": Radau, "LSODA": LSODA}


class SimulationStop(PathctlError):
    """Raised inside the closed loop to end a run; the run keeps what it recorded."""


@dataclass
class ClosedLoop:
    """The robot, the kinematic controller (41) and a dynamic controller (42) or (51)-(52)."""

    kinematic: KinematicController
    dynamic: ComputedTorque | AdaptiveController
    q0: FloatArray

    @property
    def robot(self):
        return self.kinematic.robot

    def unpack(self, x: FloatArray) -> tuple[FloatArray, FloatArray, float, FloatArray]:
        robot = self.robot
        nv = robot.nv
        q = pin.integrate(robot.model, self.q0, x[:nv])
        return q, x[nv : 2 * nv], float(x[2 * nv]), x[2 * nv + 1 :]

    def pack(self, q: FloatArray, qdot: FloatArray, s: float, a_hat: FloatArray) -> FloatArray:
        dq = self.robot.difference(self.q0, q)
        return np.concatenate([dq, qdot, [s], a_hat])

    def evaluate(self, t: float, x: FloatArray):
        """(derivative of x, kinematic output, u) at (t, x)."""
        q, qdot, s, a_hat = self.unpack(x)
        kin = self.kinematic(t, q, qdot, s)
        u, a_hat_dot = self.dynamic(q, qdot, kin.qdot_ref, kin.qddot_ref, a_hat)
        qddot = pin.aba(self.robot.model, self.robot.data, q, qdot, u)
        xdot = np.concatenate([qdot, qddot, [kin.sdot], a_hat_dot])
        return xdot, kin, u

    def rhs(self, t: float, x: FloatArray) -> FloatArray:
        try:
            xdot = self.evaluate(t, x)[0]
        except PathctlError as exc:
            raise SimulationStop(f"at t = {t:.6g} s: {exc}") from exc
        if not np.all(np.isfinite(xdot)):
            raise SimulationStop(f"non-finite state derivative at t = {t:.6g} s (divergence)")
        return xdot

    def check_limits(self, t: float, x: FloatArray, margin_stop: float, mu_stop: float) -> None:
        """Stop the run if the margin or the manipulability at (t, x) is under its threshold;
        only the kinematic level is evaluated."""
        q, qdot, s, _ = self.unpack(x)
        kin = self.kinematic(t, q, qdot, s)
        _check_limits(
            {"t": t, "margin": kin.state.margin, "manipulability": kin.manipulability},
            margin_stop,
            mu_stop,
        )

    def record(self, t: float, x: FloatArray, evaluation=None) -> dict[str, FloatArray]:
        """All recorded signals at (t, x) (see :data:`pathctl.results.SIGNALS`); ``evaluation`` is
        :meth:`evaluate`'s result at (t, x) if already computed."""
        _, kin, u = self.evaluate(t, x) if evaluation is None else evaluation
        q, qdot, s, a_hat = self.unpack(x)
        st = kin.state
        e_qdot = qdot - kin.qdot_ref
        V = 0.5 * kin.e_xi @ kin.e_xi + 0.5 * e_qdot @ self.robot.mass_matrix(q) @ e_qdot
        pose = {}
        if kin.e_o is not None:
            V += 0.5 * kin.e_o @ kin.e_o
            pose = {"e_o": kin.e_o, "R_tool": kin.R_tool, "omega": kin.omega}
        if isinstance(self.dynamic, AdaptiveController):
            a_err = a_hat - self.dynamic.unknown.a_true
            V += 0.5 * a_err @ np.linalg.solve(self.dynamic.Gamma, a_err)
        return {
            "t": t,
            "q": q,
            "qdot": qdot.copy(),
            "s": s,
            "sdot": kin.sdot,
            "xi": st.xi,
            "xi_d": kin.xi_d,
            "e_xi": kin.e_xi,
            "d": st.d,
            "delta": st.delta,
            "margin": st.margin,
            "u": u,
            "qdot_ref": kin.qdot_ref,
            "a_hat": a_hat.copy(),
            "p": kin.p,
            "r": st.frame.r,
            "S": st.frame.S,
            "manipulability": kin.manipulability,
            "damping": kin.damping,
            "V": V,
            **pose,
        }


def simulate(
    loop: ClosedLoop,
    *,
    qdot0: ArrayLike | None = None,
    s0: float,
    a0: ArrayLike | None = None,
    duration: float,
    rtol: float = 1e-9,
    atol: float = 1e-11,
    max_step: float = math.inf,
    method: str = "DOP853",
    output_rate: float = 100.0,
    margin_stop: float = 1e-9,
    mu_stop: float = 1e-6,
    progress: bool = False,
    meta: dict | None = None,
) -> Results:
    """Integrate ``loop`` from (q0, q̇0, s0, â0) over ``duration`` seconds and record it.

    The run stops early, keeping its record, when the singularity margin falls under
    ``margin_stop``, the manipulability under ``mu_stop``, or the closed loop fails.
    """
    if method not in METHODS:
        raise UnknownNameError("integration method", method, list(METHODS))
    if not (duration > 0 and math.isfinite(duration)):
        raise InvalidParameterError(
            f"duration must be a positive number of seconds, got {duration}"
        )
    if not (output_rate > 0):
        raise InvalidParameterError(f"output_rate must be > 0 Hz, got {output_rate}")
    robot = loop.robot
    qdot0 = np.zeros(robot.nv) if qdot0 is None else robot.check_v(qdot0, "qdot0")
    n_par = loop.dynamic.n_params
    a0 = np.zeros(n_par) if a0 is None else np.asarray(a0, dtype=float).reshape(-1)
    if a0.shape != (n_par,):
        raise InvalidParameterError(f"a0 must have {n_par} entries, got {a0.shape}")
    x0 = loop.pack(loop.q0, qdot0, float(s0), a0)
    t_out = np.arange(0.0, duration, 1.0 / output_rate)
    t_out = np.append(t_out, duration) if t_out[-1] < duration - 1e-12 else t_out
    records = [loop.record(0.0, x0)]
    k = 1
    status, reason = "completed", ""
    wall = time.perf_counter()
    bar = _progress(duration, progress)
    solver = METHODS[method](loop.rhs, 0.0, x0, duration, rtol=rtol, atol=atol, max_step=max_step)
    try:
        while solver.status == "running":
            t_prev = solver.t
            msg = solver.step()
            if solver.status == "failed":
                raise SimulationStop(f"the integrator failed at t = {solver.t:.6g} s: {msg}")
            dense = solver.dense_output()
            while k < len(t_out) and t_out[k] <= solver.t + 1e-12:
                rec = loop.record(float(t_out[k]), dense(t_out[k]))
                records.append(rec)
                k += 1
                _check_limits(rec, margin_stop, mu_stop)
            loop.check_limits(solver.t, solver.y, margin_stop, mu_stop)
            if bar is not None:
                bar.update(solver.t - t_prev)
    except SimulationStop as exc:
        status, reason = "stopped", str(exc)
        if records[-1]["t"] < solver.t and np.all(np.isfinite(solver.y)):
            try:
                records.append(loop.record(solver.t, solver.y))
            except PathctlError:
                pass
    finally:
        if bar is not None:
            bar.close()
    info = run_info(
        loop,
        meta,
        status=status,
        reason=reason,
        wall_time=time.perf_counter() - wall,
        rhs_evaluations=int(solver.nfev),
        method=method,
        rtol=rtol,
        atol=atol,
    )
    return Results(stack_records(records), info)


def run_info(loop: ClosedLoop, meta: dict | None, **fields) -> dict:
    """A run's metadata: ``meta``, ``fields``, and what the loop knows (joints, frame, formulation,
    the adaptive unknowns' names and true values)."""
    info = dict(meta or {})
    info.update(
        fields,
        joint_names=loop.robot.joint_names,
        frame_axes=list(loop.kinematic.frame.axis_names),
        formulation=loop.kinematic.formulation,
    )
    if isinstance(loop.dynamic, AdaptiveController):
        info["a_true"] = loop.dynamic.unknown.a_true.tolist()
        info["a_names"] = list(loop.dynamic.unknown.names)
    return info


def _check_limits(rec: dict, margin_stop: float, mu_stop: float) -> None:
    if rec["margin"] < margin_stop:
        raise SimulationStop(
            f"at t = {rec['t']:.6g} s the margin to the orthogonal singularity, {rec['margin']:.3g},"
            f" fell under margin_stop = {margin_stop:g}"
        )
    if rec["manipulability"] < mu_stop:
        raise SimulationStop(
            f"at t = {rec['t']:.6g} s the arm reached a kinematic singularity (manipulability"
            f" {rec['manipulability']:.3g} < mu_stop = {mu_stop:g})"
        )


def _progress(duration: float, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(
        total=duration,
        unit="s",
        desc="simulating",
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]",
    )
