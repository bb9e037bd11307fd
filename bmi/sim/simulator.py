"""The simulator interface: a batch of N robots stepped together.

Everything is a torch tensor with the batch first, on the simulator's ``device``; a
backend converts at its own edge. Two backends implement this small surface: the CPU one
(:class:`bmi.sim.mujoco_cpu.MujocoCpuSimulator`, MuJoCo's threaded rollout, float64) and
MuJoCo Warp (:class:`bmi.sim.mujoco_warp.MujocoWarpSimulator`, a GPU or Warp's CPU
device, float32). ``bmi.sim.make_simulator`` builds the one ``env.backend`` names.

- ``reset(env_ids, qpos, qvel)``: put a subset of robots in given states;
- ``step(targets)``: hold PD targets ``(N, nu)`` for ``decimation`` physics steps and
  return ``(N,)`` bool, the robots that diverged (unstable accelerations, a non-finite
  state, or, on Warp, a contact or constraint buffer overflow);
- ``set_body_mass(env_ids, body, mass)``: per-robot mass (domain randomisation; the
  body's inertia scales with it), and ``body_mass(body)`` ``(N,)`` float64, the masses the
  physics uses (the evaluation records it);
- ``add_base_velocity(env_ids, dv)``: an instantaneous push;
- read-only views ``qpos (N, nq)``, ``qvel (N, nv)``, ``sensordata (N, nsensordata)``
  and ``sensor(name)``, the column slice of one sensor in ``sensordata``. ``sensordata``
  holds the sensors MuJoCo computed at the start of the last physics step (so forces are
  those applied during it); after ``reset`` the reset robots' rows are recomputed at
  their new state and the others keep theirs.
"""

from __future__ import annotations

from typing import Protocol

import torch


class Simulator(Protocol):
    """A batch of robots with one model; see the module docstring."""

    num_envs: int
    decimation: int
    physics_dt: float
    nq: int
    nv: int
    nu: int
    device: torch.device

    @property
    def qpos(self) -> torch.Tensor: ...

    @property
    def qvel(self) -> torch.Tensor: ...

    @property
    def sensordata(self) -> torch.Tensor: ...

    def sensor(self, name: str) -> slice: ...

    def reset(self, env_ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None: ...

    def step(self, targets: torch.Tensor) -> torch.Tensor: ...

    def set_body_mass(self, env_ids: torch.Tensor, body: str, mass: torch.Tensor) -> None: ...

    def body_mass(self, body: str) -> torch.Tensor: ...

    def add_base_velocity(self, env_ids: torch.Tensor, dv: torch.Tensor) -> None: ...

    def close(self) -> None: ...
