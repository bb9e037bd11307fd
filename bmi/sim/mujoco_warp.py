"""MuJoCo Warp backend of :class:`bmi.sim.simulator.Simulator`: every robot on one device.

The robots are the ``nworld`` worlds of one ``mujoco_warp`` model and data, on a CUDA
device or on Warp's CPU device (slow, for tests). State never leaves the device:
``qpos``, ``qvel`` and ``sensordata`` are float32 torch tensors sharing Warp's memory
(``wp.to_torch``, made once); targets, resets, pushes and masses are written into those
arrays in place, on the stream torch uses, so Warp and torch work stay in order.

One ``step`` is ``decimation`` calls of ``mujoco_warp.step`` with the targets held. On a
CUDA device with ``cuda_graph`` the loop is captured once as a CUDA graph and replayed
(the graph holds array addresses: every array is allocated before the capture and only
written in place after it).

Matching the CPU backend (``bmi.sim.mujoco_cpu``), so that both give one trajectory:

- the solver's warm start is zeroed at the first physics step of every policy step
  (Warp would keep it between steps);
- per-robot masses are batched model fields (``body_mass`` and ``body_inertia`` with a
  leading dimension of N), the inertia scaled with the mass;
- ``sensordata`` after ``reset``: the reset robots' rows are recomputed at their new
  state (``forward`` with the last targets), the other robots keep their step's rows;
- divergence: a robot whose position, velocity or acceleration is not finite or exceeds
  MuJoCo's instability bound (``mjMAXVAL``, 1e10: the CPU engine's checks), or
  whose contact or constraint buffers overflowed (Warp's sticky per-world ``overflow``
  flag, cleared by ``reset``) is reported diverged. Unlike the CPU engine, Warp keeps
  stepping such a robot; the environment restarts it.

Buffer sizes come from the ``env.warp`` params: ``njmax`` constraint rows per robot, and
``nconmax`` contacts per robot on average (Warp pools ``N * nconmax`` contacts for the
batch); a robot that needs more overflows and is reported diverged, so too small a buffer
shows up as divergence in the training log (``Sim/diverged``).

Warp compiles its kernels on first use (about 2 minutes on its CPU device, less on a
GPU) into its kernel cache (``~/.cache/warp`` or ``WARP_CACHE_PATH``), which later runs
reuse.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch

from bmi.errors import BmiError
from bmi.sim.model_names import ModelNames

MAX_ACCELERATION = 1e10
"""MuJoCo's ``mjMAXVAL``: above it the CPU engine calls an acceleration unstable."""


def _warp() -> tuple[object, object]:
    """``(warp, mujoco_warp)``, or a clear error where the gpu extra is not installed."""
    try:
        import mujoco_warp
        import warp
    except ImportError as exc:
        raise BmiError(f"env.backend 'warp' needs MuJoCo Warp ({exc.name} is not installed): "
                       "install the gpu extra (BMI_EXTRAS=gpu bin/setup)") from None
    return warp, mujoco_warp


