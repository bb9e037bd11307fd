"""reference_state: the robot's start from a 27-d target, by hand."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch

from bmi.env.reset import reference_state
from bmi.motion import layout
from bmi.robot.kinematics import default_joint_pos, load_model, lowest_foot_point


def test_joints_in_range_base_velocities_to_world_and_feet_on_the_floor() -> None:
    model = load_model()
    target = torch.zeros(2, layout.STATE_DIM, dtype=torch.float64)
    target[:, layout.JOINT_POS] = torch.from_numpy(default_joint_pos())
    target[:, layout.GRAVITY] = torch.tensor([0.0, 0.0, -1.0])
    target[0, 9] = 10.0  # far above joint 0's upper limit
    target[1, 9] = -10.0  # far below its lower limit
    # robot 1 is pitched: gravity in the base frame along +x and -z
    s = np.sin(0.3)
    target[1, layout.GRAVITY] = torch.tensor([s, 0.0, -np.cos(0.3)], dtype=torch.float64)
    target[1, layout.LIN_VEL] = torch.tensor([1.0, 0.0, 0.0])
    target[:, layout.ANG_VEL] = torch.tensor([0.1, 0.2, 0.3])
    qpos, qvel = reference_state(model, target, clearance=0.01)
    low, high = model.jnt_range[1]
    assert qpos[0, 7] == high and qpos[1, 7] == low
    np.testing.assert_allclose(qpos[:, 8:], np.tile(default_joint_pos()[1:], (2, 1)))
    np.testing.assert_allclose(qpos[0, 3:7], [1, 0, 0, 0], atol=1e-12)  # upright
    # base-frame linear velocity into the world frame; angular stays in the base frame
    np.testing.assert_allclose(qvel[0, :3], [0, 0, 0], atol=1e-12)
    assert np.linalg.norm(qvel[1, :3]) == pytest.approx(1.0)
    assert abs(qvel[1, 2]) == pytest.approx(s, abs=1e-9)  # pitched 0.3 rad: a vertical part
    np.testing.assert_allclose(qvel[:, 3:6], [[0.1, 0.2, 0.3]] * 2)
    np.testing.assert_array_equal(qvel[:, 6:], 0.0)
    data = mujoco.MjData(model)
    for i in range(2):  # the lowest foot corner 1 cm above the floor
        data.qpos[:] = qpos[i]
        mujoco.mj_kinematics(model, data)
        assert lowest_foot_point(model, data) == pytest.approx(0.01, abs=1e-9)
