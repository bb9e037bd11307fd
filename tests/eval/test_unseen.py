"""Evaluating unseen motions: their references, observed as in training, and their errors
against the motion's own frames, by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from bmi.config import EvaluateConfig, PrepareConfig, PretrainConfig, from_dict
from bmi.data.prepare import prepare
from bmi.data.synthetic import write_synthetic_dataset
from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.eval.evaluation import eval_env_config, evaluate_motions, evaluation_env
from bmi.eval.rollout import dataset_targets
from bmi.io import save_tensors, write_json
from bmi.latent.buffer import LatentBuffer, build_buffer, pick_rows
from bmi.latent.model import LatentParams
from bmi.latent.sequence import decode_sequences
from bmi.motion.metrics import tracking_errors
from bmi.motion.replay import replay
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.ppo import make_ppo
from bmi.robot.kinematics import load_model
from tests.conftest import profile
from tests.env.conftest import env_config, tiny_buffer, tiny_checkpoint


def _cfgs() -> tuple[EvaluateConfig, PretrainConfig]:
    ev = from_dict(EvaluateConfig, profile("smoke")["evaluate"] | {
        "episode_length_s": 0.2, "episodes_per_motion": 2}, "evaluate")
    return ev, from_dict(PretrainConfig, profile("smoke")["pretrain"], "pretrain")


def _policy(tmp_path: Path, ckpt, trained: LatentBuffer) -> Path:
    """A policy saved with the learning state of an env on ``trained``."""
    ev, pre = _cfgs()
    env = TrackingEnv(eval_env_config(env_config(), ev, 4), ckpt, trained, seed=0)
    alg = make_ppo(env, pre, "cpu")
    state = env.learning_state()
    state["curriculum"] = {"mean_length": 0.1, "threshold": 0.31}
    path = tmp_path / "policy.pt"
    ckpt_io.save_policy(path, alg, 1, [], "f" * 64, {}, state)
    env.close()
    return path


def test_unseen_references_are_observed_with_the_trained_buffers_statistics(
        tmp_path: Path) -> None:
    ckpt = tiny_checkpoint()
    trained = tiny_buffer(ckpt)  # run, jog: 2 motions
    g = tiny_buffer(ckpt, rows=12, seed=5)
    unseen = LatentBuffer(g.params, torch.arange(12) % 3, g.trajectory[:12], g.start_frame[:12],
                          ["mocap_a", "mocap_b", "mocap_c"], g.model_sha256, g.encoder_digest)
    path = _policy(tmp_path, ckpt, trained)
    ev, pre = _cfgs()
    data = ckpt_io.load_policy(path)
    with pytest.raises(BmiError, match="sampler state has 8 cells"):  # 2 motions vs 3
        evaluation_env(env_config(), ev, pre, ckpt, unseen, data, path, 3)
    env, _ = evaluation_env(env_config(), ev, pre, ckpt, unseen, data, path, 3,
                            trained_buffer=trained)
    # the rest of the learning state is the policy's
    assert env.curriculum.threshold.tolist() == pytest.approx([0.31] * 5)
    assert env.sampler.motion_names == ["mocap_a", "mocap_b", "mocap_c"]
    rows = torch.tensor([0, 4, 11])
    env.restart(torch.arange(3), rows, unseen.params.phase[rows])
    theta, mean, std = unseen.theta()[rows], trained.theta().mean(0), trained.theta().std(0)
    observed = env.obs["policy"][:, env.obs_layout["frequency"].start:]
    torch.testing.assert_close(observed, ((theta - mean) / std).clamp(-100, 100))
    env.close()


@pytest.fixture
def clip_data(tmp_path: Path):
    """Training motions and one unseen clip (75 frames), prepared."""
    raw, rt = tmp_path / "raw", tmp_path / "rt"
    write_synthetic_dataset(raw, trajectories=2, steps=80, seed=0)
    (rt / "motions").mkdir(parents=True)
    clip = torch.load(raw / "motion_data_jump.pt", weights_only=True)[:1, 5:]
    save_tensors(rt / "motions" / "m.pt", clip)
    write_json(rt / "manifest.json", {"motions": [{"name": "mocap_hop", "file": "motions/m.pt"}]})
    return prepare(from_dict(PrepareConfig, profile("smoke")["prepare"], "prepare"), raw, rt)


def test_unseen_motions_are_evaluated_against_their_own_frames(tmp_path: Path,
                                                               clip_data) -> None:
    train, unseen_data = clip_data
    ckpt = tiny_checkpoint()
    trained = build_buffer(ckpt.model, train, 20, 256, "0" * 64)
    unseen = build_buffer(ckpt.model, unseen_data, 1, 256, "0" * 64)
    path = _policy(tmp_path, ckpt, trained)
    ev, pre = _cfgs()
    result = evaluate_motions(env_config(), ev, pre, ckpt, unseen, unseen_data,
                              ckpt_io.load_policy(path), path, trained_buffer=trained)
    assert result.motions == ["mocap_hop"] and len(result.nominal) == 2
    m = result.per_motion["mocap_hop"]
    assert 0.0 <= m["survival_rate"] <= 1.0 and np.isfinite(m["data_state_mse"])
    # the decoded references against the clip's frames, by hand: each picked window's
    # reference, step t against frame start + target_frame + t, while the clip lasts
    rows = pick_rows(unseen, "mocap_hop", 2)
    start = LatentParams(*(p[torch.tensor(rows)] for p in unseen.params))
    decoded = decode_sequences(ckpt, start, 10, 0.02).numpy()
    errors = []
    for k, row in enumerate(rows):
        frames = dataset_targets(unseen_data, unseen, row, ckpt.model.target_frame, 10)
        first = int(unseen.start_frame[row]) + ckpt.model.target_frame
        np.testing.assert_array_equal(frames, unseen_data.latent[first:first + len(frames)])
        errors.append(np.mean((decoded[k, :len(frames)] - frames) ** 2))
    assert result.decoded["mocap_hop"]["data_state_mse"] == pytest.approx(np.mean(errors))
    # the first episode's decoded reference, replayed, over the whole episode
    ref = result.reference_heights
    assert list(ref.columns) == ["motion", "episode", "time_s", "left_foot", "right_foot"]
    assert set(ref["motion"]) == {"mocap_hop"} and set(ref["episode"]) == {0}
    np.testing.assert_allclose(ref["time_s"], (np.arange(10) + 1) * 0.02)
    replayed = replay(load_model(), decoded[:1], 0.02).sole_heights[0]
    np.testing.assert_allclose(ref[["left_foot", "right_foot"]].to_numpy(), replayed,
                               rtol=1e-5, atol=1e-6)
    # the robot against the same frames
    e = result.nominal[0]
    frames = dataset_targets(unseen_data, unseen, e.row, ckpt.model.target_frame, 10)
    n = min(len(frames), len(e.arrays.state))
    own = tracking_errors(e.arrays.state[:n], frames[:n])["state_mse"]
    assert own >= 0 and np.isfinite(own)
