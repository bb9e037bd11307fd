"""CPU backend of :class:`bmi.sim.simulator.Simulator`: MuJoCo's threaded rollout.

One policy step of the whole batch is one call of ``mujoco.rollout`` over ``N`` initial
states, ``decimation`` physics steps each, on a persistent pool of ``nthread`` threads
(one per core by default). Each robot has its own ``MjModel`` copy so that masses can
differ (domain randomisation); they share one size signature, as rollout requires.

State layout: MuJoCo's ``mjSTATE_FULLPHYSICS`` vector per robot, ``[time, qpos, qvel]``
for this model (no actuator or plugin state). The solver's warm start is zero at the
first physics step of every policy step, so a robot's trajectory never depends on which
thread ran it or on its neighbours: runs are bit-reproducible.

Divergence: rollout stops stepping a robot when MuJoCo detects an instability (its
bad-acceleration warning) and repeats that robot's last state, so a robot whose time did
not advance by ``decimation * dt``, or whose state is not finite, is reported as diverged.

``sensordata`` holds the sensors of the last physics step of the last ``step`` (MuJoCo
computes them at the start of that step: forces are the ones applied during it); after
``reset`` the reset robots' rows are recomputed at their new state.

Tensors: the protocol speaks torch. The state lives in NumPy arrays that ``rollout``
writes in place; ``qpos``, ``qvel`` and ``sensordata`` are float64 CPU tensors sharing
their memory (``torch.from_numpy``, made once), and the arguments are read through
``np.asarray`` (no copy for float64 CPU tensors).
"""

from __future__ import annotations

import contextlib
import copy
import os

import mujoco
import numpy as np
import torch
from mujoco import rollout

from bmi.errors import BmiError
from bmi.sim.model_names import ModelNames

_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


def _host(x: torch.Tensor | np.ndarray, dtype: type = np.float64) -> np.ndarray:
    """``x`` as a NumPy array of ``dtype`` (shares memory when it already is one on the CPU)."""
    if isinstance(x, torch.Tensor):
        x = x.detach().cpu()
    return np.asarray(x, dtype=dtype)


