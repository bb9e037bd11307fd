"""Termination terms and the height curriculum, by hand; the tracking cause in the env."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch

from bmi.config import BodyHeightConfig, HeightCurriculumConfig, TrackingTerminationConfig
from bmi.env import terminations
from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from tests.env.conftest import env_config


def _data(**overrides: torch.Tensor) -> terminations.TerminationData:
    """Two robots standing upright exactly on their references."""
    heights = torch.tensor([[0.66, 0.1, 0.1, 0.7, 0.7]] * 2)
    g = torch.tensor([[0.0, 0.0, -1.0]] * 2)
    fields = {"base_contact": torch.tensor([False, False]), "gravity": g,
              "target_gravity": g.clone(), "body_heights": heights,
              "target_body_heights": heights.clone(), "heading": torch.zeros(2),
              "target_heading": torch.zeros(2)} | overrides
    return terminations.TerminationData(**fields)


def test_each_fall_cause_alone() -> None:
    ok = _data()
    assert not (terminations.base_contact(ok) | terminations.base_too_low(ok, 0.3)
                | terminations.tilted(ok, 1.0)).any()
    contact = _data(base_contact=torch.tensor([False, True]))
    assert terminations.base_contact(contact).tolist() == [False, True]
    low = _data(body_heights=torch.tensor([[0.29, 0.1, 0.1, 0.7, 0.7],
                                           [0.31, 0.1, 0.1, 0.7, 0.7]]))
    assert terminations.base_too_low(low, 0.3).tolist() == [True, False]
    # tilted by 1.1 and by 0.9 rad about x: g = (0, -sin, -cos)
    g = torch.tensor([[0.0, -math.sin(1.1), -math.cos(1.1)],
                      [0.0, -math.sin(0.9), -math.cos(0.9)]])
    assert terminations.tilted(_data(gravity=g), 1.0).tolist() == [True, False]


def test_tracking_causes_by_hand() -> None:
    # the reference leans: g_z -0.1 (robot upright, -1): error 0.9 > 0.8; 0.7 within
    ref_g = torch.tensor([[0.0, -0.995, -0.1], [0.0, -0.714, -0.3]])
    d = _data(target_gravity=ref_g)
    assert terminations.gravity_z_error(d, 0.8).tolist() == [True, False]
    assert not terminations.body_height_error(d, 0.25).any()  # heights agree
    # robot 0's right foot 0.6 m from the reference's, robot 1's left hand 0.2 m
    target = torch.tensor([[0.66, 0.1, 0.7, 0.7, 0.7], [0.66, 0.1, 0.1, 0.5, 0.7]])
    d = _data(target_body_heights=target)
    assert terminations.body_height_error(d, 0.25).tolist() == [True, False]
    assert terminations.body_height_error(d, 0.15).tolist() == [True, True]
    assert terminations.body_height_error(d, 0.61).tolist() == [False, False]
    # the base counts too: robot 1 crouched 0.3 m below its reference
    low = _data(body_heights=torch.tensor([[0.66, 0.1, 0.1, 0.7, 0.7],
                                           [0.36, 0.1, 0.1, 0.7, 0.7]]))
    assert terminations.body_height_error(low, 0.25).tolist() == [False, True]


def _tracking(curriculum: bool = True, base: float = 0.25, feet: float = 0.25,
              hands: float = 0.25, start: float = 0.5, enabled: bool = True
              ) -> TrackingTerminationConfig:
    return TrackingTerminationConfig(
        enabled, 0.8, 0.0, BodyHeightConfig(base, feet, hands),
        HeightCurriculumConfig(curriculum, start, 0.3, 0.8, 0.5))


def test_curriculum_schedule_by_hand_and_it_never_loosens() -> None:
    cur = terminations.HeightCurriculum(_tracking(feet=0.15))
    # every body linear from 0.5 at 30 % to its own threshold at 80 %: base, feet x2, hands x2
    assert cur.target(0.0).tolist() == [0.5] * 5 and cur.target(0.3).tolist() == [0.5] * 5
    assert cur.target(0.55).tolist() == pytest.approx([0.375, 0.325, 0.325, 0.375, 0.375])
    assert cur.target(1.0).tolist() == pytest.approx([0.25, 0.15, 0.15, 0.25, 0.25])
    assert cur.threshold.tolist() == [0.5] * 5
    cur.update(torch.tensor([0.9, 0.9]))  # EMA 0.5: 0 -> 0.45 -> 0.675
    assert cur.mean_length == pytest.approx(0.675)
    x = (0.675 - 0.3) / 0.5
    assert cur.by_group() == pytest.approx({"base": 0.5 - 0.25 * x, "feet": 0.5 - 0.35 * x,
                                            "hands": 0.5 - 0.25 * x})
    tightened = cur.threshold.clone()
    cur.update(torch.tensor([0.0, 0.0, 0.0]))  # episodes shorten: mean 0.084
    assert cur.mean_length == pytest.approx(0.675 / 8)
    assert torch.equal(cur.threshold, tightened)  # never loosens
    again = terminations.HeightCurriculum(_tracking(feet=0.15))
    again.load_state_dict(cur.state_dict())
    assert again.state_dict() == cur.state_dict()
    again.freeze()  # evaluation: long episodes change nothing
    again.update(torch.tensor([1.0, 1.0, 1.0]))
    assert again.state_dict() == cur.state_dict()
    assert again.log()["Curriculum/height_error_feet"] == pytest.approx(0.5 - 0.35 * x)


def test_without_the_curriculum_each_body_has_its_threshold_from_the_start() -> None:
    cur = terminations.HeightCurriculum(_tracking(curriculum=False, base=0.3, feet=0.2,
                                                  hands=0.4))
    assert cur.threshold.tolist() == pytest.approx([0.3, 0.2, 0.2, 0.4, 0.4])
    cur.update(torch.tensor([1.0, 0.0]))
    assert cur.threshold.tolist() == pytest.approx([0.3, 0.2, 0.2, 0.4, 0.4])
    # a checkpoint from before per-body thresholds saved one number: every body's
    cur.load_state_dict({"mean_length": 0.2, "threshold": 0.33})
    assert cur.threshold.tolist() == pytest.approx([0.33] * 5)
    with pytest.raises(BmiError, match="saved height thresholds have shape \\(3,\\)"):
        cur.load_state_dict({"mean_length": 0.2, "threshold": [0.1, 0.2, 0.3]})


def test_per_body_thresholds_end_only_the_body_past_its_own() -> None:
    d = terminations.TerminationData(
        torch.zeros(2, dtype=torch.bool), torch.zeros(2, 3), torch.zeros(2, 3),
        torch.tensor([[0.7, 0.0, 0.0, 1.0, 1.0], [0.7, 0.0, 0.0, 1.0, 1.0]]),
        torch.tensor([[0.7, 0.3, 0.0, 1.0, 1.0], [0.7, 0.0, 0.0, 1.3, 1.0]]),
        torch.zeros(2), torch.zeros(2))
    limits = terminations.body_thresholds(BodyHeightConfig(0.25, 0.25, 0.4))
    # robot 0's foot is 0.3 m off (feet 0.25: ended); robot 1's hand 0.3 m (hands 0.4: not)
    assert terminations.body_height_error(d, limits).tolist() == [True, False]


def _env(ckpt: LatentCheckpoint, buffer: LatentBuffer, end_on_tracking: bool) -> TrackingEnv:
    cfg = env_config(num_envs=3, episode_length_s=2.0)
    dr = dataclasses.replace(cfg.domain_rand, observation_noise=False,
                             added_base_mass=(0.0, 0.0), push_interval_s=0.0)
    term = dataclasses.replace(cfg.termination, tracking=_tracking())
    return TrackingEnv(dataclasses.replace(cfg, domain_rand=dr, termination=term), ckpt,
                       buffer, seed=3, end_on_tracking=end_on_tracking)


def test_a_foot_far_from_the_reference_ends_the_episode_by_tracking(
        ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    env = _env(ckpt, buffer, end_on_tracking=True)
    env.step(torch.zeros(3, 18))  # the robots start on their references: no termination
    assert not env.tracking_failed.any()
    # move robot 0's reference right foot 0.6 m up, robot 1's left hand 0.2 m: only robot 0
    env.reference_bodies.heights[0, 2] += 0.6
    env.reference_bodies.heights[1, 3] += 0.2
    _, _, dones, extras = env.step(torch.zeros(3, 18))
    assert dones.tolist() == [True, False, False]
    assert not extras["time_outs"].any()
    assert extras["log"]["Episode_Termination/tracking"] == 1.0
    assert extras["log"]["Episode_Termination/fall"] == 0.0
    assert env.episode_length_buf[0] == 0 and env.episode_length_buf[1] == 2
    env.close()


def test_evaluation_records_tracking_failures_without_ending(
        ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    env = _env(ckpt, buffer, end_on_tracking=False)
    env.step(torch.zeros(3, 18))
    env.reference_bodies.heights[2, 0] -= 0.6  # the reference's base far below the robot's
    _, _, dones, _ = env.step(torch.zeros(3, 18))
    assert env.tracking_failed.tolist() == [False, False, True]
    assert not dones.any()
    env.close()


def test_reference_bodies_follow_the_target_pose(ckpt: LatentCheckpoint,
                                                 buffer: LatentBuffer) -> None:
    """At a restart the reference's heights are the robot's own (both start on the floor)."""
    env = _env(ckpt, buffer, end_on_tracking=True)
    # the robot's limb heights come from sensors computed at the state of a reset
    torch.testing.assert_close(env.reference_bodies.heights, env.body_heights, atol=2e-3,
                               rtol=0)
    env.close()


def test_a_restart_at_the_advanced_targets_reuses_their_pose() -> None:
    from bmi.env.reference_bodies import ReferenceBodies
    from bmi.robot.kinematics import load_model

    model = load_model()
    g = torch.Generator().manual_seed(3)
    target = 0.2 * torch.randn(5, 27, generator=g)
    target[:, 6:9] = torch.tensor([0.1, -0.2, -1.0])
    a, b = (ReferenceBodies(model, 5, 0.02, 0.002) for _ in range(2))
    with pytest.raises(ValueError, match="none yet"):
        a.restart(torch.tensor([1]))
    for bodies in (a, b):
        bodies.advance(target)
    ids = torch.tensor([1, 3])
    a.restart(ids)
    b.restart(ids, target[ids])
    for x, y in ((a.heights, b.heights), (a.base_height, b.base_height),
                 (a.vertical_velocity, b.vertical_velocity)):
        torch.testing.assert_close(x, y, rtol=0, atol=0)


def test_spread_time_outs_cuts_only_the_first_episodes_and_keeps_lengths_true(
        ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    cfg = env_config(num_envs=3, episode_length_s=0.1)  # 5 policy steps of 0.02 s
    dr = dataclasses.replace(cfg.domain_rand, observation_noise=False,
                             added_base_mass=(0.0, 0.0), push_interval_s=0.0)
    term = dataclasses.replace(cfg.termination, tracking=_tracking(enabled=False))
    env = TrackingEnv(dataclasses.replace(cfg, domain_rand=dr, termination=term), ckpt,
                      buffer, seed=3)
    assert env.max_episode_length == 5 and env.time_limit.tolist() == [5, 5, 5]
    draws = []
    for _ in range(40):  # 120 draws: every limit 1 .. 5 comes up, nothing else
        env.spread_time_outs()
        draws += env.time_limit.tolist()
    assert set(draws) == {1, 2, 3, 4, 5}
    env.time_limit = torch.tensor([2, 4, 5])  # known limits for the bookkeeping below
    ended_at: dict[int, int] = {}
    for step in range(1, 6):
        before = env.curriculum.mean_length
        _, _, dones, extras = env.step(torch.zeros(3, 18))
        assert torch.equal(dones, extras["time_outs"])  # nothing else ends these episodes
        for i in dones.nonzero().flatten().tolist():
            ended_at.setdefault(i, step)
            # the curriculum sees the true length: step / 5, weight 0.5 (length_ema)
            assert env.curriculum.mean_length == pytest.approx(before + 0.5 * (step / 5 - before))
            assert env.time_limit[i] == 5 and env.episode_length_buf[i] == 0
    assert ended_at == {0: 2, 1: 4, 2: 5}
    env.close()


def test_each_ended_episode_is_counted_under_one_cause() -> None:
    #          fell   fell+div  tracking  time-out  div    running
    fell = torch.tensor([True, True, False, False, False, False])
    diverged = torch.tensor([False, True, False, False, True, False])
    tracking = torch.tensor([False, False, True, False, False, False])
    terminated = fell | diverged | tracking
    time_outs = torch.tensor([False, False, False, True, False, False])
    assert terminations.termination_counts(fell, terminated, time_outs, diverged) == {
        "diverged": 2, "fall": 1, "tracking": 1, "time_out": 1}


def test_the_heading_termination_fires_past_its_threshold_across_the_wrap() -> None:
    d = _data(heading=torch.tensor([3.0, 0.2]), target_heading=torch.tensor([-3.0, -0.4]))
    # robot 0 is 0.28 rad from its reference across +-pi; robot 1 is 0.6 rad off
    assert terminations.heading_error(d, 0.5).tolist() == [False, True]
    assert terminations.heading_error(d, 0.25).tolist() == [True, True]


def test_the_reference_heading_turns_with_its_angular_velocity_from_the_robots_start() -> None:
    from bmi.env.reference_bodies import ReferenceBodies
    from bmi.robot.kinematics import load_model

    bodies = ReferenceBodies(load_model(), 2, 0.02, 0.002)
    target = torch.zeros(2, 27)
    target[:, 6:9] = torch.tensor([0.0, 0.0, -1.0])  # upright: base z is the vertical
    target[0, 3:6] = torch.tensor([0.0, 0.0, 10.0])  # spinning at 10 rad/s about it
    target[1, 3:6] = torch.tensor([2.0, 0.0, 0.0])  # rolling: no heading change
    bodies.restart(torch.arange(2), target)
    assert bodies.heading.tolist() == [0.0, 0.0]
    for _ in range(10):
        bodies.advance(target)
    # 10 steps of 0.2 rad = 2 rad; then 6 more pass pi and wrap to 3.2 - 2 pi
    assert bodies.heading.tolist() == pytest.approx([2.0, 0.0], abs=1e-9)
    for _ in range(6):
        bodies.advance(target)
    assert bodies.heading[0].item() == pytest.approx(3.2 - 2 * math.pi, abs=1e-9)
    bodies.restart(torch.tensor([0]), target[:1])
    assert bodies.heading[0].item() == 0.0
