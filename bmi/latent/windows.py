"""Groups of consecutive frames within one trajectory: the windows the latent model trains
on (window + horizon frames) and the windows the buffer encodes (one window)."""

from __future__ import annotations

import numpy as np
import torch

from bmi.data.prepared_dataset import PreparedDataset
from bmi.errors import BmiError


def group_starts(data: PreparedDataset, length: int, stride: int = 1) -> np.ndarray:
    """First frame of every group of ``length`` consecutive frames within one trajectory."""
    starts = [first + np.arange(0, n - length + 1, stride)
              for _, _, first, n in data.segments() if n >= length]
    if not starts:
        raise BmiError(f"no trajectory holds {length} frames (window + horizon); "
                       "lower train_latent.horizon or use longer motions")
    return np.concatenate(starts)


def gather_groups(states: torch.Tensor, starts: torch.Tensor, length: int) -> torch.Tensor:
    """Shape: ``states (frames, d)``, ``starts (B,)`` -> ``(B, length, d)``."""
    return states[starts[:, None] + torch.arange(length)]
