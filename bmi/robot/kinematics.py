"""Small kinematic helpers on the MuJoCo model: loading it, feet, placing it on the floor."""

from __future__ import annotations

import itertools
from typing import Any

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
    and geoms (``geom_xpos``, ``geom_xmat``), or only heights (``heights``, the fast
    path the environment uses): a free root body and hinge joints through the body
    origins, which is every joint of this model (checked). Runs on the device and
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
        rot = self._host["rot"]
        joint_of_body = [max(j, 0) for j in self.joint]  # bodies without a hinge: unused
        self._host |= {"rot_skew": rot @ skew[joint_of_body],
                       "rot_skew2": rot @ (skew @ skew)[joint_of_body]}
        self._on: dict[tuple, dict[str, torch.Tensor]] = {}
        self._levels, self._slot = self._group_by_depth()
        self._level_hinge_qpos: list[int] = []  # the levels' hinge angles, level by level
        for lv in self._levels:
            if lv["hinge"] is not None:
                start = len(self._level_hinge_qpos)
                self._level_hinge_qpos += [self.qposadr[j] for j in lv["hinge"]]
                lv["hinge_span"] = (start, len(self._level_hinge_qpos))

    def _group_by_depth(self) -> tuple[list[dict], dict[int, tuple[int, int]]]:
        """Bodies below the root in levels for ``heights``: one depth, one kind (hinged or
        fixed), parents in one level.

        Each level names its bodies, their hinge joints, the level of their parents and
        where in it they are (``parent_index``, None when the parents are that whole level
        in order or its one body, broadcast). ``slot``: body -> (level, index in it), the
        world and the root being levels 0 and 1.
        """
        depth = [0, 1] + [0] * (self.nbody - 2)
        for b in range(2, self.nbody):  # MuJoCo numbers parents before children
            depth[b] = depth[self.parent[b]] + 1
        slot = {0: (0, 0), 1: (1, 0)}
        levels: list[dict] = []
        for d in sorted(set(depth[2:])):
            groups: dict[tuple[bool, int], list[int]] = {}
            for b in range(2, self.nbody):
                if depth[b] == d:
                    groups.setdefault((self.joint[b] >= 0, slot[self.parent[b]][0]), []).append(b)
            for (hinged, parent_level), group in groups.items():
                index = [slot[self.parent[b]][1] for b in group]
                parent_size = 1 if parent_level < 2 else len(levels[parent_level - 2]["body"])
                whole = ((index == list(range(len(group))) and parent_size == len(group))
                         or parent_size == 1)  # the parents in order, or one to broadcast
                slot |= {b: (len(levels) + 2, k) for k, b in enumerate(group)}
                levels.append({
                    "body": group, "parent_level": parent_level,
                    "parent_index": None if whole else index,
                    "hinge": [self.joint[b] for b in group] if hinged else None})
        return levels, slot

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

    def heights(self, qpos: torch.Tensor, bodies: list[int], geoms: list[int],
                points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """World heights of bodies and of points on geoms, without the full frames.

        A height needs only the third row of each rotation (``e_z^T R``), so the walk
        carries ``(M, k, 3)`` rows instead of ``(M, k, 3, 3)`` matrices: a third of the
        products of ``bodies``. Shapes: ``qpos (M, nq)``, ``points (G, P, 3)`` in each
        geom's frame -> body heights ``(M, len(bodies))``, point heights ``(M, G, P)``.
        """
        c, levels = self.constants(qpos), self._level_constants(qpos)
        w, x, y, z = qpos[:, 3:7].unbind(-1)
        base_row = torch.stack([2 * (x * z - w * y), 2 * (y * z + w * x),
                                1 - 2 * (x * x + y * y)], -1)[:, None]  # (M, 1, 3)
        angles = qpos[:, self._level_hinge_qpos]  # (M, J), the levels' hinges in order
        sin, one_minus_cos = torch.sin(angles), 1 - torch.cos(angles)
        world_row = torch.zeros_like(base_row)
        world_row[..., 2] = 1.0
        rows, zs = [world_row, base_row], [torch.zeros_like(qpos[:, None, 2]), qpos[:, None, 2]]
        for lv, k in zip(self._levels, levels, strict=True):
            row_p, z_p = rows[lv["parent_level"]], zs[lv["parent_level"]]
            if "parent_index" in k:
                row_p, z_p = row_p[:, k["parent_index"]], z_p[:, k["parent_index"]]
            zs.append(_dot3(z_p, row_p, k["pos"]))
            row = _row_times(row_p, k["rows"])  # row_p @ [R_b | R_b K | R_b K^2]
            if "hinge" in k:  # e_z^T R_p R_b (I + sin q K + (1 - cos q) K^2)
                h = k["hinge"]
                row = torch.addcmul(torch.addcmul(row[..., 0:3], sin[:, h, None], row[..., 3:6]),
                                    one_minus_cos[:, h, None], row[..., 6:9])
            rows.append(row)

        def pick(values: list[torch.Tensor], ids: list[int]) -> torch.Tensor:
            return torch.cat([values[self._slot[b][0]][:, self._slot[b][1]:self._slot[b][1] + 1]
                              for b in ids], 1)

        geom_body = self.geom_body[geoms].tolist()
        row_b, z_b = pick(rows, geom_body), pick(zs, geom_body)  # (M, G, 3), (M, G)
        centre = _dot3(z_b, row_b, c["geom_pos"][geoms])
        row_g = _row_times(row_b, c["geom_rot"][geoms])
        point_z = _dot3(centre[..., None], row_g[:, :, None], points)  # (M, G, P)
        return pick(zs, bodies), point_z

    def _level_constants(self, like: torch.Tensor) -> list[dict[str, Any]]:
        """Each level's constants on ``like``'s device and in its dtype (cached): body
        offsets ``pos (k, 3)``, ``rows (k, 3, 3 or 9)`` = ``[R_b | R_b K | R_b K^2]``
        (``R_b`` alone for fixed bodies), the parents' ``parent_index`` (a slice where
        they are contiguous) and the hinges' ``hinge`` columns of the level angles."""
        key = ("levels", like.device, like.dtype)
        if key not in self._on:
            c = self.constants(like)
            out: list[dict[str, Any]] = []
            for lv in self._levels:
                body, index = lv["body"], lv["parent_index"]
                k: dict[str, Any] = {"pos": c["pos"][body], "rows": c["rot"][body]}
                if index is not None and index == list(range(index[0], index[-1] + 1)):
                    k["parent_index"] = slice(index[0], index[-1] + 1)  # a view, no gather
                elif index is not None:
                    k["parent_index"] = torch.tensor(index, device=like.device)
                if lv["hinge"] is not None:
                    k["rows"] = torch.cat([c["rot"][body], c["rot_skew"][body],
                                           c["rot_skew2"][body]], -1)
                    k["hinge"] = slice(*lv["hinge_span"])
                out.append(k)
            self._on[key] = out  # type: ignore[assignment]
        return self._on[key]  # type: ignore[return-value]

    def geoms(self, pos: torch.Tensor, rot: torch.Tensor, ids: list[int]
              ) -> tuple[torch.Tensor, torch.Tensor]:
        """Positions ``(M, G, 3)`` and rotations ``(M, G, 3, 3)`` of geoms ``ids``."""
        c = self.constants(pos)
        body = self.geom_body[ids].tolist()
        gpos = pos[:, body] + (rot[:, body] @ c["geom_pos"][ids, :, None])[..., 0]
        return gpos, rot[:, body] @ c["geom_rot"][ids]


def _row_times(row: torch.Tensor, mat: torch.Tensor) -> torch.Tensor:
    """Rows times matrices, ``row (..., k, 3) @ mat (k, 3, n)`` -> ``(..., k, n)``,
    as broadcast products (a batched ``matmul`` of 3 x 3 matrices is slower)."""
    out = row[..., 0:1] * mat[:, 0]
    out = torch.addcmul(out, row[..., 1:2], mat[:, 1])
    return torch.addcmul(out, row[..., 2:3], mat[:, 2])


def _dot3(acc: torch.Tensor, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """``acc + sum_i a[..., i] b[..., i]`` over a last axis of 3, broadcast (three
    ``addcmul``: a reduction over 3 entries costs more in torch than the products)."""
    for i in range(3):
        acc = torch.addcmul(acc, a[..., i], b[..., i])
    return acc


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

    Batched forward kinematics (``BatchKinematics.heights``) on ``qpos``'s device; the sole
    heights are the lowest corners of the foot boxes. Translating a pose's base by ``h``
    adds ``h`` to every height. A few poses on the CPU (``SMALL_BATCH`` or fewer, a reset's
    handful) go through MuJoCo's own ``mj_kinematics`` one by one instead: the batched
    version costs the same fixed time for 1 pose as for 256.
    """
    if qpos.device.type == "cpu" and len(qpos) <= SMALL_BATCH:
        return _pose_heights_mujoco(model, qpos, bodies)
    kin = batch_kinematics(model)
    geoms = [model.geom(name).id for name in FOOT_GEOMS]
    corners = torch.from_numpy(_CORNERS[None] * model.geom_size[geoms][:, None]).to(
        qpos.device, qpos.dtype)  # (2, 8, 3)
    heights, z = kin.heights(qpos, [model.body(name).id for name in bodies], geoms, corners)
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
