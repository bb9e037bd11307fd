"""Foxglove's well-known message types as JSON (schemas and builders).

Foxglove recognises a JSON message by its schema name; the schemas below give the field
layouts of foxglove-sdk's ``schemas/jsonschema`` for the parts used here (a subset of
``foxglove.SceneUpdate``: cubes and cylinders). Quaternions are x, y, z, w in Foxglove and
w, x, y, z in MuJoCo.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

_TIME = {"type": "object", "title": "time",
         "properties": {"sec": {"type": "integer", "minimum": 0},
                        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
_DURATION = {"type": "object", "title": "duration",
             "properties": {"sec": {"type": "integer"},
                            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}


def _xyz(title: str, names: str = "xyz") -> dict[str, Any]:
    return {"title": title, "type": "object",
            "properties": {k: {"type": "number"} for k in names}, "required": list(names)}


_VECTOR3 = _xyz("foxglove.Vector3")
_QUATERNION = _xyz("foxglove.Quaternion", "xyzw")
_COLOR = _xyz("foxglove.Color", "rgba")
_POSE = {"title": "foxglove.Pose", "type": "object",
         "properties": {"position": _VECTOR3, "orientation": _QUATERNION},
         "required": ["position", "orientation"]}

FRAME_TRANSFORMS: dict[str, Any] = {
    "title": "foxglove.FrameTransforms", "type": "object",
    "properties": {"transforms": {"type": "array", "items": {
        "title": "foxglove.FrameTransform", "type": "object",
        "properties": {"timestamp": _TIME, "parent_frame_id": {"type": "string"},
                       "child_frame_id": {"type": "string"}, "translation": _VECTOR3,
                       "rotation": _QUATERNION},
        "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation",
                     "rotation"]}}},
    "required": ["transforms"]}

_CUBE = {"title": "foxglove.CubePrimitive", "type": "object",
         "properties": {"pose": _POSE, "size": _VECTOR3, "color": _COLOR},
         "required": ["pose", "size", "color"]}
_CYLINDER = {"title": "foxglove.CylinderPrimitive", "type": "object",
             "properties": {"pose": _POSE, "size": _VECTOR3, "bottom_scale": {"type": "number"},
                            "top_scale": {"type": "number"}, "color": _COLOR},
             "required": ["pose", "size", "bottom_scale", "top_scale", "color"]}
SCENE_UPDATE: dict[str, Any] = {
    "title": "foxglove.SceneUpdate", "type": "object",
    "properties": {"deletions": {"type": "array", "items": {"type": "object"}},
                   "entities": {"type": "array", "items": {
                       "title": "foxglove.SceneEntity", "type": "object",
                       "properties": {"timestamp": _TIME, "frame_id": {"type": "string"},
                                      "id": {"type": "string"}, "lifetime": _DURATION,
                                      "frame_locked": {"type": "boolean"},
                                      "cubes": {"type": "array", "items": _CUBE},
                                      "cylinders": {"type": "array", "items": _CYLINDER}},
                       "required": ["timestamp", "frame_id", "id", "lifetime",
                                    "frame_locked"]}}},
    "required": ["deletions", "entities"]}


def stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _quat(wxyz: np.ndarray) -> dict[str, float]:
    return {"x": float(wxyz[1]), "y": float(wxyz[2]), "z": float(wxyz[3]), "w": float(wxyz[0])}


def _vec(v: np.ndarray) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def frame_transforms(model: mujoco.MjModel, data: mujoco.MjData, ns: int) -> dict[str, Any]:
    """Every body's pose in the ``world`` frame (after ``mj_kinematics``)."""
    t = stamp(ns)
    return {"transforms": [
        {"timestamp": t, "parent_frame_id": "world", "child_frame_id": model.body(b).name,
         "translation": _vec(data.xpos[b]), "rotation": _quat(data.xquat[b])}
        for b in range(1, model.nbody)]}


def scene(model: mujoco.MjModel, ns: int) -> dict[str, Any]:
    """Every robot geom as a frame-locked entity on its body's frame (boxes as cubes;
    capsules and cylinders as cylinders)."""
    entities = []
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        kind, size = int(model.geom_type[g]), model.geom_size[g]
        if body == 0:
            continue  # the floor: Foxglove draws its own grid
        rgba = model.geom_rgba[g]
        if model.geom_matid[g] >= 0:
            rgba = model.mat_rgba[model.geom_matid[g]]
        color = {"r": float(rgba[0]), "g": float(rgba[1]), "b": float(rgba[2]),
                 "a": float(rgba[3])}
        pose = {"position": _vec(model.geom_pos[g]), "orientation": _quat(model.geom_quat[g])}
        cubes, cylinders = [], []
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            cubes.append({"pose": pose, "size": _vec(2 * size), "color": color})
        elif kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
            length = 2 * size[1] + (2 * size[0] if kind == mujoco.mjtGeom.mjGEOM_CAPSULE else 0)
            cylinders.append({"pose": pose, "size": _vec(np.array([2 * size[0], 2 * size[0],
                                                                   length])),
                              "bottom_scale": 1.0, "top_scale": 1.0, "color": color})
        else:
            continue
        entities.append({"timestamp": stamp(ns), "frame_id": model.body(body).name,
                         "id": f"geom{g}", "lifetime": {"sec": 0, "nsec": 0},
                         "frame_locked": True, "cubes": cubes, "cylinders": cylinders})
    return {"deletions": [], "entities": entities}
