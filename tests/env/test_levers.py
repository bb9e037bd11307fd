"""The imitation levers of the environment: residual PD targets around the reference, the
decoded reference in the actor's observation, the height terms on the robot's bodies."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from bmi.config import EnvConfig, RewardTermConfig
from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.model import LatentParams
from bmi.latent.sequence import decode_frames, decode_targets
from bmi.motion import layout
from tests.env.conftest import env_config, tiny_checkpoint


@pytest.fixture(scope="module")
def mid(ckpt: LatentCheckpoint) -> LatentCheckpoint:
    """The tiny model with its target frame in the middle of the window (the cpu
    profile's), so that frames after it exist."""
    model = tiny_checkpoint()
    model.model.target_frame = 25
    assert model.model.encoder_digest() == ckpt.model.encoder_digest()
    return model


def _quiet(**overrides: object) -> EnvConfig:
    cfg = env_config(**overrides)
    dr = dataclasses.replace(cfg.domain_rand, observation_noise=False,
                             added_base_mass=(0.0, 0.0), push_interval_s=0.0)
    return dataclasses.replace(cfg, domain_rand=dr)


def _with_frames(cfg: EnvConfig, frames: tuple[int, ...]) -> EnvConfig:
    return dataclasses.replace(cfg, observation=dataclasses.replace(
        cfg.observation, reference_frames=frames))


def test_reference_offset_puts_the_pd_target_around_the_target_joints(
        ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    action = torch.linspace(-1, 1, 18).expand(3, 18)
    for offset in ("default", "reference"):
        env = TrackingEnv(dataclasses.replace(_quiet(num_envs=3), action_offset=offset),
                          ckpt, buffer, seed=4)
        env.record_physics = True
        target = env.target.clone()
        env.step(action)
        base = (env.default_joint_pos.float().expand(3, 18) if offset == "default"
                else target[:, layout.JOINT_POS])
        torch.testing.assert_close(env.post_physics.pd_target.float(),
                                   base + env.cfg.action_scale * action)
        env.close()


def test_decoded_frames_are_the_window_frames_and_frame_0_the_target(
        mid: LatentCheckpoint, buffer: LatentBuffer) -> None:
    ckpt = mid
    p = LatentParams(*(x[:6] for x in buffer.params))
    frames = decode_frames(ckpt, p, (1, 3))
    assert frames.shape == (6, 3, 27)
    assert torch.equal(frames[:, 0], decode_targets(ckpt, p))  # to the bit
    with torch.inference_mode():
        window = ckpt.denormalize(ckpt.model.decode(ckpt.model.signal(*p)).transpose(1, 2))
    t = ckpt.model.target_frame
    torch.testing.assert_close(frames, window[:, [t, t + 1, t + 3]], atol=1e-5, rtol=1e-4)
    with pytest.raises(ValueError, match=r"frames \(30,\) after the target frame 25 leave "
                                         "a window of 51"):
        decode_frames(ckpt, p, (30,))


def test_observed_reference_frames_in_the_robots_units(mid: LatentCheckpoint,
                                                         buffer: LatentBuffer) -> None:
    ckpt = mid
    env = TrackingEnv(_with_frames(_quiet(num_envs=3), (0, 2)), ckpt, buffer, seed=5)
    obs = env.step(torch.zeros(3, 18))[0]
    assert obs["policy"].shape == (3, 103 + 2 * 27)
    assert obs["critic"].shape == (3, 107 + 2 * 27)
    lay, o = env.obs_layout, env.cfg.observation
    assert (lay["reference_0"].start, lay["reference_2"].stop) == (103, 157)
    refs = env.references
    frames = decode_frames(ckpt, LatentParams(refs.phase, refs.frequency, refs.amplitude,
                                              refs.offset), (0, 2))
    torch.testing.assert_close(env.target, frames[:, 0])
    for k, frame in ((0, frames[:, 1]), (2, frames[:, 2])):
        block = obs["policy"][:, lay[f"reference_{k}"]]
        torch.testing.assert_close(block[:, 0:3], frame[:, 0:3] * o.lin_vel_scale)
        torch.testing.assert_close(block[:, 3:6], frame[:, 3:6] * o.ang_vel_scale)
        torch.testing.assert_close(block[:, 6:9], frame[:, 6:9])
        torch.testing.assert_close(block[:, 9:], frame[:, 9:] - env.default_joint_pos.float())
    # the critic sees the same blocks, without noise, before its privileged entries
    torch.testing.assert_close(obs["critic"][:, :157], obs["policy"])
    env.close()
    with pytest.raises(BmiError, match=r"reference_frames \[26\] lie past the latent model's "
                                       r"window \(target frame 25 of 51\)"):
        TrackingEnv(_with_frames(_quiet(num_envs=2), (26,)), ckpt, buffer, seed=5)


def test_height_terms_read_the_robots_and_the_references_bodies(
        ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    cfg = dataclasses.replace(_quiet(num_envs=3), rewards={
        "track_body_height": RewardTermConfig(1.0, {"tolerance": 0.09}),
        "track_foot_height": RewardTermConfig(1.0, {"tolerance": 0.01})})
    env = TrackingEnv(cfg, ckpt, buffer, seed=6)
    target_heights = env.reference_bodies.heights.clone()
    env.step(torch.zeros(3, 18))
    err = (env.body_heights - target_heights).square()
    expected = torch.stack([torch.exp(-err.mean(1) / 0.09),
                            torch.exp(-err[:, 1:3].mean(1) / 0.01)], dim=1) * env.dt
    torch.testing.assert_close(env.last_terms, expected)
    env.close()
