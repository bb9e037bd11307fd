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


TRACKED_BODIES: tuple[str, ...] = ("base", "left_foot", "right_foot", "left_hand", "right_hand")
"""Bodies whose heights the tracking terminations compare with the reference's."""


def pose_heights(model: mujoco.MjModel, data: mujoco.MjData, qpos: np.ndarray,
                 bodies: tuple[str, ...] = TRACKED_BODIES) -> tuple[np.ndarray, np.ndarray]:
    """Sole heights ``(M, 2)`` and body-frame heights ``(M, len(bodies))`` of poses ``(M, nq)``.

    One ``mj_kinematics`` per pose; the sole boxes' corners are computed for all poses
    at once. Translating a pose's base by ``h`` adds ``h`` to every height.
    """
    geoms = [model.geom(name).id for name in FOOT_GEOMS]
    body_ids = [model.body(name).id for name in bodies]
    m = len(qpos)
    centre, rot = np.empty((m, 2, 3)), np.empty((m, 2, 3, 3))
    heights = np.empty((m, len(body_ids)))
    for k in range(m):
        data.qpos[:] = qpos[k]
        mujoco.mj_kinematics(model, data)
        centre[k] = data.geom_xpos[geoms]
        rot[k] = data.geom_xmat[geoms].reshape(2, 3, 3)
        heights[k] = data.xpos[body_ids, 2]
    corners = _CORNERS[None, None] * model.geom_size[geoms][None, :, None]  # (1, 2, 8, 3)
    z = centre[..., None, 2] + np.einsum("fcj,mfj->mfc", corners[0], rot[:, :, 2])
    return z.min(axis=-1), heights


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


GRAVITY = 9.81
"""m/s^2."""


def contact_or_flight(height: np.ndarray, velocity: np.ndarray, floor: np.ndarray,
                      contact_velocity: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One step of a base height in contact or in ballistic flight. Shapes ``(E,)``.

    From ``height`` and vertical ``velocity``, fly one step (``v -= g dt``, ``h += v dt``);
    if that stays above this step's ``floor`` height the base is in flight, otherwise it
    is on the floor and takes this step's ``contact_velocity``.
    """
    v = velocity - GRAVITY * dt
    flying = height + v * dt > floor
    return (np.where(flying, height + v * dt, floor),
            np.where(flying, v, contact_velocity))
