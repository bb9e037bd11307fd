"""Keypoint targets for the robot, scaled from the human's pose segment by segment.

The robot is smaller than the DeepMimic character (legs 0.57 m from hip to sole against
0.88 m) and shaped differently (its hips sit 0.12 m under the base, its torso is rigid),
so human keypoints cannot be targets as they are. Each target is built along the chain:

- pelvis (the midpoint of the hips): the human root's position times ``s_leg``, the ratio
  of the legs' lengths (hip to sole), in all three axes, so that strides and heights keep
  their proportion to the legs; base orientation: the human root's (the pelvis) turned
  by ``torso_blend`` of the way to the chest's (the robot's base is pelvis and torso in
  one: with the pelvis alone a high kick tilts the whole torso back);
- hips: fixed on the base (the base target pose places them);
- knee = hip + r_thigh (human knee - human hip); ankle = knee + r_shin (human ankle -
  human knee); foot orientation: the human foot's;
- elbow = robot shoulder (on the base target) + r_upper (human elbow - human shoulder);
  hand = elbow + r_fore (human wrist - human elbow);

with each ``r`` the ratio of the robot's segment length to the human's. Directions are
the human's; lengths are the robot's.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from bmi.retarget.character import Character

SIDES = ("left", "right")

ROBOT_POINTS = {
    "hip": "{side}_upper_leg", "knee": "{side}_lower_leg", "ankle": "{side}_foot",
    "shoulder": "{side}_shoulder_2", "elbow": "{side}_lower_arm", "hand": "{side}_hand",
}
"""The robot body whose origin is each keypoint (origins are the joints' centres)."""

HUMAN_POINTS = {
    "hip": "{side}_hip", "knee": "{side}_knee", "ankle": "{side}_ankle",
    "shoulder": "{side}_shoulder", "elbow": "{side}_elbow", "hand": "{side}_wrist",
}
"""The character joint at each keypoint."""

SEGMENTS = (("thigh", "hip", "knee"), ("shin", "knee", "ankle"),
            ("upper_arm", "shoulder", "elbow"), ("forearm", "elbow", "hand"))


@dataclass(frozen=True)
class Proportions:
    """Lengths of both bodies and their ratios.

    ``robot_offsets[point][side]``: each base-fixed keypoint (hip, shoulder) in the base
    frame, and ``pelvis``, the hips' midpoint in the base frame; ``sole_drop``: foot origin
    to sole (robot); ``s_leg``: robot leg (hip to sole) / human leg; ``ratios[segment]``.
    """

    pelvis: np.ndarray
    hip: dict[str, np.ndarray]
    shoulder: dict[str, np.ndarray]
    robot_lengths: dict[str, float]
    human_lengths: dict[str, float]
    robot_sole_drop: float
    human_sole_drop: float

    @property
    def ratios(self) -> dict[str, float]:
        return {k: self.robot_lengths[k] / self.human_lengths[k] for k in self.robot_lengths}

    @property
    def s_leg(self) -> float:
        robot = self.robot_lengths["thigh"] + self.robot_lengths["shin"] + self.robot_sole_drop
        human = self.human_lengths["thigh"] + self.human_lengths["shin"] + self.human_sole_drop
        return robot / human


def robot_rest_points(model: mujoco.MjModel) -> dict[str, dict[str, np.ndarray]]:
    """Every keypoint at zero joint angles, base frame (base at the origin, level)."""
    data = mujoco.MjData(model)
    data.qpos[:] = 0.0
    data.qpos[3] = 1.0
    mujoco.mj_kinematics(model, data)
    return {p: {s: data.body(b.format(side=s)).xpos.copy() for s in SIDES}
            for p, b in ROBOT_POINTS.items()}


def human_rest_points(character: Character) -> dict[str, dict[str, np.ndarray]]:
    """Every keypoint of the character in its rest pose (all rotations identity)."""
    pos = np.zeros((len(character.names), 3))
    for j, parent in enumerate(character.parents):
        if parent >= 0:
            pos[j] = pos[parent] + character.offsets[j]
    return {p: {s: pos[character.index(n.format(side=s))] for s in SIDES}
            for p, n in HUMAN_POINTS.items()}


def _lengths(points: dict[str, dict[str, np.ndarray]]) -> dict[str, float]:
    return {name: float(np.mean([np.linalg.norm(points[b][s] - points[a][s]) for s in SIDES]))
            for name, a, b in SEGMENTS}


def proportions(model: mujoco.MjModel, character: Character, sole_geom: str = "left_foot",
                ) -> Proportions:
    """Measure both bodies (robot at zero joint angles, character at rest)."""
    robot, human = robot_rest_points(model), human_rest_points(character)
    data = mujoco.MjData(model)
    data.qpos[:] = 0.0
    data.qpos[3] = 1.0
    mujoco.mj_kinematics(model, data)
    g = model.geom(sole_geom).id
    rot = data.geom_xmat[g].reshape(3, 3)
    half = np.abs(rot) @ model.geom_size[g]
    robot_drop = float(robot["ankle"]["left"][2] - (data.geom_xpos[g][2] - half[2]))
    centre, half_h = character.foot_box["left_ankle"]
    human_drop = float(-(centre[2] - half_h[2]))
    return Proportions(
        pelvis=(robot["hip"]["left"] + robot["hip"]["right"]) / 2,
        hip=robot["hip"], shoulder=robot["shoulder"],
        robot_lengths=_lengths(robot), human_lengths=_lengths(human),
        robot_sole_drop=robot_drop, human_sole_drop=human_drop)


@dataclass
class Targets:
    """Robot targets for T frames, world frame: ``base_pos (T, 3)``, ``base_rot``;
    per side ``knee``, ``ankle``, ``elbow``, ``hand`` positions ``(T, 3)`` and
    ``foot_rot`` (T rotations)."""

    base_pos: np.ndarray
    base_rot: Rotation
    points: dict[str, dict[str, np.ndarray]]
    foot_rot: dict[str, Rotation]


def torso_rotation(root: Rotation, chest: Rotation, blend: float) -> Rotation:
    """The robot base's target orientation: the human pelvis's (``blend`` 0) turned towards
    the chest's (1). The robot's base is pelvis and torso in one rigid body."""
    rel = (root.inv() * chest).as_rotvec()
    return root * Rotation.from_rotvec(blend * rel)


def scale_targets(prop: Proportions, character: Character, pos: np.ndarray,
                  rots: list[Rotation], torso_blend: float = 0.0) -> Targets:
    """Robot targets from the human's FK (``pos (T, J, 3)``, ``rots`` per joint)."""
    r = prop.ratios
    root = character.index("root")
    base_rot = torso_rotation(rots[root], rots[character.index("chest")], torso_blend)
    pelvis = prop.s_leg * pos[:, root]
    base_pos = pelvis - base_rot.apply(prop.pelvis)

    def human(point: str, side: str) -> np.ndarray:
        return pos[:, character.index(HUMAN_POINTS[point].format(side=side))]

    points: dict[str, dict[str, np.ndarray]] = {k: {} for k in ("knee", "ankle", "elbow",
                                                                  "hand")}
    feet = {}
    for s in SIDES:
        hip = base_pos + base_rot.apply(prop.hip[s])
        points["knee"][s] = hip + r["thigh"] * (human("knee", s) - human("hip", s))
        points["ankle"][s] = points["knee"][s] + r["shin"] * (human("ankle", s)
                                                              - human("knee", s))
        shoulder = base_pos + base_rot.apply(prop.shoulder[s])
        points["elbow"][s] = shoulder + r["upper_arm"] * (human("elbow", s)
                                                          - human("shoulder", s))
        points["hand"][s] = points["elbow"][s] + r["forearm"] * (human("hand", s)
                                                                 - human("elbow", s))
        feet[s] = rots[character.index(HUMAN_POINTS["ankle"].format(side=s))]
    return Targets(base_pos, base_rot, points, feet)
