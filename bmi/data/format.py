"""Column layouts of the raw dataset and of the project's own state conventions.

Raw FLD file (``motion_data_<name>.pt``): float tensor ``[trajectories, steps, 52]``,
frame time 0.02 s, quaternion **x, y, z, w**, joints in Isaac Gym's order.

Our full state (52 columns, same blocks, our conventions): base position (world),
base quaternion **w, x, y, z** (MuJoCo's order), base linear velocity (base frame),
base angular velocity (base frame), projected gravity (base frame), 18 joint positions
and 18 joint velocities in ``bmi.robot.JOINT_NAMES`` order.

Latent state (27 columns, paper appendix): v (3), w (3), g (3), q (18).
"""

from __future__ import annotations

RAW_DIM = 52
BASE_POS = slice(0, 3)
BASE_QUAT = slice(3, 7)
BASE_LIN_VEL = slice(7, 10)
BASE_ANG_VEL = slice(10, 13)
PROJECTED_GRAVITY = slice(13, 16)
JOINT_POS = slice(16, 34)
JOINT_VEL = slice(34, 52)

LATENT_FROM_FULL = slice(7, 34)
"""The latent state is columns 7:34 of the full state (v, w, g, q), in either convention."""