class MujocoCpuSimulator:
    """A batch of ``num_envs`` copies of one MuJoCo model.

    Args:
        model: the compiled model (not modified; each robot gets a copy).
        num_envs: N > 0.
        decimation: physics steps per ``step`` call.
        nthread: worker threads; 0 means one per available core.
    """

    def __init__(self, model: mujoco.MjModel, num_envs: int, decimation: int,
                 nthread: int = 0) -> None:
        if num_envs <= 0:
            raise BmiError(f"num_envs must be positive, got {num_envs}")
        if decimation <= 0:
            raise BmiError(f"decimation must be positive, got {decimation}")
        self.num_envs, self.decimation = num_envs, decimation
        self.physics_dt = float(model.opt.timestep)
        self.nq, self.nv, self.nu = model.nq, model.nv, model.nu
        self.nthread = nthread or len(os.sched_getaffinity(0))
        self._base = model
        self._models = [copy.copy(model) for _ in range(num_envs)]
        self._datas = [mujoco.MjData(model) for _ in range(self.nthread)]
        self._scratch = mujoco.MjData(model)
        self._pool = rollout.Rollout(nthread=self.nthread)
        nstate = mujoco.mj_stateSize(model, _SPEC)
        if nstate != 1 + self.nq + self.nv:
            raise BmiError(f"model has state beyond time, qpos and qvel ({nstate} values)")
        self._state = np.zeros((num_envs, nstate))
        self._ctrl = np.zeros((num_envs, decimation, self.nu))
        self._warmstart = np.zeros((num_envs, self.nv))
        self._out_state = np.zeros((num_envs, decimation, nstate))
        self._out_sensor = np.zeros((num_envs, decimation, model.nsensordata))
        self._sensordata = np.zeros((num_envs, model.nsensordata))
        self.device = torch.device("cpu")
        self._state_t = torch.from_numpy(self._state)
        self._sensordata_t = torch.from_numpy(self._sensordata)
        self._names = ModelNames(model)
        data = mujoco.MjData(model)
        mujoco.mj_resetData(model, data)
        self.reset(torch.arange(num_envs), torch.from_numpy(np.tile(data.qpos, (num_envs, 1))),
                   torch.zeros(num_envs, self.nv, dtype=torch.float64))

    # ----------------------------------------------------------------------- reading
    @property
    def qpos(self) -> torch.Tensor:
        """``(N, nq)`` view: base position, base quaternion w, x, y, z, joints."""
        return self._state_t[:, 1:1 + self.nq]

    @property
    def qvel(self) -> torch.Tensor:
        """``(N, nv)`` view: base linear velocity (world), angular (body), joints."""
        return self._state_t[:, 1 + self.nq:]

    @property
    def sensordata(self) -> torch.Tensor:
        """``(N, nsensordata)``, see the module docstring."""
        return self._sensordata_t

    def sensor(self, name: str) -> slice:
        """Columns of sensor ``name`` in ``sensordata``."""
        return self._names.sensor(name)

    # ----------------------------------------------------------------------- writing
    def reset(self, env_ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None:
        """Set robots ``env_ids`` to ``qpos (n, nq)``, ``qvel (n, nv)`` at time 0."""
        env_ids = _host(env_ids, np.int64)
        qpos, qvel = _host(qpos), _host(qvel)
        if qpos.shape != (len(env_ids), self.nq) or qvel.shape != (len(env_ids), self.nv):
            raise BmiError(f"reset of {len(env_ids)} robots needs qpos ({len(env_ids)}, "
                           f"{self.nq}) and qvel ({len(env_ids)}, {self.nv}), got "
                           f"{qpos.shape} and {qvel.shape}")
        self._state[env_ids, 0] = 0.0
        self._state[env_ids, 1:1 + self.nq] = qpos
        self._state[env_ids, 1 + self.nq:] = qvel
        self._refresh_sensors(env_ids)

    def _refresh_sensors(self, env_ids: np.ndarray) -> None:
        d = self._scratch
        for i in env_ids:
            m = self._models[i]
            mujoco.mj_setState(m, d, self._state[i], _SPEC)
            d.ctrl[:] = self._ctrl[i, -1]
            mujoco.mj_forward(m, d)
            self._sensordata[i] = d.sensordata

    def set_body_mass(self, env_ids: torch.Tensor, body: str, mass: torch.Tensor) -> None:
        """Set ``body``'s mass to ``mass (n,)`` kg in robots ``env_ids``."""
        body_id = self._names.body(body)
        for i, value in zip(_host(env_ids, np.int64), _host(mass), strict=True):
            if not value > 0:
                raise BmiError(f"body mass must be positive, got {value} for robot {i}")
            model = self._models[i]
            scale = value / self._base.body_mass[body_id]
            model.body_mass[body_id] = value
            model.body_inertia[body_id] = self._base.body_inertia[body_id] * scale

    def body_mass(self, body: str) -> torch.Tensor:
        """``(N,)`` float64 current mass of ``body`` in every robot, kg."""
        body_id = self._names.body(body)
        return torch.tensor([m.body_mass[body_id] for m in self._models], dtype=torch.float64)

    def add_base_velocity(self, env_ids: torch.Tensor, dv: torch.Tensor) -> None:
        """Add ``dv (n, 3)`` m/s (world frame) to the free base's linear velocity."""
        self._state[_host(env_ids, np.int64), 1 + self.nq:1 + self.nq + 3] += _host(dv)

    def step(self, targets: torch.Tensor) -> torch.Tensor:
        """Hold PD ``targets (N, nu)`` for ``decimation`` physics steps.

        Returns ``(N,)`` bool, the robots that diverged (their state is not usable).
        """
        if tuple(targets.shape) != (self.num_envs, self.nu):
            raise BmiError(f"targets must be ({self.num_envs}, {self.nu}), "
                           f"got {tuple(targets.shape)}")
        self._ctrl[:] = _host(targets)[:, None, :]
        start = self._state[:, 0].copy()
        self._warmstart[:] = 0.0
        self._pool.rollout(self._models, self._datas, self._state, self._ctrl,
                           control_spec=mujoco.mjtState.mjSTATE_CTRL.value, skip_checks=True,
                           nstep=self.decimation, initial_warmstart=self._warmstart,
                           state=self._out_state, sensordata=self._out_sensor)
        self._state[:] = self._out_state[:, -1]
        self._sensordata[:] = self._out_sensor[:, -1]
        expected = start + self.decimation * self.physics_dt
        return torch.from_numpy(~(np.isfinite(self._state).all(axis=1)
                                  & np.isclose(self._state[:, 0], expected, rtol=0,
                                               atol=0.5 * self.physics_dt)))

    def close(self) -> None:
        """Stop the thread pool."""
        if self._pool is not None:
            self._pool.close()
            self._pool = None  # type: ignore[assignment]

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # interpreter shutdown
            self.close()
