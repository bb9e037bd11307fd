"""EpisodeTracker: returns and lengths of finished episodes, log means, by hand."""

from __future__ import annotations

import math

import pytest
import torch

from bmi.rl.episodes import EpisodeTracker


def test_returns_lengths_and_log_means_by_hand() -> None:
    t = EpisodeTracker(num_envs=2, window=3)
    assert math.isnan(t.mean_return()) and math.isnan(t.mean_length())
    # env 0 ends after steps 2 and 3; env 1 after step 3
    t.step(torch.tensor([1.0, 10.0]), torch.tensor([False, False]), {"a": 1.0})
    t.step(torch.tensor([2.0, 20.0]), torch.tensor([True, False]), {"a": 3.0, "b": 5.0})
    t.step(torch.tensor([4.0, 30.0]), torch.tensor([True, True]), {})
    assert sorted(t.returns) == [3.0, 4.0, 60.0]
    assert sorted(t.lengths) == [1.0, 2.0, 3.0]
    assert t.mean_return() == pytest.approx(67.0 / 3) and t.mean_length() == 2.0
    logs, step_reward = t.pop_logs()
    assert logs == {"a": 2.0, "b": 5.0}  # each key over the steps that reported it
    assert step_reward == pytest.approx((5.5 + 11.0 + 17.0) / 3)
    assert t.pop_logs() == ({}, 0.0)
    # the window keeps the last 3 episodes; a new episode starts from zero
    t.step(torch.tensor([7.0, 1.0]), torch.tensor([True, False]), {})
    assert list(t.returns)[-1] == 7.0 and len(t.returns) == 3 and list(t.lengths)[-1] == 1.0
