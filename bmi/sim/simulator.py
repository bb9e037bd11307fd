"""The simulator interface: a batch of N robots stepped together.

Everything is a NumPy array with the batch first. A backend implements this small
surface (the CPU one is :class:`bmi.sim.mujoco_cpu.MujocoCpuSimulator`; a MuJoCo Warp
backend would implement the same on a GPU):

- ``reset(env_ids, qpos, qvel)``: put a subset of robots in given states;
- ``step(targets)``: hold PD targets ``(N, nu)`` for ``decimation`` physics steps and
  return which robots diverged;
- ``set_body_mass(env_ids, body, mass)``: per-robot mass (domain randomisation), and
  ``body_mass(body)`` ``(N,)``, the masses the physics uses (the evaluation records it);
- ``add_base_velocity(env_ids, dv)``: an instantaneous push;
- read-only views ``qpos (N, nq)``, ``qvel (N, nv)``, ``sensordata (N, nsensordata)``
  and ``sensor(name)``, the column slice of one sensor in ``sensordata``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class Simulator(Protocol):
    """A batch of robots with one model; see the module docstring."""

    num_envs: int
    decimation: int
    physics_dt: float
    nq: int
    nv: int
    nu: int

    @property
    def qpos(self) -> np.ndarray: ...

    @property
    def qvel(self) -> np.ndarray: ...

    @property
    def sensordata(self) -> np.ndarray: ...

    def sensor(self, name: str) -> slice: ...

    def reset(self, env_ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None: ...

    def step(self, targets: np.ndarray) -> np.ndarray: ...

    def set_body_mass(self, env_ids: np.ndarray, body: str, mass: np.ndarray) -> None: ...

    def body_mass(self, body: str) -> np.ndarray: ...

    def add_base_velocity(self, env_ids: np.ndarray, dv: np.ndarray) -> None: ...

    def close(self) -> None: ...
