"""Index layouts of the 27-d latent state and the 103-d policy observation.

The latent state is the paper's state table, in our model's joint order
(``bmi.robot.JOINT_NAMES``: left leg, right leg, left arm, right arm). The observation is
the paper's observation table, entry for entry.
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


# ------------------------------------------------------------------ observation (103)
def observation_layout(latent_channels: int,
                       reference_frames: tuple[int, ...] = ()) -> dict[str, slice]:
    """Name -> columns of the policy observation (paper appendix, observation table), then
    one 27-d ``reference_<k>`` block per observed reference frame ``k`` (frames after the
    target frame; ``env.observation.reference_frames``)."""
    sizes = [("lin_vel", 3), ("ang_vel", 3), ("gravity", 3), ("joint_pos", NUM_JOINTS),
             ("joint_vel", NUM_JOINTS), ("last_action", NUM_JOINTS),
             ("phase_sin", latent_channels), ("phase_cos", latent_channels),
             ("frequency", latent_channels), ("amplitude", latent_channels),
             ("offset", latent_channels),
             *((f"reference_{k}", STATE_DIM) for k in reference_frames)]
    layout, start = {}, 0
    for name, size in sizes:
        layout[name] = slice(start, start + size)
        start += size
    return layout
