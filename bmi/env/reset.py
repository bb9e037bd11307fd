"""Reference-state initialisation (DeepMimic, FLD's tracking): a robot starts as its target.

Joints at the target's joint positions (clipped to their ranges) with zero velocity;
base orientation with zero yaw whose projected gravity is the target's; base linear and
angular velocity the target's (the linear one rotated to the world frame, as MuJoCo's
free joint wants); base height such that the lowest foot corner is ``clearance`` above
the floor.
"""

from __future__ import annotations

import mujoco
import torch

from bmi.motion import layout
from bmi.motion.rotations import quat_from_gravity, quat_rotate
from bmi.robot.kinematics import pose_heights


def reference_state(model: mujoco.MjModel, target: torch.Tensor,
                    clearance: float) -> tuple[torch.Tensor, torch.Tensor]:
    """``(qpos (n, nq), qvel (n, nv))`` float64 of robots started on targets ``(n, 27)``,
    on the targets' device."""
    target = target.double()
    n = len(target)
    quat = quat_from_gravity(target[:, layout.GRAVITY])
    low, high = (torch.from_numpy(model.jnt_range[1:, k]).to(target.device) for k in (0, 1))
    joints = torch.minimum(torch.maximum(target[:, layout.JOINT_POS], low), high)
    qpos = torch.cat([torch.zeros(n, 3, dtype=torch.float64, device=target.device), quat,
                      joints], dim=1)
    qpos[:, 2] = clearance - pose_heights(model, qpos)[0].amin(dim=1)
    qvel = torch.cat([quat_rotate(quat, target[:, layout.LIN_VEL]), target[:, layout.ANG_VEL],
                      torch.zeros(n, model.nu, dtype=torch.float64, device=target.device)],
                     dim=1)
    return qpos, qvel
