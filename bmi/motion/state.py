"""The robot's 27-d latent state from MuJoCo's generalised coordinates.

MuJoCo's free joint stores the base linear velocity in the world frame (``qvel[0:3]``)
and the angular velocity in the base frame (``qvel[3:6]``); the dataset and the latent
model use both in the base frame, so only the linear one is rotated.
"""

from __future__ import annotations

import torch

from bmi.motion.rotations import projected_gravity, quat_rotate_inverse


def robot_state(qpos: torch.Tensor, qvel: torch.Tensor) -> torch.Tensor:
    """``(v_base, w_base, g_base, q)``. Shape: ``qpos (N, 25), qvel (N, 24) -> (N, 27)``."""
    quat = qpos[:, 3:7]
    return torch.cat([quat_rotate_inverse(quat, qvel[:, :3]), qvel[:, 3:6],
                      projected_gravity(quat), qpos[:, 7:]], dim=1)