class MujocoWarpSimulator:
    """A batch of ``num_envs`` worlds of one MuJoCo model on a Warp device.

    Args:
        model: the compiled model (not modified).
        num_envs: N > 0.
        decimation: physics steps per ``step`` call.
        device: a Warp device name: ``"cuda"``, ``"cuda:1"`` or ``"cpu"``.
        nconmax: contacts per robot the buffers hold.
        njmax: constraint rows per robot the buffers hold.
        cuda_graph: capture the decimation loop as a CUDA graph (CUDA devices only).
    """

    def __init__(self, model: mujoco.MjModel, num_envs: int, decimation: int,
                 device: str = "cuda", nconmax: int = 32, njmax: int = 256,
                 cuda_graph: bool = True) -> None:
        if num_envs <= 0:
            raise BmiError(f"num_envs must be positive, got {num_envs}")
        if decimation <= 0:
            raise BmiError(f"decimation must be positive, got {decimation}")
        wp, mjw = _warp()
        self._wp, self._mjw = wp, mjw
        wp.config.quiet = True
        wp.init()
        try:
            self._wp_device = wp.get_device(device)
        except (RuntimeError, ValueError) as exc:
            raise BmiError(f"Warp has no device {device!r} ({exc})") from None
        self.device = torch.device(wp.device_to_torch(self._wp_device))
        self.num_envs, self.decimation = num_envs, decimation
        self.physics_dt = float(model.opt.timestep)
        self.nq, self.nv, self.nu = model.nq, model.nv, model.nu
        self._base = model
        self._names = ModelNames(model)
        self._stream = (wp.stream_from_torch(torch.cuda.current_stream(self.device))
                        if self.device.type == "cuda" else None)
        with self._scope():
            self._m = mjw.put_model(model, batch_sizes={"body_mass": num_envs,
                                                        "body_inertia": num_envs})
            self._d = mjw.make_data(model, nworld=num_envs, nconmax=nconmax, njmax=njmax)
            self._reset_mask = wp.zeros(num_envs, dtype=bool)
        t = wp.to_torch
        d = self._d
        self._qpos, self._qvel, self._ctrl = t(d.qpos), t(d.qvel), t(d.ctrl)
        self._time, self._qacc, self._warmstart = t(d.time), t(d.qacc), t(d.qacc_warmstart)
        self._sensordata, self._overflow = t(d.sensordata), t(d.overflow)
        self._mass, self._inertia = t(self._m.body_mass), t(self._m.body_inertia)
        self._reset_mask_t = t(self._reset_mask)
        self._graph = None
        if cuda_graph and self.device.type == "cuda":
            self._run_physics()  # compile and load every kernel before the capture
            with self._scope(), wp.ScopedCapture(device=self._wp_device,
                                                 stream=self._stream) as capture:
                self._run_physics()
            self._graph = capture.graph
        everyone = torch.arange(num_envs, device=self.device)
        self.reset(everyone, torch.from_numpy(np.tile(model.qpos0, (num_envs, 1))),
                   torch.zeros(num_envs, self.nv))

    def _scope(self):  # a Warp context manager
        """Warp calls on this simulator's device and on torch's current stream."""
        wp = self._wp
        if self._stream is not None:
            return wp.ScopedStream(self._stream)
        return wp.ScopedDevice(self._wp_device)

    def _run_physics(self) -> None:
        with self._scope():
            for _ in range(self.decimation):
                self._mjw.step(self._m, self._d)

    def _ids(self, env_ids: torch.Tensor) -> torch.Tensor:
        return torch.as_tensor(env_ids, dtype=torch.long).to(self.device)

    def _on(self, x: torch.Tensor | np.ndarray) -> torch.Tensor:
        return torch.as_tensor(x).to(self.device, torch.float32)

    # ----------------------------------------------------------------------- reading
    @property
    def qpos(self) -> torch.Tensor:
        """``(N, nq)`` float32 view: base position, quaternion w, x, y, z, joints."""
        return self._qpos

    @property
    def qvel(self) -> torch.Tensor:
        """``(N, nv)`` float32 view: base linear velocity (world), angular (body), joints."""
        return self._qvel

    @property
    def sensordata(self) -> torch.Tensor:
        """``(N, nsensordata)`` float32, see the module docstring."""
        return self._sensordata

    def sensor(self, name: str) -> slice:
        """Columns of sensor ``name`` in ``sensordata``."""
        return self._names.sensor(name)

    # ----------------------------------------------------------------------- writing
    def reset(self, env_ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None:
        """Set robots ``env_ids`` to ``qpos (n, nq)``, ``qvel (n, nv)`` at time 0.

        Their solver state and overflow flags are cleared (``reset_data`` of those
        worlds), their targets kept, and their sensors recomputed at the new state.
        """
        ids = self._ids(env_ids)
        n = len(ids)
        if tuple(qpos.shape) != (n, self.nq) or tuple(qvel.shape) != (n, self.nv):
            raise BmiError(f"reset of {n} robots needs qpos ({n}, {self.nq}) and qvel "
                           f"({n}, {self.nv}), got {tuple(qpos.shape)} and {tuple(qvel.shape)}")
        if n == 0:
            return
        # reset_data zeroes the reset worlds' targets (kept: put back below); forward
        # recomputes every world's sensors (the others keep their step's values)
        ctrl, sensors = self._ctrl[ids].clone(), self._sensordata.clone()
        self._reset_mask_t.zero_()
        self._reset_mask_t[ids] = True
        with self._scope():
            self._mjw.reset_data(self._m, self._d, reset=self._reset_mask)
        self._ctrl[ids] = ctrl
        self._qpos[ids] = self._on(qpos)
        self._qvel[ids] = self._on(qvel)
        self._time[ids] = 0.0
        with self._scope():
            self._mjw.forward(self._m, self._d)
        keep = ~self._reset_mask_t
        self._sensordata[keep] = sensors[keep]

    def set_body_mass(self, env_ids: torch.Tensor, body: str, mass: torch.Tensor) -> None:
        """Set ``body``'s mass to ``mass (n,)`` kg in robots ``env_ids`` (inertia scaled)."""
        body_id = self._names.body(body)
        mass = torch.as_tensor(mass, dtype=torch.float64).cpu()
        if not bool((mass > 0).all()):
            bad = int((~(mass > 0)).nonzero()[0])
            raise BmiError(f"body mass must be positive, got {float(mass[bad])} for robot "
                           f"{int(torch.as_tensor(env_ids)[bad])}")
        ids = self._ids(env_ids)
        nominal = float(self._base.body_mass[body_id])
        inertia = torch.from_numpy(self._base.body_inertia[body_id].copy())
        self._mass[ids, body_id] = mass.to(self.device, torch.float32)
        self._inertia[ids, body_id] = (mass[:, None] / nominal * inertia).to(
            self.device, torch.float32)

    def body_mass(self, body: str) -> torch.Tensor:
        """``(N,)`` float64 current mass of ``body`` in every robot, kg."""
        body_id = self._names.body(body)
        return self._mass[:, body_id].double()

    def add_base_velocity(self, env_ids: torch.Tensor, dv: torch.Tensor) -> None:
        """Add ``dv (n, 3)`` m/s (world frame) to the free base's linear velocity."""
        self._qvel[self._ids(env_ids), :3] += self._on(dv)

    def step(self, targets: torch.Tensor) -> torch.Tensor:
        """Hold PD ``targets (N, nu)`` for ``decimation`` physics steps.

        Returns ``(N,)`` bool on ``device``, the robots that diverged.
        """
        if tuple(targets.shape) != (self.num_envs, self.nu):
            raise BmiError(f"targets must be ({self.num_envs}, {self.nu}), "
                           f"got {tuple(targets.shape)}")
        self._ctrl.copy_(targets)
        self._warmstart.zero_()
        if self._graph is not None:
            with self._scope():
                self._wp.capture_launch(self._graph, stream=self._stream)
        else:
            self._run_physics()
        stable = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        for x in (self._qpos, self._qvel, self._qacc):  # MuJoCo's checks; NaN fails them
            stable &= (x.abs() < MAX_ACCELERATION).all(1)
        return ~stable | (self._overflow != 0)

    def close(self) -> None:
        """Release the graph (device memory goes with the arrays)."""
        self._graph = None
