"""The DeepMimic humanoid3d character: its joint tree, read from its file, and its forward
kinematics in our world frame (z up).

The character file (``character_humanoid3d.txt``, JSON) lists joints parent first, each
with the offset of its origin in its parent's frame (``AttachX/Y/Z``, m) and a type:
``spherical`` (a quaternion), ``revolute`` (an angle about the joint's z axis), ``fixed``
or ``none`` (the root, placed by the clip). The character is **y up, x forward, z to its
right**. We convert once, at load: offsets ``a -> C a`` and rotations ``q -> C q C^T``
with ``C`` the rotation taking (x fwd, y up, z right) to (x fwd, y left, z up); a revolute
joint's axis z becomes ``C z = -y``. FK of the converted character is then ``C`` times
the FK of the original, in the robot's conventions (x forward, y left, z up).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from bmi.errors import BmiError

Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""``C``: character frame (x fwd, y up, z right) to ours (x fwd, y left, z up)."""

REVOLUTE_AXIS = Y_UP_TO_Z_UP @ np.array([0.0, 0.0, 1.0])
"""A revolute joint turns about its z axis in the character's frame: ``-y`` in ours."""

JOINT_TYPES = ("none", "spherical", "revolute", "fixed")
REQUIRED_JOINTS = ("root", "chest", *(f"{s}_{j}" for s in ("right", "left") for j in (
    "hip", "knee", "ankle", "shoulder", "elbow", "wrist")))
"""The joints the retargeting reads (DeepMimic's humanoid3d names)."""
DOFS = {"none": 0, "spherical": 4, "revolute": 1, "fixed": 0}
"""Numbers per joint in a clip frame (the root's 7 are separate)."""

FOOT_BOX = {"size": np.array([0.177, 0.055, 0.09]), "pos": np.array([0.045, -0.0225, 0.0])}
"""Defaults of the ankle's box (full sizes and centre, character frame) if the file has none."""


@dataclass(frozen=True)
class Character:
    """A joint tree in our frame.

    ``names``/``types``/``parents`` per joint (parents before children, root first);
    ``offsets (J, 3)``: each joint's origin in its parent's frame, z up, m;
    ``foot_box``: per ankle joint name, the foot box's centre and half sizes in the
    ankle's frame (z up), for sole heights.
    """

    names: tuple[str, ...]
    types: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: np.ndarray
    foot_box: dict[str, tuple[np.ndarray, np.ndarray]]

    def index(self, name: str) -> int:
        """Joint ``name``'s index; a character without it is an error naming it."""
        if name not in self.names:
            raise BmiError(f"the character has no joint {name!r} (retargeting needs "
                           f"{', '.join(REQUIRED_JOINTS)}; it has {', '.join(self.names)})")
        return self.names.index(name)

    @property
    def frame_size(self) -> int:
        """Numbers in one clip frame: duration, root position (3), root quaternion (4),
        then each non-root joint's."""
        return 8 + sum(DOFS[t] for t in self.types[1:])


def _number(joint: dict, key: str, path: Path) -> float:
    try:
        return float(joint[key])
    except (KeyError, TypeError, ValueError):
        raise BmiError(f"{path}: joint {joint.get('Name', '?')!r} has no number {key!r}") \
            from None


def load_character(path: str | Path) -> Character:
    """Read a DeepMimic character file; raise ``BmiError`` naming it on a bad tree."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
        joints = doc["Skeleton"]["Joints"]
    except FileNotFoundError:
        raise BmiError(f"{path}: character file not found") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise BmiError(f"{path}: not a DeepMimic character file ({exc})") from None
    names, types, parents, offsets = [], [], [], []
    for i, j in enumerate(joints):
        name, kind, parent = j.get("Name"), j.get("Type"), j.get("Parent")
        if not isinstance(name, str) or kind not in JOINT_TYPES or not isinstance(parent, int):
            raise BmiError(f"{path}: joint {i} needs a Name, a Type in {JOINT_TYPES} and an "
                           "integer Parent")
        if (i == 0) != (parent == -1) or parent >= i:
            raise BmiError(f"{path}: joint {name!r}: parents must come first, the root alone "
                           "has Parent -1")
        names.append(name)
        types.append(kind)
        parents.append(parent)
        offsets.append(Y_UP_TO_Z_UP @ np.array([_number(j, f"Attach{a}", path) for a in "XYZ"]))
    boxes = {}
    for b in doc.get("BodyDefs", []):
        if b.get("Shape") == "box" and b.get("Name") in names:
            full = np.array([float(b[f"Param{k}"]) for k in range(3)])
            centre = np.array([float(b[f"Attach{a}"]) for a in "XYZ"])
            boxes[b["Name"]] = (Y_UP_TO_Z_UP @ centre, np.abs(Y_UP_TO_Z_UP @ full) / 2)
    for side in ("right", "left"):
        ankle = f"{side}_ankle"
        if ankle in names and ankle not in boxes:
            boxes[ankle] = (Y_UP_TO_Z_UP @ FOOT_BOX["pos"],
                            np.abs(Y_UP_TO_Z_UP @ FOOT_BOX["size"]) / 2)
    return Character(tuple(names), tuple(types), tuple(parents), np.array(offsets), boxes)


def convert_rotation(rot: Rotation) -> Rotation:
    """A rotation in the character's frame to ours: ``C R C^T``."""
    c = Rotation.from_matrix(Y_UP_TO_Z_UP)
    return c * rot * c.inv()


def forward_kinematics(character: Character, root_pos: np.ndarray, root_rot: Rotation,
                       local: list[Rotation | None]) -> tuple[np.ndarray, list[Rotation]]:
    """World positions and orientations of every joint, our frame.

    ``root_pos (T, 3)`` and ``root_rot`` (T rotations) place the root; ``local[j]`` is
    joint j's rotation relative to its parent (T rotations, already in our frame; None for
    the root and fixed joints). Returns positions ``(T, J, 3)`` and J world rotations of
    T each.
    """
    n = len(root_pos)
    pos = np.empty((n, len(character.names), 3))
    rots: list[Rotation] = []
    for j, parent in enumerate(character.parents):
        if parent < 0:
            pos[:, j] = root_pos
            rots.append(root_rot)
            continue
        pos[:, j] = pos[:, parent] + rots[parent].apply(character.offsets[j])
        r = local[j]
        rots.append(rots[parent] if r is None else rots[parent] * r)
    return pos, rots
