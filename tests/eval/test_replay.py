"""Kinematic replay of latent states and the decoded-reference metrics.

Hand-made references with known kick and flight times; the replay of the dataset's own
27-d states reproduces the metrics of its recorded positions; the decoded sequences are
the targets an environment shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from bmi.config import PrepareConfig, from_dict
from bmi.data.prepare import prepare
from bmi.data.prepared_dataset import PreparedDataset
from bmi.env.tracking_env import TrackingEnv
from bmi.eval.dataset_metrics import reference_metrics
from bmi.latent.fidelity import ratios, sequence_fidelity
from bmi.latent.model import LatentParams
from bmi.latent.sequence import decode_sequences
from bmi.motion import layout
from bmi.motion.replay import replay
from bmi.robot.kinematics import GRAVITY, default_joint_pos, load_model
from tests.conftest import profile
from tests.env.conftest import env_config, tiny_buffer, tiny_checkpoint

DT = 0.02


def _standing(frames: int) -> np.ndarray:
    """Latent states of the default pose, upright, at rest. ``(T, 27)``."""
    s = np.zeros((frames, 27))
    s[:, layout.GRAVITY] = [0.0, 0.0, -1.0]
    s[:, layout.JOINT_POS] = default_joint_pos()
    return s


def test_a_kick_of_known_length() -> None:
    """The right leg swings forward (hip pitch -1.2, knee 0.3) in frames 10..29 of 100."""
    model = load_model()
    s = _standing(100)
    hip, knee = 9 + 7, 9 + 8  # right hip pitch, right knee (model order)
    s[10:30, hip], s[10:30, knee] = -1.2, 0.3
    out = replay(model, s, DT)
    heights = out.sole_heights
    assert np.allclose(heights[:10].min(axis=1), 0.0, atol=1e-9)  # a foot is on the floor
    kicking = heights[:, 1] > 0.10
    assert kicking.sum() == 20 and kicking[10:30].all()
    fid = sequence_fidelity(model, s[None], foot=1, dt=DT, kick_height=0.10, jump_height=0.05)
    assert fid["kick_time_pct"] == pytest.approx(20.0)
    assert fid["jump_time_pct"] == 0.0
    assert fid["kick_height"] == pytest.approx(float(heights[10:30, 1].max()))
    # leg amplitude: two of the ten leg joints jump between two values 20 % of the time
    expected = (np.std(np.r_[np.full(80, -0.4), np.full(20, -1.2)])
                + np.std(np.r_[np.full(80, 0.9), np.full(20, 0.3)])) / 10
    assert fid["leg_amplitude"] == pytest.approx(expected)


def test_a_take_off_flies_ballistically() -> None:
    """Upright, still pose; one frame with 2 m/s upward velocity in contact."""
    model = load_model()
    s = _standing(60)
    s[5, 2] = 2.0  # base-frame z = world z when upright
    out = replay(model, s, DT)
    floor = out.qpos[0, 2]
    h = out.qpos[:, 2] - floor
    # by hand, semi-implicit steps from frame 5: v_k = 2 - k g dt, h_k = sum of v_j dt
    v, z, expected = 2.0, 0.0, np.zeros(60)
    for k in range(6, 60):
        v -= GRAVITY * DT
        z += v * DT
        if z <= 0:
            break
        expected[k] = z
    np.testing.assert_allclose(h, expected, atol=1e-9)
    airborne = (out.sole_heights > 0.05).all(axis=1)
    assert airborne.sum() == ((expected + out.sole_heights[0].min()) > 0.05).sum() > 10
    # a stance velocity error of 0.1 m/s lifts it by 0.1 dt at most, far below any threshold
    s = _standing(60)
    s[:, 2] = 0.1
    assert replay(model, s, DT).qpos[:, 2].max() - floor < 0.003


def test_yaw_and_position_integrate_the_velocities() -> None:
    s = _standing(11)
    s[:, 0], s[:, 5] = 1.0, 0.5  # forward 1 m/s, yaw rate 0.5 rad/s
    q = replay(load_model(), s, DT).qpos
    yaw = 2 * np.arctan2(q[:, 6], q[:, 3])
    np.testing.assert_allclose(yaw, 0.5 * DT * np.arange(11), atol=1e-9)
    speed = np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1) / DT
    np.testing.assert_allclose(speed, 1.0, atol=1e-9)


def test_ratios_by_hand() -> None:
    decoded = {"kick": {"kick_time_pct": 30.0, "kick_height": 0.2},
               "jump": {"jump_time_pct": 8.0}}
    reference = {"kick": {"kick_time_pct": 40.0, "kick_height": 0.25},
                 "jump": {"jump_time_pct": 0.0}}
    out = ratios(decoded, reference)
    assert out["decoded_kick_time_ratio"] == pytest.approx(0.75)
    assert out["decoded_kick_height_ratio"] == pytest.approx(0.8)
    assert out["decoded_jump_time_ratio"] is None  # undefined: the dataset never jumps
    assert ratios({}, reference)["decoded_kick_time_ratio"] is None


def test_decoded_sequences_are_the_environments_targets() -> None:
    ckpt = tiny_checkpoint()
    buffer = tiny_buffer(ckpt)
    env = TrackingEnv(env_config(num_envs=3, episode_length_s=2.0), ckpt, buffer, seed=0,
                      end_on_tracking=False)
    rows = torch.tensor([4, 9, 17])
    env.restart(torch.arange(3), rows, buffer.params.phase[rows])
    shown = []
    for _ in range(30):
        shown.append(env.target.clone())
        env.step(torch.zeros(3, 18))
    start = LatentParams(*(p[rows] for p in buffer.params))
    decoded = decode_sequences(ckpt, start, 30, env.dt)
    torch.testing.assert_close(decoded.float(), torch.stack(shown, 1), atol=1e-5, rtol=1e-5)
    env.close()


@pytest.fixture(scope="module")
def prepared(real_dataset: Path) -> PreparedDataset:
    cfg = from_dict(PrepareConfig, profile("cpu")["prepare"], "prepare")
    return prepare(cfg, real_dataset).train


def test_replaying_the_datasets_states_reproduces_its_positions(
        prepared: PreparedDataset) -> None:
    model = load_model()
    recorded, feet = reference_metrics(model, prepared, 0.10, 0.05)
    for motion in ("kick", "jump"):
        rows = (prepared.frames["motion"] == motion).to_numpy()
        states = prepared.latent[rows].reshape(10, 240, 27)
        fid = sequence_fidelity(model, states, feet[motion], prepared.dt, 0.10, 0.05)
        for key, tol in (("kick_time_pct", 1.5), ("kick_height", 0.01),
                         ("jump_time_pct", 1.5)):
            assert fid[key] == pytest.approx(recorded[motion][key], abs=tol), (motion, key)
