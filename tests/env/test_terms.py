"""Reward terms against hand-computed values; observation layout against the paper's table."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import torch

from bmi.config import RewardTermConfig
from bmi.env import rewards
from bmi.env.observations import observation_layout
from bmi.errors import BmiError
from bmi.motion import layout
from bmi.motion.rotations import (
    projected_gravity,
    quat_from_gravity,
    quat_rotate,
    quat_rotate_inverse,
)
from bmi.robot.constants import ARM_JOINTS, JOINT_NAMES, LEG_JOINTS

PAPER_TABLE = [  # entry, start, stop (paper appendix, observation space table)
    ("lin_vel", 0, 3), ("ang_vel", 3, 6), ("gravity", 6, 9), ("joint_pos", 9, 27),
    ("joint_vel", 27, 45), ("last_action", 45, 63), ("phase_sin", 63, 71),
    ("phase_cos", 71, 79), ("frequency", 79, 87), ("amplitude", 87, 95), ("offset", 95, 103)]


def test_observation_layout_is_the_papers_table() -> None:
    lay = observation_layout(8)
    assert [(k, s.start, s.stop) for k, s in lay.items()] == PAPER_TABLE


def test_state_layout_and_joint_groups() -> None:
    assert layout.STATE_DIM == 27
    assert [JOINT_NAMES[i] for i in layout.LEG_INDEX] == list(LEG_JOINTS)
    assert [JOINT_NAMES[i] for i in layout.ARM_INDEX] == list(ARM_JOINTS)
    assert len(layout.LEG_INDEX) == 10 and len(layout.ARM_INDEX) == 8


def _step(**kw: torch.Tensor) -> rewards.StepData:
    base = {k: torch.zeros(2, 27) for k in ("state", "target")}
    base |= {k: torch.zeros(2, 18) for k in ("action", "last_action", "joint_vel",
                                            "last_joint_vel", "torque")}
    base |= {k: torch.zeros(2, 5) for k in ("body_heights", "target_body_heights")}
    base |= {k: torch.zeros(2) for k in ("heading", "target_heading")}
    base |= kw
    return rewards.StepData(**base, dt=0.02)


def test_tracking_terms_hand_computed() -> None:
    # a moving, tilted robot against a different target: each term reads its own slice of
    # both, so a term that read another slice (or the robot's zeros) would differ
    state = torch.zeros(2, 27)
    target = torch.zeros(2, 27)
    state[0, 0:3] = torch.tensor([0.5, -1.0, 0.2])
    target[0, 0:3] = torch.tensor([1.5, 1.0, 0.2])  # |dv|^2 = 1 + 4 = 5
    state[0, 3:6] = torch.tensor([0.3, 0.0, -1.0])
    target[0, 3:6] = torch.tensor([0.3, 0.0, 2.0])  # |dw|^2 = 9
    state[0, 6:9] = torch.tensor([0.0, 0.6, -0.8])
    target[0, 6:9] = torch.tensor([0.6, 0.0, -0.8])  # |dg|^2 = 0.36 + 0.36 = 0.72
    state[0, 9:27] = 0.1 * torch.arange(18.0)
    target[0, 9:27] = state[0, 9:27]
    target[0, 9] += 0.5  # left hip yaw (leg): 0.25
    target[0, 9 + 12] -= 2.0  # left shoulder abad (arm, joint 12): 4
    state[1], target[1] = state[0], state[0]  # robot 1 tracks its target exactly
    d = _step(state=state, target=target)
    assert rewards.track_lin_vel(d, tolerance=5.0)[0].item() == pytest.approx(math.exp(-1.0))
    assert rewards.track_ang_vel(d, tolerance=5.0)[0].item() == pytest.approx(math.exp(-1.8))
    assert rewards.track_gravity(d, tolerance=2.0)[0].item() == pytest.approx(math.exp(-0.36))
    assert rewards.track_joint_pos_leg(d, tolerance=1.0)[0].item() == pytest.approx(
        math.exp(-0.25))
    assert rewards.track_joint_pos_arm(d, tolerance=0.5)[0].item() == pytest.approx(
        math.exp(-8))
    for fn in (rewards.track_lin_vel, rewards.track_ang_vel, rewards.track_gravity,
               rewards.track_joint_pos_leg, rewards.track_joint_pos_arm):
        assert fn(d, tolerance=1.0)[1].item() == 1.0  # perfect tracking
    # a larger tolerance forgives more: the term rises towards 1
    assert rewards.track_lin_vel(d, tolerance=50.0)[0] > rewards.track_lin_vel(d, tolerance=5.0)[0]


def test_height_terms_hand_computed() -> None:
    # bodies: base, left foot, right foot, left hand, right hand
    heights = torch.tensor([[0.6, 0.3, 0.0, 1.0, 1.0], [0.6, 0.0, 0.0, 1.0, 1.0]])
    target = torch.tensor([[0.7, 0.0, 0.0, 1.0, 0.8], [0.6, 0.0, 0.0, 1.0, 1.0]])
    d = _step(body_heights=heights, target_body_heights=target)
    # body: (0.01 + 0.09 + 0 + 0 + 0.04) / 5 = 0.028; feet: (0.09 + 0) / 2 = 0.045
    assert rewards.track_body_height(d, tolerance=0.09).tolist() == pytest.approx(
        [math.exp(-0.028 / 0.09), 1.0])
    assert rewards.track_foot_height(d, tolerance=0.01).tolist() == pytest.approx(
        [math.exp(-4.5), 1.0])
    assert rewards.TERMS["track_foot_height"] is rewards.track_foot_height


def test_regularisation_terms_hand_computed() -> None:
    action, last = torch.zeros(2, 18), torch.zeros(2, 18)
    action[0, :2] = torch.tensor([1.0, -2.0])
    last[0, 0] = 3.0  # diffs -2, 2 -> 8
    vel, last_vel = torch.zeros(2, 18), torch.zeros(2, 18)
    vel[0, 5] = 0.1  # (0 - 0.1) / 0.02 = -5 -> 25
    torque = torch.zeros(2, 18)
    torque[0, [1, 2]] = torch.tensor([3.0, 4.0])  # 25
    d = _step(action=action, last_action=last, joint_vel=vel, last_joint_vel=last_vel,
              torque=torque)
    assert rewards.action_rate(d).tolist() == pytest.approx([8.0, 0.0])
    assert rewards.joint_acc(d).tolist() == pytest.approx([25.0, 0.0])
    assert rewards.torque(d).tolist() == pytest.approx([25.0, 0.0])


def test_configured_terms_apply_weights() -> None:
    terms = rewards.build_terms({"torque": RewardTermConfig(-1e-5, {}),
                                 "track_lin_vel": RewardTermConfig(2.0, {"tolerance": 5.0})})
    torque = torch.zeros(2, 18)
    torque[0, 0] = 10.0
    d = _step(torque=torque)
    assert [t.name for t in terms] == ["torque", "track_lin_vel"]
    assert terms[0](d).tolist() == pytest.approx([-1e-3, 0.0])
    assert terms[1](d).tolist() == pytest.approx([2.0, 2.0])


def test_unknown_term_or_parameter_is_an_error() -> None:
    with pytest.raises(BmiError, match="unknown reward term 'feet_air_time'.*track_lin_vel"):
        rewards.build_terms({"feet_air_time": RewardTermConfig(1.0, {})})
    with pytest.raises(BmiError, match=r"env.rewards.track_gravity.params.*\['tolerance'\]"):
        rewards.build_terms({"track_gravity": RewardTermConfig(1.0, {"temperature": 1.0})})
    with pytest.raises(BmiError, match="'env.rewards.track_gravity.params.tolerance' must be > 0"):
        rewards.build_terms({"track_gravity": RewardTermConfig(1.0, {"tolerance": 0.0})})
    with pytest.raises(BmiError, match="env.rewards.torque.params"):
        rewards.build_terms({"torque": RewardTermConfig(1.0, {"tolerance": 1.0})})


def test_rotations_match_mujoco() -> None:
    g = torch.Generator().manual_seed(0)
    q = torch.randn(6, 4, generator=g, dtype=torch.float64)
    q = q / q.norm(dim=1, keepdim=True)
    v = torch.randn(6, 3, generator=g, dtype=torch.float64)
    for i in range(6):
        out = np.zeros(3)
        mujoco.mju_rotVecQuat(out, v[i].numpy(), q[i].numpy())
        np.testing.assert_allclose(quat_rotate(q, v)[i].numpy(), out, atol=1e-12)
    torch.testing.assert_close(quat_rotate_inverse(q, quat_rotate(q, v)), v)
    identity = torch.tensor([[1.0, 0.0, 0.0, 0.0]], dtype=torch.float64)
    assert projected_gravity(identity).tolist() == [[0.0, 0.0, -1.0]]
    grav = projected_gravity(q)
    back = quat_from_gravity(grav)
    torch.testing.assert_close(projected_gravity(back), grav)
    # zero yaw: the base x axis has no world y component
    assert quat_rotate(back, torch.tensor([[1.0, 0, 0]]).double().expand(6, 3))[:, 1].abs(
    ).max() < 1e-12


def test_tracking_terms_read_their_own_slice_of_both_sides() -> None:
    """Non-trivial robot and target; each term's error from its own entries, by name."""
    g = torch.Generator().manual_seed(3)
    state = torch.randn(2, 27, generator=g)
    delta = torch.zeros(2, 27)
    delta[:, 0:3] = torch.tensor([0.1, 0.2, 0.3])  # base linear velocity: 0.14
    delta[:, 3:6] = torch.tensor([1.0, 0.0, 0.0])  # angular velocity: 1
    delta[:, 6:9] = torch.tensor([0.0, 0.5, 0.0])  # gravity: 0.25
    joint_delta = {name: 0.01 * (k + 1) for k, name in enumerate(JOINT_NAMES)}
    delta[:, 9:] = torch.tensor([joint_delta[n] for n in JOINT_NAMES])
    delta[1] *= 2.0  # the second robot is twice as far off: errors x 4
    heights = torch.rand(2, 5, generator=g)
    height_delta = torch.tensor([[0.1, 0.2, 0.0, 0.3, 0.0]]).repeat(2, 1)
    height_delta[1] *= 2.0
    heading = torch.tensor([3.0, -0.5])
    heading_delta = torch.tensor([0.4, 0.8])  # robot 0 wraps: 3.0 + 0.4 is -2.88 rad
    d = _step(state=state, target=state + delta, body_heights=heights,
              target_body_heights=heights + height_delta, heading=heading,
              target_heading=torch.remainder(heading + heading_delta + math.pi, 2 * math.pi)
              - math.pi)

    def joints(prefix: str, group: tuple[str, ...]) -> float:
        return sum(joint_delta[n] ** 2 for n in group if n.startswith(prefix))

    expected = {"track_lin_vel": 0.14, "track_ang_vel": 1.0, "track_gravity": 0.25,
                "track_joint_pos_leg": joints("", LEG_JOINTS),
                "track_joint_pos_arm": joints("", ARM_JOINTS),
                "track_joint_pos_leg_l": joints("left_", LEG_JOINTS),
                "track_joint_pos_leg_r": joints("right_", LEG_JOINTS),
                "track_joint_pos_arm_l": joints("left_", ARM_JOINTS),
                "track_joint_pos_arm_r": joints("right_", ARM_JOINTS),
                "track_body_height": (0.01 + 0.04 + 0.09) / 5,
                "track_foot_height": 0.04 / 2,
                "track_lin_vel_xy": 0.05, "track_lin_vel_z": 0.09,
                "track_ang_vel_xy": 1.0, "track_ang_vel_z": 0.0,
                "track_base_height": 0.01, "track_heading": 0.16}
    assert set(expected) == set(rewards.TRACKING_ERRORS)
    for name, err in expected.items():
        got = rewards.TRACKING_ERRORS[name](d)
        torch.testing.assert_close(got, torch.tensor([err, 4 * err]), rtol=1e-5, atol=1e-6)
        value = rewards.TERMS[name](d, tolerance=0.7)
        torch.testing.assert_close(value, torch.exp(-torch.tensor([err, 4 * err]) / 0.7),
                                   rtol=1e-5, atol=1e-6)
    # FLD's four joint terms split the paper's two
    leg = expected["track_joint_pos_leg_l"] + expected["track_joint_pos_leg_r"]
    assert leg == pytest.approx(expected["track_joint_pos_leg"])
