"""Conventions cross-check on the real dataset: the env's state function vs its columns.

Every frame of every trajectory of all 13 motions is set as the robot's pose; the
velocities MuJoCo's free joint would have are the central finite differences of
consecutive poses (``mj_differentiatePos``: world-frame linear, body-frame angular), and
``bmi.motion.state.robot_state`` turns them into the latent state the env observes and
rewards. Tolerances (median absolute error over a motion's frames):

- projected gravity: 1e-5 (a function of the quaternion alone; measured about 1e-8);
- base linear velocity, base frame: 0.2 m/s (measured 0.08-0.16; finite differences of
  50 Hz poses are not the simulator's instantaneous velocities); reading MuJoCo's
  world-frame velocity as the base-frame one misses by 1.4 m/s on ``run``;
- base angular velocity, base frame: 1.0 rad/s (measured 0.17-0.84). The pitch axis of
  the dataset's column follows the quaternion closely (correlation with the finite
  difference: median 0.98 over the motions, 0.52 on crossover, 0.81 on jog); its roll
  and yaw axes agree poorly with the finite differences in the base and in the world
  frame alike, a property of the data, so this check is loose.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import torch

from bmi.data.convert import raw_to_full
from bmi.data.fetch import MOTIONS, motion_filename
from bmi.motion import layout
from bmi.motion.state import robot_state
from bmi.robot.kinematics import load_model

DT = 0.02


def _replayed(model: mujoco.MjModel, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(env state, dataset latent columns) for the inner frames of every trajectory."""
    raw = torch.load(path, map_location="cpu", weights_only=True).double()
    states, columns = [], []
    for traj in raw:
        full = raw_to_full(traj).numpy()
        qpos = np.concatenate([full[:, :7], full[:, 16:34]], axis=1)
        qvel = np.zeros((len(full) - 2, model.nv))
        for t in range(1, len(full) - 1):
            mujoco.mj_differentiatePos(model, qvel[t - 1], 2 * DT, qpos[t - 1], qpos[t + 1])
        states.append(robot_state(torch.from_numpy(qpos[1:-1]), torch.from_numpy(qvel)).numpy())
        columns.append(full[1:-1, 7:34])
    return np.concatenate(states), np.concatenate(columns)


def test_env_state_agrees_with_the_dataset_columns(real_dataset: Path) -> None:
    model = load_model()
    pitch = []
    for motion in MOTIONS:
        state, column = _replayed(model, real_dataset / motion_filename(motion))
        err = np.abs(state - column)
        assert np.median(err[:, layout.GRAVITY]) < 1e-5, motion
        assert np.median(err[:, layout.LIN_VEL]) < 0.2, motion
        assert np.median(err[:, layout.ANG_VEL]) < 1.0, motion
        pitch.append(np.corrcoef(state[:, 4], column[:, 4])[0, 1])
        np.testing.assert_array_equal(state[:, layout.JOINT_POS], column[:, layout.JOINT_POS])
    assert np.median(pitch) > 0.95 and min(pitch) > 0.5, pitch


def test_world_frame_velocity_would_fail_the_check(real_dataset: Path) -> None:
    """The check can fail: skipping the rotation into the base frame is caught."""
    model = load_model()
    raw = torch.load(real_dataset / motion_filename("run"), map_location="cpu",
                     weights_only=True).double()
    full = raw_to_full(raw[0]).numpy()
    world = np.zeros((len(full) - 2, 3))
    qpos = np.concatenate([full[:, :7], full[:, 16:34]], axis=1)
    v = np.zeros(model.nv)
    for t in range(1, len(full) - 1):
        mujoco.mj_differentiatePos(model, v, 2 * DT, qpos[t - 1], qpos[t + 1])
        world[t - 1] = v[:3]
    assert np.median(np.abs(world - full[1:-1, 7:10])) > 0.5
