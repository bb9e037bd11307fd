"""Evaluation rollouts: episode bookkeeping, the frozen learning state, and the dataset
frames an evaluation episode is compared with."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import torch

from bmi.config import EvaluateConfig, PretrainConfig, from_dict
from bmi.env.tracking_env import TrackingEnv
from bmi.eval.evaluation import eval_env_config, evaluation_env
from bmi.eval.rollout import dataset_targets, run_episodes
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.ppo import make_ppo
from tests.conftest import profile
from tests.env.conftest import env_config, env_params, tiny_buffer, tiny_checkpoint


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


# ---------------------------------------------------------------- run_episodes
def _evaluate_cfg() -> EvaluateConfig:
    """The smoke profile's evaluation, 0.2 s (10 policy steps) an episode."""
    return from_dict(EvaluateConfig, profile("smoke")["evaluate"] | {"episode_length_s": 0.2},
                     "evaluate")


def _eval_env(ckpt: LatentCheckpoint, buffer: LatentBuffer, **env_overrides: object
              ) -> TrackingEnv:
    return TrackingEnv(eval_env_config(env_config(**env_overrides), _evaluate_cfg(), 4), ckpt,
                       buffer, seed=0, end_on_tracking=False)


class _Zero(torch.nn.Module):
    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        return torch.zeros(len(obs["policy"]), 18)


def test_episodes_that_time_out_are_full_length_and_did_not_fall() -> None:
    ckpt = tiny_checkpoint()
    buffer = tiny_buffer(ckpt)
    env = _eval_env(ckpt, buffer)
    rows = [0, 5, 9, 12]
    assert env.max_episode_length == 10  # 0.2 s at 50 Hz
    # what the first step tracks: the reference decoded at each window's own phase
    env.restart(torch.arange(4), torch.tensor(rows), buffer.params.phase[rows])
    first_target = env.target.numpy().copy()
    episodes = run_episodes(env, _Zero(), rows, ["run", "jog", "run", "jog"], 0.0)
    assert [len(e.arrays.qpos) for e in episodes] == [10] * 4
    assert [e.fell for e in episodes] == [False] * 4
    assert [e.row for e in episodes] == rows and episodes[1].motion == "jog"
    for i, e in enumerate(episodes):
        np.testing.assert_array_equal(e.arrays.target[0], first_target[i])
        assert e.arrays.latent.shape == (10, 4, ckpt.model.latent_channels)
        np.testing.assert_allclose(e.arrays.latent[0, 0], buffer.params.phase[rows[i]])
        assert e.tracking_failed.shape == (10,)
    env.close()


class _Constant(torch.nn.Module):
    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        return torch.full((len(obs["policy"]), 18), 0.25)


def test_episodes_end_at_their_first_fall() -> None:
    ckpt = tiny_checkpoint()
    buffer = tiny_buffer(ckpt)
    params = env_params()["termination"] | {"min_base_height": 5.0}  # every base "too low"
    env = _eval_env(ckpt, buffer, termination=params)
    episodes = run_episodes(env, _Constant(), [1, 2, 3, 4], ["run"] * 4, 0.0)
    assert [len(e.arrays.qpos) for e in episodes] == [1] * 4  # fell on the first step
    assert all(e.fell for e in episodes)
    for e in episodes:  # the action of the falling step, not the restart's zero
        np.testing.assert_array_equal(e.arrays.action, np.full((1, 18), 0.25, np.float32))
    env.close()


def test_evaluation_holds_the_trained_threshold_and_tolerances(tmp_path: Path) -> None:
    """The policy's saved learning state is loaded and does not move while evaluating,
    however the episodes end."""
    ckpt = tiny_checkpoint()
    buffer = tiny_buffer(ckpt)
    pre = from_dict(PretrainConfig, profile("smoke")["pretrain"], "pretrain")
    cfg = env_config(adaptive_tolerance={"enabled": True, "ema": 0.5})
    trained = _eval_env(ckpt, buffer, adaptive_tolerance={"enabled": True, "ema": 0.5})
    alg = make_ppo(trained, pre, "cpu")
    state = trained.learning_state()
    state["curriculum"] = {"mean_length": 0.1, "threshold": [0.33, 0.3, 0.3, 0.4, 0.4]}
    state["tolerances"]["tolerance"]["track_lin_vel"] = 2.5
    path = tmp_path / "policy.pt"
    ckpt_io.save_policy(path, alg, 1, [], "f" * 64, {}, state)
    trained.close()

    env, policy = evaluation_env(cfg, _evaluate_cfg(), pre, ckpt, buffer,
                                 ckpt_io.load_policy(path), path, 4)
    assert env.curriculum.by_group() == pytest.approx({"base": 0.33, "feet": 0.3, "hands": 0.4})
    assert env.tolerances.tolerance["track_lin_vel"] == 2.5
    run_episodes(env, policy, [0, 1, 2, 3], ["run"] * 4, 0.0)  # 4 full-length episodes end
    assert env.curriculum.threshold.tolist() == pytest.approx([0.33, 0.3, 0.3, 0.4, 0.4])
    assert env.curriculum.mean_length == 0.1
    assert env.tolerances.tolerance["track_lin_vel"] == 2.5
    assert not env.end_on_tracking
    env.close()
