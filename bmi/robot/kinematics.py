"""Small kinematic helpers on the MuJoCo model: loading it, feet, placing it on the floor."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np

from bmi.robot.constants import DEFAULT_POSE, FOOT_GEOMS, JOINT_NAMES, MJCF_PATH

_CORNERS = np.array(list(itertools.product([-1.0, 1.0], repeat=3)))


def load_model() -> mujoco.MjModel:
    """The robot scene of ``bmi/robot/mit_humanoid.xml``."""
    return mujoco.MjModel.from_xml_path(str(MJCF_PATH))


def joint_qpos_index(model: mujoco.MjModel) -> np.ndarray:
    """``qpos`` addresses of ``JOINT_NAMES``, in that order. Shape ``(18,)``."""
    return np.array([model.jnt_qposadr[model.joint(n).id] for n in JOINT_NAMES])


def actuator_order_ok(model: mujoco.MjModel) -> bool:
    """Whether actuator i drives ``JOINT_NAMES[i]`` (targets are passed in that order)."""
    return [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)] == list(
        JOINT_NAMES)


def default_joint_pos() -> np.ndarray:
    """FLD's default pose in ``JOINT_NAMES`` order. Shape ``(18,)``."""
    return np.array([DEFAULT_POSE[n] for n in JOINT_NAMES])


def sole_heights(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Height of each foot box's lowest corner, left and right (after ``mj_kinematics``).

    Shape ``(2,)``, m.
    """
    out = np.empty(len(FOOT_GEOMS))
    for k, name in enumerate(FOOT_GEOMS):
        g = model.geom(name).id
        rot = data.geom_xmat[g].reshape(3, 3)
        out[k] = (data.geom_xpos[g] + (_CORNERS * model.geom_size[g]) @ rot.T)[:, 2].min()
    return out


def lowest_foot_point(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Height of the lowest corner of the two foot boxes (after ``mj_kinematics``), m."""
    return float(sole_heights(model, data).min())


def floor_height(model: mujoco.MjModel, data: mujoco.MjData, qpos: np.ndarray,
                 clearance: float = 0.0) -> float:
    """Base height that puts the lowest foot point of ``qpos`` at ``clearance`` above 0."""
    data.qpos[:] = qpos
    data.qpos[2] = 0.0
    mujoco.mj_kinematics(model, data)
    return clearance - lowest_foot_point(model, data)
