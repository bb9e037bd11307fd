"""Small kinematic helpers on the MuJoCo model: loading it, feet, placing it on the floor."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import torch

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


def _quat_mat(q: torch.Tensor) -> torch.Tensor:
    """Rotation matrices of unit quaternions w, x, y, z. ``(..., 4) -> (..., 3, 3)``."""
    w, x, y, z = q.unbind(-1)
    return torch.stack([
        torch.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        torch.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        torch.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


class BatchKinematics:
    """Forward kinematics of many poses at once, in torch, for this robot's tree.

    Computes what ``mj_kinematics`` computes for the body frames (``xpos``, ``xmat``)
    and geoms (``geom_xpos``, ``geom_xmat``): a free root body and hinge joints through
    the body origins, which is every joint of this model (checked). Runs on the device and
    in the dtype of the poses it is given (the model's constants follow them). Tested
    against MuJoCo to float precision.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        free, hinge = mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_HINGE
        if model.jnt_type[0] != free or model.jnt_bodyid[0] != 1 or np.any(model.jnt_pos):
            raise ValueError("BatchKinematics needs a free root body and joints at the "
                             "body origins")
        self.nbody = model.nbody
        self.parent = model.body_parentid.tolist()
        self.joint = [-1] * model.nbody
        for j in range(1, model.njnt):
            if model.jnt_type[j] != hinge or self.joint[model.jnt_bodyid[j]] >= 0:
                raise ValueError("BatchKinematics needs one hinge joint per body at most")
            self.joint[model.jnt_bodyid[j]] = j
        self.qposadr = model.jnt_qposadr.tolist()
        self.geom_body = model.geom_bodyid.copy()
        axis = torch.from_numpy(model.jnt_axis.copy())
        zero = torch.zeros(len(axis), dtype=torch.float64)
        skew = torch.stack([  # K of each joint axis: K v = axis x v
            torch.stack([zero, -axis[:, 2], axis[:, 1]], -1),
            torch.stack([axis[:, 2], zero, -axis[:, 0]], -1),
            torch.stack([-axis[:, 1], axis[:, 0], zero], -1)], -2)
        self._host = {"pos": torch.from_numpy(model.body_pos.copy()),
                      "rot": _quat_mat(torch.from_numpy(model.body_quat.copy())),
                      "skew": skew, "skew2": skew @ skew,
                      "geom_pos": torch.from_numpy(model.geom_pos.copy()),
                      "geom_rot": _quat_mat(torch.from_numpy(model.geom_quat.copy()))}
        self._on: dict[tuple[torch.device, torch.dtype], dict[str, torch.Tensor]] = {}

    def constants(self, like: torch.Tensor) -> dict[str, torch.Tensor]:
        """The model's constants on ``like``'s device and in its dtype (cached)."""
        key = (like.device, like.dtype)
        if key not in self._on:
            self._on[key] = {k: v.to(like.device, like.dtype) for k, v in self._host.items()}
        return self._on[key]

    def bodies(self, qpos: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Body positions ``(M, nbody, 3)`` and rotations ``(M, nbody, 3, 3)``."""
        c = self.constants(qpos)
        m = len(qpos)
        eye = torch.eye(3, dtype=qpos.dtype, device=qpos.device)
        pos = [torch.zeros(m, 3, dtype=qpos.dtype, device=qpos.device), qpos[:, :3]]
        rot = [eye.expand(m, 3, 3), _quat_mat(qpos[:, 3:7])]
        for b in range(2, self.nbody):
            p = self.parent[b]
            pos.append(pos[p] + rot[p] @ c["pos"][b])
            r = rot[p] @ c["rot"][b]
            j = self.joint[b]
            if j >= 0:  # Rodrigues: R = I + sin q K + (1 - cos q) K^2
                q = qpos[:, self.qposadr[j], None, None]
                r = r @ (eye + torch.sin(q) * c["skew"][j] + (1 - torch.cos(q)) * c["skew2"][j])
            rot.append(r)
        return torch.stack(pos, 1), torch.stack(rot, 1)

    def geoms(self, pos: torch.Tensor, rot: torch.Tensor, ids: list[int]
              ) -> tuple[torch.Tensor, torch.Tensor]:
        """Positions ``(M, G, 3)`` and rotations ``(M, G, 3, 3)`` of geoms ``ids``."""
        c = self.constants(pos)
        body = self.geom_body[ids].tolist()
        gpos = pos[:, body] + (rot[:, body] @ c["geom_pos"][ids, :, None])[..., 0]
        return gpos, rot[:, body] @ c["geom_rot"][ids]


_KINEMATICS: dict[int, tuple[mujoco.MjModel, BatchKinematics]] = {}


def batch_kinematics(model: mujoco.MjModel) -> BatchKinematics:
    """The (cached) ``BatchKinematics`` of ``model``."""
    cached = _KINEMATICS.get(id(model))
    if cached is None or cached[0] is not model:
        cached = (model, BatchKinematics(model))
        _KINEMATICS[id(model)] = cached
    return cached[1]


def pose_heights(model: mujoco.MjModel, qpos: torch.Tensor,
                 bodies: tuple[str, ...] = TRACKED_BODIES) -> tuple[torch.Tensor, torch.Tensor]:
    """Sole heights ``(M, 2)`` and body-frame heights ``(M, len(bodies))`` of poses ``(M, nq)``.

    Batched forward kinematics (``BatchKinematics``) on ``qpos``'s device; the sole
    heights are the lowest corners of the foot boxes. Translating a pose's base by ``h``
    adds ``h`` to every height. A few poses on the CPU (``SMALL_BATCH`` or fewer, a reset's
    handful) go through MuJoCo's own ``mj_kinematics`` one by one instead: the batched
    version costs the same fixed time for 1 pose as for 256.
    """
    if qpos.device.type == "cpu" and len(qpos) <= SMALL_BATCH:
        return _pose_heights_mujoco(model, qpos, bodies)
    kin = batch_kinematics(model)
    geoms = [model.geom(name).id for name in FOOT_GEOMS]
    pos, rot = kin.bodies(qpos)
    centre, grot = kin.geoms(pos, rot, geoms)
    corners = torch.from_numpy(_CORNERS[None] * model.geom_size[geoms][:, None]).to(
        qpos.device, qpos.dtype)  # (2, 8, 3)
    z = centre[..., None, 2] + torch.einsum("fcj,mfj->mfc", corners, grot[:, :, 2])
    heights = pos[:, [model.body(name).id for name in bodies], 2]
    return z.amin(dim=-1), heights


SMALL_BATCH = 16
"""Poses up to which ``pose_heights`` uses MuJoCo's kinematics pose by pose (CPU)."""
_DATA: dict[int, tuple[mujoco.MjModel, mujoco.MjData]] = {}


def _pose_heights_mujoco(model: mujoco.MjModel, qpos: torch.Tensor, bodies: tuple[str, ...]
                         ) -> tuple[torch.Tensor, torch.Tensor]:
    """``pose_heights`` by ``mj_kinematics``, one pose at a time (float64 inside)."""
    cached = _DATA.get(id(model))
    if cached is None or cached[0] is not model:
        cached = (model, mujoco.MjData(model))
        _DATA[id(model)] = cached
    data = cached[1]
    ids = [model.body(name).id for name in bodies]
    poses = qpos.detach().double().numpy()
    soles, heights = np.empty((len(poses), len(FOOT_GEOMS))), np.empty((len(poses), len(ids)))
    for i, pose in enumerate(poses):
        data.qpos[:] = pose
        mujoco.mj_kinematics(model, data)
        soles[i] = sole_heights(model, data)
        heights[i] = data.xpos[ids, 2]
    return (torch.from_numpy(soles).to(qpos.dtype), torch.from_numpy(heights).to(qpos.dtype))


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


def contact_or_flight(height: torch.Tensor, velocity: torch.Tensor, floor: torch.Tensor,
                      contact_velocity: torch.Tensor, dt: float
                      ) -> tuple[torch.Tensor, torch.Tensor]:
    """One step of a base height in contact or in ballistic flight. Shapes ``(E,)``.

    From ``height`` and vertical ``velocity``, fly one step (``v -= g dt``, ``h += v dt``);
    if that stays above this step's ``floor`` height the base is in flight, otherwise it
    is on the floor and takes this step's ``contact_velocity``.
    """
    v = velocity - GRAVITY * dt
    flying = height + v * dt > floor
    return (torch.where(flying, height + v * dt, floor),
            torch.where(flying, v, contact_velocity))
