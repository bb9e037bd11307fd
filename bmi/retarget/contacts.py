"""Contact clean-up: which foot stands when, and holding a standing foot still on the floor.

Human MoCap feet slide and sink (the DeepMimic run's ankle dips to 2 cm, its sole under
the floor) and the scaled targets inherit that. A foot stands (``stance``) while the human
sole's lowest corner is below ``height`` and its centre moves slower than ``speed`` on the
ground plane, and keeps standing while both stay below ``release`` times those
(``stance_mask``); runs of stance shorter than ``min_frames`` are dropped. During each
stance run the robot's sole is held at one point (the run's mean), flat on the floor,
turning about that point with the human foot's heading (``lock_feet``), and blended back
to the free target over ``blend_frames`` frames at each end, never into another run's
frames. Swing targets are lifted where their sole would be under the floor.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from bmi.retarget.character import Character
from bmi.retarget.scaling import SIDES, Targets

CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of every maximal run of True in a 1-d mask."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist(),
                    strict=True))


def stance_mask(sole_height: np.ndarray, sole_xy: np.ndarray, dt: float, height: float,
                speed: float, min_frames: int, release: float) -> np.ndarray:
    """Stance of each foot per frame. ``sole_height (T, 2)``: each sole's lowest point;
    ``sole_xy (T, 2, 2)``: each sole's centre on the ground plane -> ``(T, 2)`` bool.

    A foot starts standing where its sole is below ``height`` and moves slower than
    ``speed``, and keeps standing while both stay below ``release`` times those
    (hysteresis: a slow or shuffling foot near a threshold does not flicker in and out of
    stance). Speeds are central differences (one-sided at the ends). Runs shorter than
    ``min_frames`` are dropped.
    """
    v = np.linalg.norm(np.gradient(sole_xy, dt, axis=0), axis=-1)  # (T, 2)
    enter = (sole_height < height) & (v < speed)
    stay = (sole_height < release * height) & (v < release * speed)
    mask = np.zeros_like(enter)
    for k in range(mask.shape[1]):
        for t in range(len(mask)):
            mask[t, k] = enter[t, k] or (t > 0 and mask[t - 1, k] and stay[t, k])
        for a, b in runs(mask[:, k]):
            if b - a < min_frames:
                mask[a:b, k] = False
    return mask


def foot_heading(rot: Rotation) -> np.ndarray:
    """Heading of each foot, rad ``(N,)``: from its lateral (y) axis, which stays level
    while the foot pitches (a heel lifting, toes pointing down), where the forward axis's
    own heading turns unstable."""
    lateral = rot.apply(np.array([0.0, 1.0, 0.0]))
    return np.arctan2(lateral[..., 1], lateral[..., 0]) - np.pi / 2


def flat_sole_clearance(rot: Rotation, sole_centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    """How far under the foot origin the sole box's lowest corner lies, for each
    orientation (flat ones when holding a standing foot, any for the human's soles).
    ``sole_centre`` and ``half`` in the foot frame. ``(T,)``, m."""
    world = np.stack([rot.apply(sole_centre + c * half) for c in CORNERS], 1)
    return -world[..., 2].min(axis=1)


def human_sole_corners(character: Character, pos: np.ndarray, rots: list[Rotation],
                       ) -> np.ndarray:
    """The 8 corners of each human foot box in the world, left and right. ``(T, 2, 8, 3)``."""
    out = np.empty((len(pos), 2, len(CORNERS), 3))
    for k, s in enumerate(SIDES):
        j = character.index(f"{s}_ankle")
        centre, half = character.foot_box[f"{s}_ankle"]
        for c, corner in enumerate(CORNERS):
            out[:, k, c] = pos[:, j] + rots[j].apply(centre + corner * half)
    return out


def lock_feet(targets: Targets, stance: np.ndarray, sole_centre: np.ndarray,
              sole_half: np.ndarray, blend_frames: int) -> Targets:
    """Targets with every stance foot's sole held flat and still on the floor.

    During a stance run the sole's centre stays at one point (the run's mean) on the floor,
    the sole flat; the foot turns about that point with the human foot's heading
    (``foot_heading``): a foot pivoting as the body turns in place keeps its place without
    twisting the leg. At each end of a run the held target blends into the free one over
    ``blend_frames`` frames, never into another run's frames.

    ``stance (T, 2)`` (left, right); ``sole_centre``/``sole_half``: the robot's foot box in
    the foot frame. Returns new targets; the input is not changed."""
    ankle = {s: targets.points["ankle"][s].copy() for s in SIDES}
    feet = {}
    n = len(stance)
    for k, s in enumerate(SIDES):
        quat = targets.foot_rot[s].as_quat()
        for a, b in runs(stance[:, k]):
            yaw = np.unwrap(foot_heading(targets.foot_rot[s][a:b]))
            flat = Rotation.from_rotvec(np.stack([np.zeros_like(yaw), np.zeros_like(yaw), yaw],
                                                 axis=1))
            to_sole = flat.apply(sole_centre)[:, :2]  # ankle -> sole centre, (L, 2)
            point = (ankle[s][a:b, :2] + to_sole).mean(axis=0)
            height = flat_sole_clearance(flat[:1], sole_centre, sole_half)[0]
            held = np.column_stack([point - to_sole, np.full(b - a, height)])  # (L, 3)
            held_quat = flat.as_quat()
            lo, hi = max(a - blend_frames, 0), min(b + blend_frames, n)
            for t in range(lo, hi):
                if stance[t, k] and not a <= t < b:
                    continue  # another run's frame: held by that run, never blended
                i = min(max(t - a, 0), b - a - 1)  # the run's frame nearest t
                w = 1.0 if a <= t < b else (1.0 - (a - t) / (blend_frames + 1) if t < a
                                            else 1.0 - (t - b + 1) / (blend_frames + 1))
                ankle[s][t] = (1 - w) * ankle[s][t] + w * held[i]
                pair = Rotation.from_quat([quat[t], held_quat[i]])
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
