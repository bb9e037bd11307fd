"""Kinematic replay of 27-d latent states, which hold no base position.

A latent state (v_b, w_b, g_b, q) gives the joints, the base's tilt and its base-frame
velocities. ``replay`` rebuilds whole poses from a sequence of them:

- orientation: the tilt whose projected gravity is g, turned by the heading that the
  base's world-frame yaw rate integrates to (the heading starts at 0);
- horizontal position: the world-frame base velocity, integrated from 0;
- height, contact or ballistic flight: the floor height of a frame is the base height
  that puts its lowest foot corner on the floor. In contact the base is at the floor
  height and moves up at the state's own world-frame vertical velocity; between frames
  it flies ballistically (``v -= g dt``, then ``h += v dt``) until that would put a foot
  below the floor, when it is in contact again. A velocity error in stance therefore
  lifts the robot by ``v^2 / 2g`` at most (0.5 mm for 0.1 m/s), while a take-off at
  jumping speed flies.

Replaying the dataset's own 27-d states this way reproduces the motion metrics of its
recorded base positions (kick time 35.0 vs 35.1 %, kick height 0.328 vs 0.326 m, jump
time 32.2 vs 32.5 %; ``tests/eval/test_replay.py`` checks this on the real dataset), so
a decoded reference, which has no positions, is measured with the same yardstick as the
data and the robot.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np
import torch

from bmi.motion import layout
from bmi.motion.rotations import quat_from_gravity, quat_rotate
from bmi.robot.kinematics import contact_or_flight, pose_heights


class Replay(NamedTuple):
    """Poses ``qpos (E, T, nq)`` and the sole heights of both feet ``(E, T, 2)``, m."""

    qpos: np.ndarray
    sole_heights: np.ndarray


def _heading(yaw: torch.Tensor) -> torch.Tensor:
    zeros = torch.zeros_like(yaw)
    return torch.stack([torch.cos(yaw / 2), zeros, zeros, torch.sin(yaw / 2)], dim=-1)


def _quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Quaternion product ``a b``, w, x, y, z; shapes ``(N, 4)``."""
    w1, v1, w2, v2 = a[:, :1], a[:, 1:], b[:, :1], b[:, 1:]
    return torch.cat([w1 * w2 - (v1 * v2).sum(-1, keepdim=True),
                      w1 * v2 + w2 * v1 + torch.linalg.cross(v1, v2, dim=-1)], dim=-1)


def _exclusive_cumsum(x: torch.Tensor) -> torch.Tensor:
    """Along dim 1: ``out[:, t] = sum_{k < t} x[:, k]``."""
    return torch.cumsum(x, dim=1) - x


def replay(model: mujoco.MjModel, states: np.ndarray | torch.Tensor, dt: float) -> Replay:
    """Poses and sole heights of latent-state sequences. ``states``: ``(E, T, 27)`` or ``(T, 27)``.

    See the module docstring for how the base pose is rebuilt.
    """
    s = torch.as_tensor(states).double()
    single = s.dim() == 2
    if single:
        s = s[None]
    e, t, _ = s.shape
    flat = s.reshape(e * t, -1)
    tilt = quat_from_gravity(flat[:, layout.GRAVITY])
    # yaw rate and velocities in the world frame: their z parts do not depend on heading
    w_z = quat_rotate(tilt, flat[:, layout.ANG_VEL])[:, 2].view(e, t)
    yaw = _exclusive_cumsum(w_z * dt)
    quat = _quat_mul(_heading(yaw.reshape(-1)), tilt)
    v_w = quat_rotate(quat, flat[:, layout.LIN_VEL]).view(e, t, 3)
    qpos = torch.zeros(e, t, model.nq, dtype=torch.float64)
    qpos[..., :2] = _exclusive_cumsum(v_w[..., :2] * dt)
    qpos[..., 3:7] = quat.view(e, t, 4)
    qpos[..., 7:] = s[..., layout.JOINT_POS]
    # sole heights with the base at height 0; a base height h adds h to both
    soles = pose_heights(model, qpos.reshape(e * t, -1))[0].reshape(e, t, 2)
    floor = -soles.amin(dim=2)  # (E, T) base height with the lowest corner on the floor
    v_z = v_w[..., 2]
    height = torch.empty(e, t, dtype=torch.float64)
    h, v = floor[:, 0], v_z[:, 0]
    height[:, 0] = h
    for k in range(1, t):
        h, v = contact_or_flight(h, v, floor[:, k], v_z[:, k], dt)
        height[:, k] = h
    qpos[..., 2] = height
    out = Replay(qpos.numpy(), (soles + height[..., None]).numpy())
    return Replay(out.qpos[0], out.sole_heights[0]) if single else out
