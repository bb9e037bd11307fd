"""Contact clean-up: which foot stands when, and holding a standing foot still on the floor.

Human MoCap feet slide and sink (the DeepMimic run's ankle dips to 2 cm, its sole under
the floor) and the scaled targets inherit that. A foot stands (``stance``) while the human
sole's lowest corner is below ``height`` and its centre moves slower than ``speed`` on the
ground plane; runs of stance shorter than ``min_frames`` are dropped. During each stance
run the robot's foot target is held at one place (the run's mean ground position and mean
heading, the sole flat on the floor) and blended back to the free target over
``blend_frames`` frames at each end. Swing targets are lifted where their sole would be
under the floor.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from bmi.retarget.character import Character
from bmi.retarget.clip import heading
from bmi.retarget.scaling import SIDES, Targets

CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of every maximal run of True in a 1-d mask."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist(),
                    strict=True))


def stance_mask(sole_height: np.ndarray, sole_xy: np.ndarray, dt: float, height: float,
                speed: float, min_frames: int) -> np.ndarray:
    """Stance of each foot per frame. ``sole_height (T, 2)``, ``sole_xy (T, 2, 2)`` ->
    ``(T, 2)`` bool. Speeds are central differences (one-sided at the ends)."""
    v = np.linalg.norm(np.gradient(sole_xy, dt, axis=0), axis=-1)
    mask = (sole_height < height) & (v < speed)
    for k in range(mask.shape[1]):
        for a, b in runs(mask[:, k]):
            if b - a < min_frames:
                mask[a:b, k] = False
    return mask


def flat_sole_clearance(rot: Rotation, sole_centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    """How far under the foot origin the sole box's lowest corner lies, for each
    orientation (flat ones when holding a standing foot, any for the human's soles).
    ``sole_centre`` and ``half`` in the foot frame. ``(T,)``, m."""
    world = np.stack([rot.apply(sole_centre + c * half) for c in CORNERS], 1)
    return -world[..., 2].min(axis=1)


def human_sole_heights(character: Character, pos: np.ndarray, rots: list[Rotation],
                       ) -> np.ndarray:
    """Height of the lowest corner of each human foot box, left and right. ``(T, 2)``."""
    out = np.empty((len(pos), 2))
    for k, s in enumerate(SIDES):
        j = character.index(f"{s}_ankle")
        centre, half = character.foot_box[f"{s}_ankle"]
        out[:, k] = pos[:, j, 2] - flat_sole_clearance(rots[j], centre, half)
    return out


def lock_feet(targets: Targets, stance: np.ndarray, sole_centre: np.ndarray,
              sole_half: np.ndarray, blend_frames: int) -> Targets:
    """Targets with every stance foot held flat and still on the floor (see the module).

    ``stance (T, 2)`` (left, right); ``sole_centre``/``sole_half``: the robot's foot box in
    the foot frame. Returns new targets; the input is not changed."""
    ankle = {s: targets.points["ankle"][s].copy() for s in SIDES}
    feet = {}
    n = len(stance)
    for k, s in enumerate(SIDES):
        quat = targets.foot_rot[s].as_quat()
        for a, b in runs(stance[:, k]):
            yaw = heading(targets.foot_rot[s][a:b])
            mean_yaw = float(np.arctan2(np.sin(yaw).mean(), np.cos(yaw).mean()))
            flat = Rotation.from_rotvec([[0.0, 0.0, mean_yaw]])
            held = np.append(ankle[s][a:b, :2].mean(axis=0),
                             flat_sole_clearance(flat, sole_centre, sole_half)[0])
            lo, hi = max(a - blend_frames, 0), min(b + blend_frames, n)
            for t in range(lo, hi):
                w = 1.0 if a <= t < b else (1.0 - (a - t) / (blend_frames + 1) if t < a
                                            else 1.0 - (t - b + 1) / (blend_frames + 1))
                ankle[s][t] = (1 - w) * ankle[s][t] + w * held
                pair = Rotation.from_quat([quat[t], flat.as_quat()[0]])
                quat[t] = Slerp([0.0, 1.0], pair)(w).as_quat()
        feet[s] = Rotation.from_quat(quat)
        floor = flat_sole_clearance(feet[s], sole_centre, sole_half)
        ankle[s][:, 2] = np.maximum(ankle[s][:, 2], floor)
    points = {**targets.points, "ankle": ankle}
    return Targets(targets.base_pos, targets.base_rot, points, feet)


def floor_offsets(sole_heights: np.ndarray, stance: np.ndarray) -> np.ndarray:
    """Base height corrections that put the standing feet on the floor. ``(T,)``, m.

    On frames with a standing foot: minus the lowest standing sole's height; between
    them, linear in time; then raised wherever any sole would stay under the floor."""
    t = np.arange(len(sole_heights))
    standing = stance.any(axis=1)
    low = np.where(stance, sole_heights, np.inf).min(axis=1)
    offset = np.interp(t, t[standing], -low[standing]) if standing.any() else np.zeros(len(t))
    return np.maximum(offset, -sole_heights.min(axis=1))
