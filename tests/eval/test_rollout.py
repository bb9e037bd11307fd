"""dataset_targets: the dataset frames an evaluation episode is compared with."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd

from bmi.eval.rollout import dataset_targets


def _data() -> SimpleNamespace:
    """Motion 0: trajectory 0 (frames 0-9), trajectory 1 (10-19); motion 1: trajectory 0
    (20-29). Frame i's latent state is i in every column."""
    frames = pd.DataFrame({"motion_id": [0] * 20 + [1] * 10,
                           "trajectory": [0] * 10 + [1] * 10 + [0] * 10})
    return SimpleNamespace(frames=frames, latent=np.repeat(np.arange(30.0)[:, None], 27, 1))


def test_step_t_is_compared_with_frame_start_plus_target_frame_plus_t() -> None:
    buffer = SimpleNamespace(start_frame=np.array([0, 12, 20]))
    got = dataset_targets(_data(), buffer, row=0, target_frame=3, steps=4)
    np.testing.assert_array_equal(got[:, 0], [3, 4, 5, 6])  # steps 0..3: frames 3..6
    assert got.shape == (4, 27)


def test_targets_stop_at_the_end_of_the_windows_trajectory() -> None:
    buffer = SimpleNamespace(start_frame=np.array([0, 12, 20]))
    # row 1 starts at frame 12 (trajectory 1 of motion 0): frames 14..19, then motion 1
    got = dataset_targets(_data(), buffer, row=1, target_frame=2, steps=100)
    np.testing.assert_array_equal(got[:, 0], np.arange(14, 20))
    got = dataset_targets(_data(), buffer, row=2, target_frame=5, steps=100)
    np.testing.assert_array_equal(got[:, 0], np.arange(25, 30))  # the dataset's end
