"""Proportions of both bodies and the scaled targets, against hand-computed lengths."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bmi.retarget.character import Character, forward_kinematics, load_character
from bmi.retarget.scaling import proportions, scale_targets
from bmi.robot.kinematics import load_model


@pytest.fixture(scope="module")
def character(shared_mocap: Path) -> Character:
    return load_character(shared_mocap / "character_humanoid3d.txt")


def test_segment_lengths_and_ratios(character: Character) -> None:
    """The MJCF's thigh: from the hip-pitch joint (0.08837, -0.00284, -0.01385) after a
    -15 deg pitch of the upper leg frame to the knee at (-0.01306, 0, -0.24916): 0.24950 m;
    shin 0.2785; upper arm 0.1025 + 0.1575; forearm 0.27. The character's: 0.421546,
    0.40987, 0.274788, 0.258947 (AttachY of knee, ankle, elbow, wrist). Soles: the robot's
    foot box is 0.02 high with its centre 0.03 under the ankle (0.04); the human's is
    0.055 high centred 0.0225 under it (0.05)."""
    p = proportions(load_model(), character)
    assert p.robot_lengths["thigh"] == pytest.approx(np.hypot(0.01306, 0.24916), abs=1e-6)
    assert p.robot_lengths["shin"] == pytest.approx(0.2785)
    assert p.robot_lengths["upper_arm"] == pytest.approx(0.26)
    assert p.robot_lengths["forearm"] == pytest.approx(0.27)
    assert p.human_lengths == pytest.approx({"thigh": 0.421546, "shin": 0.40987,
                                             "upper_arm": 0.274788, "forearm": 0.258947})
    assert p.robot_sole_drop == pytest.approx(0.04, abs=1e-6)
    assert p.human_sole_drop == pytest.approx(0.05)
    assert p.s_leg == pytest.approx((np.hypot(0.01306, 0.24916) + 0.2785 + 0.04)
                                    / (0.421546 + 0.40987 + 0.05), abs=1e-6)
    assert p.ratios["shin"] == pytest.approx(0.2785 / 0.40987)
    # the pelvis: the hips' midpoint, 0.12 m under the base and 0.03 m forward
    np.testing.assert_allclose(p.pelvis, [0.0314, 0.0, -0.1213], atol=1e-4)


def test_targets_keep_directions_and_take_the_robots_lengths(character: Character,
                                                            ) -> None:
    """A random pose: every target segment has the robot's length and the human's
    direction, and the pelvis is the human root scaled by s_leg."""
    p = proportions(load_model(), character)
    rng = np.random.default_rng(0)
    n = 5
    local = [None if t in ("none", "fixed") else
             (Rotation.from_rotvec(rng.normal(0, 0.5, (n, 3))) if t == "spherical" else
              Rotation.from_rotvec(rng.uniform(-1, 0, (n, 1)) * [0.0, -1.0, 0.0]))
             for t in character.types]
    root = rng.normal(0, 1, (n, 3)) + np.array([0.0, 0.0, 1.0])
    pos, rots = forward_kinematics(character, root, Rotation.from_rotvec(
        rng.normal(0, 0.3, (n, 3))), local)
    tg = scale_targets(p, character, pos, rots)
    base_rot = rots[0]
    np.testing.assert_allclose(tg.base_pos + base_rot.apply(p.pelvis), p.s_leg * root,
                               atol=1e-12)
    for s in ("left", "right"):
        hip = tg.base_pos + base_rot.apply(p.hip[s])
        thigh = tg.points["knee"][s] - hip
        human = pos[:, character.index(f"{s}_knee")] - pos[:, character.index(f"{s}_hip")]
        np.testing.assert_allclose(np.linalg.norm(thigh, axis=1), p.robot_lengths["thigh"])
        np.testing.assert_allclose(thigh / np.linalg.norm(thigh, axis=1, keepdims=True),
                                   human / np.linalg.norm(human, axis=1, keepdims=True),
                                   atol=1e-12)
        fore = tg.points["hand"][s] - tg.points["elbow"][s]
        np.testing.assert_allclose(np.linalg.norm(fore, axis=1), p.robot_lengths["forearm"])
        ankle = rots[character.index(f"{s}_ankle")]
        assert np.allclose((tg.foot_rot[s].inv() * ankle).magnitude(), 0.0)
