from __future__ import annotations

import torch

from bmi.data.convert import FULL_NAMES, LATENT_NAMES, full_to_latent, raw_to_full
from bmi.robot import DATASET_JOINT_ORDER, DATASET_TO_MODEL, JOINT_NAMES


def test_joint_orders() -> None:
    assert JOINT_NAMES[:5] == ("left_hip_yaw", "left_hip_abad", "left_hip_pitch", "left_knee",
                               "left_ankle")
    assert JOINT_NAMES[5] == "right_hip_yaw" and JOINT_NAMES[10] == "left_shoulder_pitch"
    assert DATASET_JOINT_ORDER[5] == "left_shoulder_pitch"
    assert DATASET_JOINT_ORDER[9] == "right_hip_yaw"
    assert sorted(JOINT_NAMES) == sorted(DATASET_JOINT_ORDER) and len(set(JOINT_NAMES)) == 18
    # right_hip_yaw is dataset column 16 + 9 and model joint 5
    assert DATASET_TO_MODEL[5] == 9


def test_raw_to_full_by_hand() -> None:
    raw = torch.arange(52, dtype=torch.float32).view(1, 52)
    full = raw_to_full(raw)[0]
    assert full[:3].tolist() == [0, 1, 2]
    assert full[3:7].tolist() == [6, 3, 4, 5]  # x y z w -> w x y z
    assert full[7:16].tolist() == list(range(7, 16))
    assert full[16 + 5].item() == 16 + 9  # right_hip_yaw position
    assert full[34 + 10].item() == 34 + 5  # left_shoulder_pitch velocity
    assert sorted(full.tolist()) == list(range(52))  # a permutation: nothing lost or doubled
    assert torch.equal(full_to_latent(full), full[7:34])
    assert len(FULL_NAMES) == 52 and len(LATENT_NAMES) == 27
    assert FULL_NAMES[16 + 5] == "q_right_hip_yaw"
