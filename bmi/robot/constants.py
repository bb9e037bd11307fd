"""Constants of the MIT Humanoid, defined once, by joint name.

``JOINT_NAMES`` is our model's joint order: the order in which the URDF
(``humanoid_R_sf.urdf``) lists its revolute joints, which is the order MuJoCo gives
them (left leg, right leg, left arm, right arm). The FLD dataset stores joints in
Isaac Gym's order (left leg, left arm, right leg, right arm; see the dataset README).
Reading the dataset's columns in the model's order puts the feet up to 12 cm under the
floor, so every conversion goes through the two index maps below.
"""

from __future__ import annotations

from pathlib import Path

_LEG = ("hip_yaw", "hip_abad", "hip_pitch", "knee", "ankle")
_ARM = ("shoulder_pitch", "shoulder_abad", "shoulder_yaw", "elbow")

JOINT_NAMES: tuple[str, ...] = (
    *(f"left_{j}" for j in _LEG),
    *(f"right_{j}" for j in _LEG),
    *(f"left_{j}" for j in _ARM),
    *(f"right_{j}" for j in _ARM),
)
"""Our model's joint order (MuJoCo's order of the URDF's joints)."""

DATASET_JOINT_ORDER: tuple[str, ...] = (
    *(f"left_{j}" for j in _LEG),
    *(f"left_{j}" for j in _ARM),
    *(f"right_{j}" for j in _LEG),
    *(f"right_{j}" for j in _ARM),
)
"""The dataset's joint order (Isaac Gym's), columns 16:34 and 34:52."""

NUM_JOINTS = len(JOINT_NAMES)

DATASET_TO_MODEL: tuple[int, ...] = tuple(DATASET_JOINT_ORDER.index(n) for n in JOINT_NAMES)
"""``q_model = q_dataset[..., DATASET_TO_MODEL]``."""

MODEL_TO_DATASET: tuple[int, ...] = tuple(JOINT_NAMES.index(n) for n in DATASET_JOINT_ORDER)
"""``q_dataset = q_model[..., MODEL_TO_DATASET]``."""

LEG_JOINTS: tuple[str, ...] = tuple(n for n in JOINT_NAMES if n.split("_", 1)[1] in _LEG)
ARM_JOINTS: tuple[str, ...] = tuple(n for n in JOINT_NAMES if n.split("_", 1)[1] in _ARM)

# ----------------------------------------------------------------------- the MJCF model
MJCF_PATH = Path(__file__).with_name("mit_humanoid.xml")
"""The robot as a complete MuJoCo scene (floor, actuators, sensors); see its header."""

BASE_BODY = "base"
FOOT_BODIES: tuple[str, str] = ("left_foot", "right_foot")
FOOT_GEOMS: tuple[str, str] = ("left_foot", "right_foot")

TOTAL_MASS = 24.25
"""kg: base 7.95 plus 16.30 of limbs (the URDF's figures)."""

DEFAULT_POSE: dict[str, float] = {n: 0.0 for n in JOINT_NAMES} | {
    f"{side}_{j}": v for side in ("left", "right")
    for j, v in (("hip_pitch", -0.4), ("knee", 0.9), ("ankle", -0.45))
}
"""FLD's default joint angles (the PD targets at zero action), rad."""

KP: dict[str, float] = {n: 30.0 if n in LEG_JOINTS else 40.0 for n in JOINT_NAMES}
KD: dict[str, float] = dict.fromkeys(JOINT_NAMES, 5.0)
"""The paper's PD gains: (30, 5) on the legs, (40, 5) on the arms."""

EFFORT_LIMIT: dict[str, float] = {
    n: {"hip_yaw": 34.0, "hip_abad": 34.0, "hip_pitch": 72.0, "knee": 144.0, "ankle": 68.0,
        "shoulder_pitch": 34.0, "shoulder_abad": 34.0, "shoulder_yaw": 34.0,
        "elbow": 55.0}[n.split("_", 1)[1]]
    for n in JOINT_NAMES
}
"""The URDF's effort limits, N m."""

VELOCITY_LIMIT: dict[str, float] = {
    n: {"hip_yaw": 48.0, "hip_abad": 48.0, "hip_pitch": 40.0, "knee": 20.0, "ankle": 24.0,
        "shoulder_pitch": 48.0, "shoulder_abad": 48.0, "shoulder_yaw": 48.0,
        "elbow": 30.0}[n.split("_", 1)[1]]
    for n in JOINT_NAMES
}
"""The URDF's joint velocity limits, rad/s (retargeted motions respect them)."""
