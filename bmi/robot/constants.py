"""Constants of the MIT Humanoid, defined once, by joint name.

``JOINT_NAMES`` is our model's joint order: the order in which the URDF
(``humanoid_R_sf.urdf``) lists its revolute joints, which is the order MuJoCo gives
them (left leg, right leg, left arm, right arm). The FLD dataset stores joints in
Isaac Gym's order (left leg, left arm, right leg, right arm; see the dataset README).
Reading the dataset's columns in the model's order puts the feet up to 12 cm under the
floor, so every conversion goes through the two index maps below.
"""

from __future__ import annotations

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
