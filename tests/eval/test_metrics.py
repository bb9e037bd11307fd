"""Motion metrics against hand-computed values."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from bmi.motion.metrics import (
    foot_heights,
    jump_time_pct,
    kick_metrics,
    kicking_foot,
    saturation_pct,
    tracking_errors,
)
from bmi.robot.kinematics import default_joint_pos, floor_height, load_model


def test_kick_metrics_hand_computed() -> None:
    # right foot (1) kicks twice: peaks 0.2 and 0.1; left foot at 0.01 then 0.03 meanwhile
    h = np.zeros((10, 2))
    h[:, 1] = [0, 0.1, 0.2, 0.06, 0, 0, 0.1, 0, 0, 0]
    h[[1, 2, 3], 0] = 0.01
    h[6, 0] = 0.03
    h[8, 1] = 0.05  # at the threshold: not above it, no kick
    out = kick_metrics(h, foot=1, threshold=0.05)
    assert out["kick_time_pct"] == pytest.approx(40.0)  # steps 1, 2, 3, 6
    assert out["kick_count"] == 2.0
    assert out["kick_height"] == pytest.approx((0.2 + 0.1) / 2)
    assert out["standing_foot_height"] == pytest.approx((0.01 * 3 + 0.03) / 4)
    none = kick_metrics(np.zeros((5, 2)), foot=0, threshold=0.05)
    assert none["kick_time_pct"] == 0.0 and math.isnan(none["kick_height"])


def test_jump_time_and_kicking_foot() -> None:
    h = np.array([[0.0, 0.0], [0.03, 0.05], [0.1, 0.01], [0.04, 0.04], [0.02, 0.3]])
    assert jump_time_pct(h, 0.02) == pytest.approx(40.0)  # steps 1, 3; 4 is on the line
    assert kicking_foot(np.array([[0.0, 0.1], [0.02, 0.0]])) == 1
    assert math.isnan(jump_time_pct(np.zeros((0, 2)), 0.02))


def test_tracking_errors_and_saturation() -> None:
    actual, target = np.zeros((2, 27)), np.zeros((2, 27))
    actual[:, 0] = 3.0
    actual[:, 1] = 4.0  # |dv| = 5
    actual[:, 9:] = 0.1  # joints 0.1 rad off
    err = tracking_errors(actual, target)
    assert err["base_vel_error"] == pytest.approx(5.0)
    assert err["joint_rmse"] == pytest.approx(0.1)
    assert err["state_mse"] == pytest.approx((9 + 16 + 18 * 0.01) / 27)
    torque = np.array([[34.0, 10.0], [-33.9, 71.5]])
    assert saturation_pct(torque, np.array([34.0, 72.0]), 0.99) == pytest.approx(75.0)


def test_foot_heights_of_a_pose_on_the_floor() -> None:
    model = load_model()
    qpos = model.qpos0.copy()
    qpos[7:] = default_joint_pos()
    qpos[2] = floor_height(model, mujoco.MjData(model), qpos, 0.1)
    h = foot_heights(model, qpos[None])
    assert h.shape == (1, 2) and h.min() == pytest.approx(0.1, abs=1e-9)
