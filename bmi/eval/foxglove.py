"""The robot in Foxglove's own message types (foxglove-sdk's ``foxglove.messages``).

``frame_transforms`` gives every body's pose in ``world`` (``foxglove.FrameTransforms``),
``scene`` every robot geom as a frame-locked entity on its body's frame
(``foxglove.SceneUpdate``). The SDK's typed messages carry Foxglove's published schemas,
so the 3D panel reads them as they are. Quaternions are x, y, z, w in Foxglove and
w, x, y, z in MuJoCo.
"""

from __future__ import annotations

import mujoco
import numpy as np
from foxglove.messages import (
    Color,
    CubePrimitive,
    CylinderPrimitive,
    Duration,
    FrameTransform,
    FrameTransforms,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    Timestamp,
    Vector3,
)


def stamp(ns: int) -> Timestamp:
    """A Foxglove timestamp from nanoseconds."""
    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _quat(wxyz: np.ndarray) -> Quaternion:
    return Quaternion(x=float(wxyz[1]), y=float(wxyz[2]), z=float(wxyz[3]), w=float(wxyz[0]))


def _vec(v: np.ndarray) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def frame_transforms(model: mujoco.MjModel, data: mujoco.MjData, ns: int) -> FrameTransforms:
    """Every body's pose in the ``world`` frame (after ``mj_kinematics``)."""
    t = stamp(ns)
    return FrameTransforms(transforms=[
        FrameTransform(timestamp=t, parent_frame_id="world", child_frame_id=model.body(b).name,
                       translation=_vec(data.xpos[b]), rotation=_quat(data.xquat[b]))
        for b in range(1, model.nbody)])


def scene(model: mujoco.MjModel, ns: int) -> SceneUpdate:
    """Every robot geom as a frame-locked entity on its body's frame (boxes as cubes;
    capsules and cylinders as cylinders; the floor left to Foxglove's grid)."""
    entities = []
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        kind, size = int(model.geom_type[g]), model.geom_size[g]
        if body == 0:
            continue
        rgba = model.mat_rgba[model.geom_matid[g]] if model.geom_matid[g] >= 0 \
            else model.geom_rgba[g]
        color = Color(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))
        pose = Pose(position=_vec(model.geom_pos[g]), orientation=_quat(model.geom_quat[g]))
        cubes, cylinders = [], []
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            cubes.append(CubePrimitive(pose=pose, size=_vec(2 * size), color=color))
        elif kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
            length = 2 * size[1] + (2 * size[0] if kind == mujoco.mjtGeom.mjGEOM_CAPSULE else 0)
            cylinders.append(CylinderPrimitive(
                pose=pose, size=_vec(np.array([2 * size[0], 2 * size[0], length])),
                bottom_scale=1.0, top_scale=1.0, color=color))
        else:
            continue
        entities.append(SceneEntity(timestamp=stamp(ns), frame_id=model.body(body).name,
                                    id=f"geom{g}", lifetime=Duration(sec=0, nsec=0),
                                    frame_locked=True, cubes=cubes, cylinders=cylinders))
    return SceneUpdate(deletions=[], entities=entities)
