"""Index layout of the 27-d latent state: the paper's state table, in our model's joint
order (``bmi.robot.JOINT_NAMES``: left leg, right leg, left arm, right arm). The policy
observation's layout is ``bmi.env.observations.observation_layout``.
"""

from __future__ import annotations

from bmi.robot.constants import ARM_JOINTS, JOINT_NAMES, LEG_JOINTS

NUM_JOINTS = len(JOINT_NAMES)

# ------------------------------------------------------------------ latent state (27)
LIN_VEL = slice(0, 3)
"""Base linear velocity in the base frame, m/s."""
ANG_VEL = slice(3, 6)
"""Base angular velocity in the base frame, rad/s."""
GRAVITY = slice(6, 9)
"""Unit gravity vector in the base frame."""
JOINT_POS = slice(9, 9 + NUM_JOINTS)
"""Joint positions, rad, model order."""
STATE_DIM = 9 + NUM_JOINTS

LEG_INDEX: tuple[int, ...] = tuple(JOINT_NAMES.index(n) for n in LEG_JOINTS)
ARM_INDEX: tuple[int, ...] = tuple(JOINT_NAMES.index(n) for n in ARM_JOINTS)
LEG_L_INDEX: tuple[int, ...] = tuple(i for i in LEG_INDEX if JOINT_NAMES[i].startswith("left_"))
LEG_R_INDEX: tuple[int, ...] = tuple(i for i in LEG_INDEX if JOINT_NAMES[i].startswith("right_"))
ARM_L_INDEX: tuple[int, ...] = tuple(i for i in ARM_INDEX if JOINT_NAMES[i].startswith("left_"))
ARM_R_INDEX: tuple[int, ...] = tuple(i for i in ARM_INDEX if JOINT_NAMES[i].startswith("right_"))
