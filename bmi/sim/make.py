"""The simulator that the ``env`` params name (``env.backend``)."""

from __future__ import annotations

import mujoco

from bmi.config import EnvConfig
from bmi.sim.mujoco_cpu import MujocoCpuSimulator
from bmi.sim.mujoco_warp import MujocoWarpSimulator
from bmi.sim.simulator import Simulator


def make_simulator(model: mujoco.MjModel, cfg: EnvConfig) -> Simulator:
    """``cfg.num_envs`` robots of ``model`` on the ``cpu`` or ``warp`` backend."""
    if cfg.backend == "warp":
        w = cfg.warp
        return MujocoWarpSimulator(model, cfg.num_envs, cfg.decimation, w.device, w.nconmax,
                                   w.njmax, w.cuda_graph)
    return MujocoCpuSimulator(model, cfg.num_envs, cfg.decimation, cfg.nthread)
