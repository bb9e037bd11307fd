"""Poses to motion files in the dataset's format, and cutting them into trajectories.

The columns are FLD's (``bmi.data.format``): base position, quaternion x y z w, base-frame
linear and angular velocity, projected gravity, joints and joint velocities in Isaac
Gym's order. Velocities are the central finite differences of the poses
(``mj_differentiatePos`` over 2 dt: world-frame linear, body-frame angular, joint rates),
turned into the base frame by the env's own state function, the convention the dataset's
columns pass (tests/env/test_conventions.py).
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch

from bmi.motion.state import robot_state
from bmi.robot import MODEL_TO_DATASET


def central_velocities(model: mujoco.MjModel, qpos: np.ndarray, dt: float) -> np.ndarray:
    """``qvel`` of the inner frames. ``(T, nq) -> (T - 2, nv)``."""
    out = np.zeros((len(qpos) - 2, model.nv))
    for t in range(1, len(qpos) - 1):
        mujoco.mj_differentiatePos(model, out[t - 1], 2 * dt, qpos[t - 1], qpos[t + 1])
    return out


def poses_to_raw(model: mujoco.MjModel, qpos: np.ndarray, dt: float) -> torch.Tensor:
    """Dataset rows of the inner frames of a pose sequence. ``(T, 25) -> (T - 2, 52)``."""
    inner = torch.from_numpy(qpos[1:-1])
    qvel = torch.from_numpy(central_velocities(model, qpos, dt))
    state = robot_state(inner, qvel)
    idx = list(MODEL_TO_DATASET)
    quat = inner[:, 3:7]
    return torch.cat([inner[:, :3], quat[:, 1:4], quat[:, 0:1], state[:, :9],
                      inner[:, 7:][:, idx], qvel[:, 6:][:, idx]], dim=1).float()


def trajectory_starts(trajectories: int, period_frames: float) -> list[int]:
    """Start frames of the trajectories: spread over one cycle of the loop, so that they
    begin at different phases (as the dataset's trajectories do)."""
    return [round(k * period_frames / trajectories) for k in range(trajectories)]


def cut(raw: torch.Tensor, starts: list[int], steps: int) -> torch.Tensor:
    """Trajectories ``[len(starts), steps, 52]`` of consecutive rows of ``raw (F, 52)``."""
    if max(starts) + steps > len(raw):
        raise ValueError(f"{len(raw)} rows cannot hold a trajectory of {steps} steps from "
                         f"row {max(starts)}")
    return torch.stack([raw[s:s + steps] for s in starts])
