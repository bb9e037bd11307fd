"""Start states shared by the simulator tests."""

from __future__ import annotations

import mujoco
import torch

from bmi.robot.kinematics import default_joint_pos, floor_height


def standing(model: mujoco.MjModel, n: int) -> tuple[torch.Tensor, torch.Tensor]:
    """``(qpos (n, nq), qvel (n, nv))`` float64: the default pose, feet 2 mm above the floor.

    The default pose has every joint off its limits (the knees' lower limit included),
    which the Warp parity tests need: float32 rounding switches limit rows on and off.
    """
    data = mujoco.MjData(model)
    qpos = model.qpos0.copy()
    qpos[7:] = default_joint_pos()
    qpos[2] = floor_height(model, data, qpos, 0.002)
    return (torch.from_numpy(qpos).repeat(n, 1),
            torch.zeros(n, model.nv, dtype=torch.float64))
