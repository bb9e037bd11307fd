"""Adaptive tracking tolerance: the update by hand, it never loosens, and the env uses it."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch

from bmi.config import AdaptiveToleranceConfig, RewardTermConfig
from bmi.env.adaptive_tolerance import TrackingTolerances
from bmi.env.rewards import build_terms
from bmi.env.tracking_env import TrackingEnv
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from tests.env.conftest import env_config


def _tolerances(enabled: bool = True, ema: float = 0.5) -> TrackingTolerances:
    terms = build_terms({"track_lin_vel": RewardTermConfig(1.0, {"tolerance": 5.0}),
                         "track_gravity": RewardTermConfig(1.0, {"tolerance": 1.0}),
                         "torque": RewardTermConfig(-1e-5, {})})
    return TrackingTolerances(terms, AdaptiveToleranceConfig(enabled, ema))


def test_update_by_hand_and_never_loosens() -> None:
    s = _tolerances()
    assert s.tolerance == {"track_lin_vel": 5.0, "track_gravity": 1.0}  # tracking terms only
    valid = torch.tensor([True, True, False])
    # lin vel: batch mean over the valid robots (1 + 3) / 2 = 2; tolerance 5 -> ema 3.5
    # gravity: mean 0.5; tolerance 1 -> ema 0.75
    s.update({"track_lin_vel": torch.tensor([1.0, 3.0, 100.0]),
              "track_gravity": torch.tensor([0.5, 0.5, 100.0])}, valid)
    assert s.tolerance == pytest.approx({"track_lin_vel": 3.5, "track_gravity": 0.75})
    # errors grow: the EMAs rise (3.5 -> 6.75, 0.75 -> 2.375) but the tolerances stay
    s.update({"track_lin_vel": torch.tensor([10.0, 10.0, 0.0]),
              "track_gravity": torch.tensor([4.0, 4.0, 0.0])}, valid)
    assert s.ema == pytest.approx({"track_lin_vel": 6.75, "track_gravity": 2.375})
    assert s.tolerance == pytest.approx({"track_lin_vel": 3.5, "track_gravity": 0.75})
    s.update({"track_lin_vel": torch.tensor([0.0, 0.0, 0.0]),
              "track_gravity": torch.tensor([0.0, 0.0, 0.0])}, valid)
    assert s.tolerance == pytest.approx({"track_lin_vel": 3.375, "track_gravity": 0.75})
    assert s.log()["Tolerance/track_lin_vel"] == pytest.approx(3.375)


def test_fixed_when_disabled_or_frozen() -> None:
    off = _tolerances(enabled=False)
    off.update({"track_lin_vel": torch.zeros(2), "track_gravity": torch.zeros(2)},
               torch.ones(2, dtype=torch.bool))
    assert off.tolerance == {"track_lin_vel": 5.0, "track_gravity": 1.0}
    on = _tolerances()
    on.freeze()
    on.update({"track_lin_vel": torch.zeros(2), "track_gravity": torch.zeros(2)},
              torch.ones(2, dtype=torch.bool))
    assert on.tolerance == {"track_lin_vel": 5.0, "track_gravity": 1.0}
    restored = _tolerances()
    restored.load_state_dict({"tolerance": {"track_lin_vel": 2.0, "track_gravity": 0.5},
                              "ema": {"track_lin_vel": 2.5, "track_gravity": 0.5}})
    assert restored.tolerance == {"track_lin_vel": 2.0, "track_gravity": 0.5}
    assert restored.ema == {"track_lin_vel": 2.5, "track_gravity": 0.5}
    with pytest.raises(ValueError, match="do not match"):
        restored.load_state_dict({"tolerance": {"track_lin_vel": 2.0},
                                  "ema": {"track_lin_vel": 2.0}})


def test_the_environment_rewards_with_the_current_tolerance(ckpt: LatentCheckpoint,
                                                        buffer: LatentBuffer) -> None:
    cfg = env_config(num_envs=4)
    cfg = dataclasses.replace(cfg, adaptive_tolerance=AdaptiveToleranceConfig(True, 0.3))
    env = TrackingEnv(cfg, ckpt, buffer, seed=0)
    before = dict(env.tolerances.tolerance)
    env.step(torch.zeros(4, 18))
    after = dict(env.tolerances.tolerance)
    assert all(after[k] < before[k] for k in before)  # errors are well below the tolerances
    k = [t.name for t in env.terms].index("track_lin_vel")
    # the next step's term uses the new tolerance: exp(-e / tolerance) * weight * dt
    target = env.target.clone()
    env.step(torch.zeros(4, 18))
    e = (env.state[:, :3] - target[:, :3]).square().sum(-1)
    expected = torch.exp(-e / after["track_lin_vel"]) * env.dt
    torch.testing.assert_close(env.last_terms[:, k], expected)
    assert math.isfinite(float(env.last_terms.sum()))
    env.close()


def test_a_diverged_robot_does_not_move_the_tolerances(ckpt: LatentCheckpoint,
                                                      buffer: LatentBuffer) -> None:
    cfg = env_config(num_envs=3)
    dr = dataclasses.replace(cfg.domain_rand, observation_noise=False, push_interval_s=0.0)
    cfg = dataclasses.replace(cfg, domain_rand=dr,
                              adaptive_tolerance=AdaptiveToleranceConfig(True, 1.0))
    env = TrackingEnv(cfg, ckpt, buffer, seed=0)
    qpos, qvel = env.sim.qpos.clone(), env.sim.qvel.clone()
    qvel[1, 6:] = 1e12  # robot 1 diverges in the next step
    env.sim.reset(torch.tensor([1]), qpos[1:2], qvel[1:2])
    target = env.target.clone()
    env.step(torch.zeros(3, 18))
    tracked = env.tracked
    assert tracked.valid.tolist() == [True, False, True]
    # ema 1: the tolerance becomes the mean squared error of the valid robots 0 and 2
    err = (tracked.state[:, :3] - target[:, :3]).square().sum(-1)
    assert env.tolerances.tolerance["track_lin_vel"] == pytest.approx(
        float(err[[0, 2]].mean()), rel=1e-5)
    env.close()
