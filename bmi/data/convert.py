"""Conversion from the dataset's conventions to ours (see ``bmi.data.format``)."""

from __future__ import annotations

import torch

from bmi.data import format as fmt
from bmi.robot import DATASET_TO_MODEL, JOINT_NAMES, MODEL_TO_DATASET

LATENT_NAMES: tuple[str, ...] = (
    "v_x", "v_y", "v_z", "w_x", "w_y", "w_z", "g_x", "g_y", "g_z",
    *(f"q_{n}" for n in JOINT_NAMES),
)
"""Names of the 27 latent-state columns, in order."""

FULL_NAMES: tuple[str, ...] = (
    "p_x", "p_y", "p_z", "quat_w", "quat_x", "quat_y", "quat_z", *LATENT_NAMES,
    *(f"qd_{n}" for n in JOINT_NAMES),
)
"""Names of the 52 full-state columns (our conventions), in order."""


def raw_to_full(raw: torch.Tensor) -> torch.Tensor:
    """Dataset frames to our full state.

    Quaternion x, y, z, w becomes w, x, y, z; joints are reordered from Isaac Gym's
    order to ``JOINT_NAMES``. Shape: ``(..., 52) -> (..., 52)``.
    """
    idx = torch.tensor(DATASET_TO_MODEL)
    quat = raw[..., fmt.BASE_QUAT]
    return torch.cat(
        [
            raw[..., fmt.BASE_POS],
            quat[..., 3:4],
            quat[..., 0:3],
            raw[..., fmt.BASE_LIN_VEL],
            raw[..., fmt.BASE_ANG_VEL],
            raw[..., fmt.PROJECTED_GRAVITY],
            raw[..., fmt.JOINT_POS][..., idx],
            raw[..., fmt.JOINT_VEL][..., idx],
        ],
        dim=-1,
    )


def full_to_latent(full: torch.Tensor) -> torch.Tensor:
    """The 27-d latent state (v, w, g, q) of full states. Shape: ``(..., 52) -> (..., 27)``."""
    return full[..., fmt.LATENT_FROM_FULL]
