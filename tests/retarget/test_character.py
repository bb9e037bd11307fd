"""The character's file, its conversion to z up, and its forward kinematics by hand."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bmi.errors import BmiError
from bmi.retarget.character import forward_kinematics, load_character


def test_offsets_are_converted_to_z_up(two_joint_character: Path) -> None:
    ch = load_character(two_joint_character)
    assert ch.names == ("root", "hip", "knee", "ankle")
    assert ch.parents == (-1, 0, 1, 2)
    # (x, y, z) y-up -> (x, -z, y): 0.5 m under the root stays 0.5 m under it, now in z
    np.testing.assert_allclose(ch.offsets[1], [0.0, 0.0, -0.5])
    np.testing.assert_allclose(ch.offsets[2], [0.0, 0.0, -0.4])
    assert ch.frame_size == 8 + 4 + 1


def test_two_joint_pose_by_hand(two_joint_character: Path) -> None:
    """Root at (1, 2, 1) turned 90 deg about z; hip swung 90 deg forward; knee at -pi/2.

    In our frame the character's right axis (its z) is -y: the hip's +90 deg about it is
    -90 deg about +y, which turns the thigh (pointing down) forward. A revolute angle
    turns about -y, so the knee's -pi/2 is +90 deg about +y: the shin, after the hip's
    turn, points down again. In the root's frame: hip (0, 0, -0.5), knee 0.4 m forward of
    it (0.4, 0, -0.5), ankle 0.1 m under the knee (0.4, 0, -0.6); the root's yaw maps +x
    to +y, and the root is at (1, 2, 1).
    """
    ch = load_character(two_joint_character)
    root_pos = np.array([[1.0, 2.0, 1.0]])
    root_rot = Rotation.from_rotvec([[0.0, 0.0, math.pi / 2]])
    hip = Rotation.from_rotvec([[0.0, -math.pi / 2, 0.0]])
    knee = Rotation.from_rotvec(-math.pi / 2 * np.array([[0.0, -1.0, 0.0]]))
    pos, rots = forward_kinematics(ch, root_pos, root_rot, [None, hip, knee, None])
    np.testing.assert_allclose(pos[0], [[1.0, 2.0, 1.0], [1.0, 2.0, 0.5], [1.0, 2.4, 0.5],
                                        [1.0, 2.4, 0.4]], atol=1e-12)
    # the ankle is fixed: it turns with the knee, whose world rotation is the root's yaw
    np.testing.assert_allclose(rots[3].as_matrix()[0], root_rot.as_matrix()[0], atol=1e-12)


def test_a_clip_frame_reads_into_the_same_pose(tmp_path: Path,
                                               two_joint_character: Path) -> None:
    """The same pose written as a DeepMimic frame (y up, quaternions w x y z): root at
    (1, 1, -2) y-up = (1, 2, 1) z-up, yaw 90 deg about y-up's y; hip +90 deg about z;
    knee -pi/2."""
    from bmi.retarget.clip import load_clip

    ch = load_character(two_joint_character)
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    frame = [0.5, 1.0, 1.0, -2.0, c, 0.0, s, 0.0, c, 0.0, 0.0, s, -math.pi / 2]
    path = tmp_path / "clip.txt"
    path.write_text(json.dumps({"Loop": "wrap", "Frames": [frame, [0.0, *frame[1:]]]}))
    clip = load_clip(path, ch)
    pos, _ = forward_kinematics(ch, clip.root_pos, clip.root_rot, clip.local)
    np.testing.assert_allclose(pos[0], [[1.0, 2.0, 1.0], [1.0, 2.0, 0.5], [1.0, 2.4, 0.5],
                                        [1.0, 2.4, 0.4]], atol=1e-12)


def test_bad_character_files(tmp_path: Path, two_joint_character: Path) -> None:
    with pytest.raises(BmiError, match="character file not found"):
        load_character(tmp_path / "none.txt")
    doc = json.loads(two_joint_character.read_text())
    doc["Skeleton"]["Joints"][1]["Parent"] = 2
    bad = tmp_path / "bad.txt"
    bad.write_text(json.dumps(doc))
    with pytest.raises(BmiError, match=r"bad.txt: joint 'hip': parents must come first"):
        load_character(bad)
    bad.write_text("{")
    with pytest.raises(BmiError, match="not a DeepMimic character file"):
        load_character(bad)


def test_a_character_without_a_needed_joint_is_named(two_joint_character: Path) -> None:
    ch = load_character(two_joint_character)
    with pytest.raises(BmiError, match=r"the character has no joint 'left_ankle' .*needs "
                                       r"root, chest, right_hip"):
        ch.index("left_ankle")
