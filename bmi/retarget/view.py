"""The human's skeleton beside the retargeted robot, for ``bmi view retarget``."""

from __future__ import annotations

import numpy as np

from bmi.retarget.character import Character

BESIDE = np.array([0.0, 1.0, 0.0])
"""m: where the skeleton stands relative to the robot's base (to its left)."""


def skeleton_beside(human: np.ndarray, qpos: np.ndarray,
                    character: Character) -> tuple[np.ndarray, np.ndarray]:
    """``(points (T, J, 3), bones (B, 2))``: the human's joints ``human (T, J, 3)`` moved on
    the ground plane so that its root walks ``BESIDE`` the robot's base (``qpos (T, nq)``).
    Bones join each joint to its parent."""
    points = human.copy()
    points[..., :2] += (qpos[:, None, :2] - human[:, :1, :2]) + BESIDE[:2]
    bones = np.array([(j, p) for j, p in enumerate(character.parents) if p >= 0],
                     dtype=np.int64)
    return points, bones

