"""Poses to the dataset's columns: base-frame velocities, joint order, trajectories."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from bmi.data import format as fmt
from bmi.retarget.motion_data import cut, poses_to_raw, trajectory_starts
from bmi.robot import DATASET_JOINT_ORDER, JOINT_NAMES
from bmi.robot.kinematics import load_model

DT = 0.02


def test_columns_by_hand() -> None:
    """The base faces about +y (yaw 90 deg, turning at 0.5 rad/s about z) and moves at
    1 m/s along world +x; joint j moves at 0.1 j rad/s. In the base frame the velocity is
    about (0, -1, 0) (world +x is the base's right), the turn (0, 0, 0.5), gravity
    (0, 0, -1); quaternion x y z w; joints in Isaac Gym's order."""
    model = load_model()
    t = np.arange(5) * DT
    yaw = math.pi / 2 + 0.5 * t
    qpos = np.zeros((5, model.nq))
    qpos[:, 0] = t
    qpos[:, 2] = 0.7
    qpos[:, 3], qpos[:, 6] = np.cos(yaw / 2), np.sin(yaw / 2)
    qpos[:, 7:] = 0.1 * np.arange(18)[None, :] * t[:, None]
    raw = poses_to_raw(model, qpos, DT).double()
    assert raw.shape == (3, 52)
    np.testing.assert_allclose(raw[:, fmt.BASE_POS], qpos[1:-1, :3], atol=1e-6)
    np.testing.assert_allclose(raw[:, fmt.BASE_QUAT], qpos[1:-1][:, [4, 5, 6, 3]], atol=1e-6)
    # world velocity (1, 0, 0) exactly (a straight line), in each middle frame's base
    # frame: (cos yaw, -sin yaw, 0)
    mid = yaw[1:-1]
    np.testing.assert_allclose(raw[:, fmt.BASE_LIN_VEL],
                               np.stack([np.cos(mid), -np.sin(mid), 0 * mid], 1), atol=1e-6)
    np.testing.assert_allclose(raw[:, fmt.BASE_ANG_VEL], np.tile([0, 0, 0.5], (3, 1)),
                               atol=1e-5)
    np.testing.assert_allclose(raw[:, fmt.PROJECTED_GRAVITY], np.tile([0, 0, -1], (3, 1)),
                               atol=1e-6)
    order = [JOINT_NAMES.index(n) for n in DATASET_JOINT_ORDER]
    np.testing.assert_allclose(raw[:, fmt.JOINT_POS], qpos[1:-1, 7:][:, order], atol=1e-6)
    np.testing.assert_allclose(raw[0, fmt.JOINT_VEL], 0.1 * np.array(order), atol=1e-5)


def test_trajectories_start_at_spread_phases() -> None:
    assert trajectory_starts(4, 40.0) == [0, 10, 20, 30]
    assert trajectory_starts(3, 10.0) == [0, 3, 7]
    rows = torch.arange(30.0)[:, None].repeat(1, 52)
    out = cut(rows, [0, 5], 10)
    assert out.shape == (2, 10, 52) and float(out[1, 0, 0]) == 5.0
    with pytest.raises(ValueError, match="cannot hold a trajectory of 10 steps from row 25"):
        cut(rows, [0, 25], 10)
