"""The MIT Humanoid: joint order, mapping from the dataset's order, gains and limits."""

from bmi.robot.constants import (
    DATASET_JOINT_ORDER,
    DATASET_TO_MODEL,
    JOINT_NAMES,
    MODEL_TO_DATASET,
    NUM_JOINTS,
)

__all__ = ["DATASET_JOINT_ORDER", "DATASET_TO_MODEL", "JOINT_NAMES", "MODEL_TO_DATASET",
           "NUM_JOINTS"]
