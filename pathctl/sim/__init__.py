"""Plants that drive a :class:`~pathctl.control.PathFollower`, and the record of a run.

- :mod:`~pathctl.sim.plant`: the :class:`Plant` protocol and :class:`PinocchioPlant` (eq. 10);
- :mod:`~pathctl.sim.mujoco_plant`: :class:`MujocoPlant`, the same URDF on MuJoCo (a second engine; the
  URDF as MuJoCo reads it in :mod:`~pathctl.sim.mujoco_model`),
  and its :class:`MujocoPlantConfig`;
- :mod:`~pathctl.sim.plants`: the plants by name (:data:`PLANTS`);
- :mod:`~pathctl.sim.continuous`: :func:`simulate`, the continuous loop (adaptive step, the
  follower's ``rates``);
- :mod:`~pathctl.sim.sampled`: :func:`simulate_sampled`, the digital loop (the follower's ``step``;
  zero-order hold, noise, delay, saturation, model mismatch);
- :mod:`~pathctl.sim.base`: the stop, limit checks, record and metadata they share;
- :mod:`~pathctl.sim.results`: :class:`Results`, a run's arrays and metadata (one ``.npz``).
"""

from typing import TYPE_CHECKING

from pathctl.sim.base import RunConfig, RunInterrupted, SimulationStop
from pathctl.sim.continuous import METHODS, IntegratorConfig, simulate
from pathctl.sim.own_loop import LoopRecorder
from pathctl.sim.plant import PinocchioPlant, PinocchioPlantConfig, Plant, scaled_model
from pathctl.sim.plants import PLANTS, MujocoPlantConfig, make_plant
from pathctl.sim.results import SIGNALS, Results
from pathctl.sim.sampled import NonIdeal, simulate_sampled

if TYPE_CHECKING:
    from pathctl.sim.mujoco_plant import MujocoPlant


def __getattr__(name: str):
    """MuJoCo is imported when its plant is first asked for (0.1 s less for every other run)."""
    if name == "MujocoPlant":
        from pathctl.sim.mujoco_plant import MujocoPlant

        return MujocoPlant
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "PLANTS",
    "IntegratorConfig",
    "LoopRecorder",
    "MujocoPlantConfig",
    "PinocchioPlantConfig",
    "RunConfig",
    "make_plant",
    "METHODS",
    "MujocoPlant",
    "SIGNALS",
    "NonIdeal",
    "PinocchioPlant",
    "Plant",
    "Results",
    "RunInterrupted",
    "SimulationStop",
    "scaled_model",
    "simulate",
    "simulate_sampled",
]
