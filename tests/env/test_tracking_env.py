"""The tracking environment: observations, resets, determinism, robustness, errors."""

from __future__ import annotations

import copy
import dataclasses
import math

import mujoco
import numpy as np
import pytest
import torch

from bmi.config import EnvConfig, from_dict
from bmi.env.tracking_env import RESET_CLEARANCE, TrackingEnv
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.sequence import advance_phase
from bmi.motion import layout
from bmi.robot.kinematics import lowest_foot_point
from tests.env.conftest import env_config, env_params, tiny_buffer, tiny_checkpoint


def _quiet(**overrides: object) -> EnvConfig:
    """No noise, no mass offsets, no pushes: observations follow from the state."""
    cfg = env_config(**overrides)
    dr = dataclasses.replace(cfg.domain_rand, observation_noise=False,
                             added_base_mass=(0.0, 0.0), push_interval_s=0.0)
    return dataclasses.replace(cfg, domain_rand=dr)


def test_observation_groups_and_shapes(ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    env = TrackingEnv(env_config(num_envs=5), ckpt, buffer, seed=0)
    obs = env.get_observations()
    assert obs.batch_size == torch.Size([5])
    assert obs["policy"].shape == (5, 103) and obs["critic"].shape == (5, 107)
    assert env.num_actions == 18 and env.max_episode_length == math.ceil(0.4 / 0.02)
    obs, rew, dones, extras = env.step(torch.zeros(5, 18))
    assert rew.shape == (5,) and dones.shape == (5,) and extras["time_outs"].shape == (5,)
    env.close()


def test_observation_entries_hand_computed(ckpt: LatentCheckpoint,
                                           buffer: LatentBuffer) -> None:
    env = TrackingEnv(_quiet(num_envs=3), ckpt, buffer, seed=1)
    action = torch.linspace(-1, 1, 18).expand(3, 18)
    obs = env.step(action)[0]["policy"]
    lay, o, refs = env.obs_layout, env.cfg.observation, env.references
    qpos, qvel = env.sim.qpos, env.sim.qvel
    quat = qpos[:, 3:7]
    # v: world-frame qvel[0:3] rotated into the base frame, by MuJoCo
    v_base = np.stack([_to_base(quat[i].numpy(), qvel[i, :3].numpy()) for i in range(3)])
    torch.testing.assert_close(obs[:, lay["lin_vel"]], torch.from_numpy(v_base).float() * 2.0)
    torch.testing.assert_close(obs[:, lay["ang_vel"]], qvel[:, 3:6].float() * 0.25)
    g = np.stack([_to_base(quat[i].numpy(), np.array([0, 0, -1.0])) for i in range(3)])
    torch.testing.assert_close(obs[:, lay["gravity"]], torch.from_numpy(g).float())
    torch.testing.assert_close(obs[:, lay["joint_pos"]],
                               (qpos[:, 7:] - env.default_joint_pos).float())
    torch.testing.assert_close(obs[:, lay["joint_vel"]], qvel[:, 6:].float() * o.joint_vel_scale)
    torch.testing.assert_close(obs[:, lay["last_action"]], action)
    torch.testing.assert_close(obs[:, lay["phase_sin"]], torch.sin(2 * math.pi * refs.phase))
    torch.testing.assert_close(obs[:, lay["phase_cos"]], torch.cos(2 * math.pi * refs.phase))
    theta = buffer.theta()[refs.row]
    z = (theta - buffer.theta().mean(0)) / buffer.theta().std(0)
    torch.testing.assert_close(obs[:, lay["frequency"]], z[:, :8])
    torch.testing.assert_close(obs[:, lay["amplitude"]], z[:, 8:16])
    torch.testing.assert_close(obs[:, lay["offset"]], z[:, 16:])
    env.close()


def _to_base(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    neg = np.zeros(4)
    mujoco.mju_negQuat(neg, quat)
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, v, neg)
    return out


def test_both_observation_groups_are_clipped(ckpt: LatentCheckpoint,
                                            buffer: LatentBuffer) -> None:
    cfg = _quiet(num_envs=4)
    cfg = dataclasses.replace(cfg, observation=dataclasses.replace(cfg.observation, clip=0.5))
    env = TrackingEnv(cfg, ckpt, buffer, seed=2)
    for group in ("policy", "critic"):
        obs = env.obs[group]
        assert obs.abs().max() == 0.5 and (obs.abs() == 0.5).sum() > 4, group
    env.close()


def test_noise_levels_follow_the_table(ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    env = TrackingEnv(env_config(num_envs=64), ckpt, buffer, seed=2)
    noise = env.obs["policy"] - env.obs["critic"][:, :103]
    lay = env.obs_layout
    for name, level in (("lin_vel", 0.2), ("ang_vel", 0.05), ("gravity", 0.05),
                        ("joint_pos", 0.01), ("joint_vel", 0.075)):
        part = noise[:, lay[name]]
        assert part.abs().max() <= level + 1e-6 and part.abs().max() > 0.8 * level, name
        # uniform in [-level, level]: both signs, mean near 0
        assert part.min() < -0.8 * level and abs(float(part.mean())) < 0.1 * level, name
    for name in ("last_action", "phase_sin", "phase_cos", "frequency", "amplitude", "offset"):
        assert noise[:, lay[name]].abs().max() == 0, name
    env.close()


def test_reset_starts_from_the_reference_state(ckpt: LatentCheckpoint,
                                               buffer: LatentBuffer) -> None:
    env = TrackingEnv(_quiet(num_envs=4), ckpt, buffer, seed=3)
    target = env.target  # the reference the robots were reset to
    state = env.state
    torch.testing.assert_close(state[:, layout.JOINT_POS], target[:, layout.JOINT_POS])
    g = target[:, layout.GRAVITY] / target[:, layout.GRAVITY].norm(dim=1, keepdim=True)
    torch.testing.assert_close(state[:, layout.GRAVITY], g)
    torch.testing.assert_close(state[:, layout.LIN_VEL], target[:, layout.LIN_VEL])
    torch.testing.assert_close(state[:, layout.ANG_VEL], target[:, layout.ANG_VEL])
    data = mujoco.MjData(env._model)
    for i in range(4):
        data.qpos[:] = env.sim.qpos[i].numpy()
        mujoco.mj_kinematics(env._model, data)
        assert lowest_foot_point(env._model, data) == pytest.approx(RESET_CLEARANCE, abs=1e-9)
    env.close()


def _rollout(seed: int, steps: int = 15) -> list[torch.Tensor]:
    ckpt = tiny_checkpoint()
    env = TrackingEnv(env_config(num_envs=6, episode_length_s=0.1), ckpt, tiny_buffer(ckpt),
                      seed=seed)
    g = torch.Generator().manual_seed(0)
    out = [env.get_observations()["policy"]]
    for _ in range(steps):
        obs, rew, dones, _ = env.step(torch.randn(6, 18, generator=g))
        out += [obs["policy"], obs["critic"], rew, dones.float()]
    env.close()
    return out


def test_same_seed_same_run_other_seed_other_run() -> None:
    a, b, c = _rollout(7), _rollout(7), _rollout(8)
    for x, y in zip(a, b, strict=True):
        torch.testing.assert_close(x, y, rtol=0, atol=0)
    assert not torch.equal(a[0], c[0])


def test_time_outs_after_episode_length(ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    env = TrackingEnv(_quiet(num_envs=4, episode_length_s=0.1), ckpt, buffer, seed=4)
    assert env.max_episode_length == 5
    for k in range(5):
        _, _, dones, extras = env.step(torch.zeros(4, 18))
        if k < 4:
            assert not extras["time_outs"].any()
    assert (extras["time_outs"] | dones).all() and dones.all()
    assert (env.episode_length_buf == 0).all()
    log = extras["log"]
    for name in ("track_lin_vel", "track_ang_vel", "track_gravity", "track_joint_pos_leg",
                 "track_joint_pos_arm", "action_rate", "joint_acc", "torque"):
        assert math.isfinite(log[f"Episode_Reward/{name}"])
    assert log["Episode_Termination/time_out"] + log["Episode_Termination/fall"] == 4
    env.close()


def test_nan_and_huge_actions_keep_everything_finite(ckpt: LatentCheckpoint,
                                                     buffer: LatentBuffer) -> None:
    env = TrackingEnv(env_config(num_envs=4), ckpt, buffer, seed=5)
    bad = torch.tensor([float("nan"), float("inf"), -float("inf"), 1e30]).repeat(4, 5)[:, :18]
    env.step(bad)
    # NaN -> 0, +-inf and huge values -> +-action_clip; PD target = default + scale * action
    clip, scale = env.cfg.action_clip, env.cfg.action_scale
    assert env.post_physics.action[0, :4].tolist() == [0.0, clip, -clip, clip]  # a restart
    np.testing.assert_allclose(env.post_physics.pd_target[0, :4].numpy(),
                               env.default_joint_pos[:4].numpy()
                               + scale * np.array([0.0, clip, -clip, clip]))
    for action in (bad, torch.full((4, 18), 1e9), torch.full((4, 18), float("nan"))):
        for _ in range(5):
            obs, rew, _, _ = env.step(action)
            assert torch.isfinite(obs["policy"]).all() and torch.isfinite(obs["critic"]).all()
            assert torch.isfinite(rew).all()
    env.close()


def test_diverged_robot_is_reset_alone_and_counted(ckpt: LatentCheckpoint,
                                                   buffer: LatentBuffer) -> None:
    env = TrackingEnv(_quiet(num_envs=3), ckpt, buffer, seed=6)
    for _ in range(2):
        env.step(torch.zeros(3, 18))
    qpos, qvel = env.sim.qpos.clone(), env.sim.qvel.clone()
    qvel[1, 6:] = 1e12
    env.sim.reset(torch.tensor([1]), qpos[1:2], qvel[1:2])
    length = env.episode_length_buf.clone()
    obs, rew, dones, extras = env.step(torch.zeros(3, 18))
    assert dones.tolist() == [False, True, False]
    assert extras["log"]["Sim/diverged"] == 1.0 and extras["log"]["Sim/diverged_total"] == 1.0
    assert extras["log"]["Episode_Termination/diverged"] == 1.0
    # counted once, as diverged: not also as a fall (its zeroed state is "too low")
    assert extras["log"]["Episode_Termination/fall"] == 0.0
    assert extras["log"]["Episode_Termination/tracking"] == 0.0
    assert rew[1] == 0.0 and torch.isfinite(obs["policy"]).all()
    assert env.episode_length_buf.tolist() == [int(length[0]) + 1, 0, int(length[2]) + 1]
    _, _, dones, extras = env.step(torch.zeros(3, 18))
    assert not dones[1] and extras["log"]["Sim/diverged"] == 0.0
    env.close()


def test_base_mass_is_randomised_within_range(ckpt: LatentCheckpoint,
                                              buffer: LatentBuffer) -> None:
    env = TrackingEnv(env_config(num_envs=32), ckpt, buffer, seed=9)
    base = env._model.body("base").mass[0]
    offsets = env.sim.body_mass("base") - base
    assert offsets.min() >= -1.0 and offsets.max() <= 1.0 and offsets.std() > 0.3
    np.testing.assert_allclose(offsets, env.added_base_mass.numpy())
    env.close()


def test_errors_name_the_problem(ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    other = tiny_checkpoint(seed=1)
    with pytest.raises(BmiError, match="latent buffer was encoded by another model"):
        TrackingEnv(env_config(num_envs=2), other, buffer, seed=0)
    with pytest.raises(BmiError, match="'env.num_envs' must be >= 1"):
        from_dict(EnvConfig, env_params(num_envs=0), "env")
    rewards = dict(env_params()["rewards"]) | {"feet_air_time": {"weight": 1.0, "params": {}}}
    with pytest.raises(BmiError, match="unknown reward term 'feet_air_time'"):
        TrackingEnv(from_dict(EnvConfig, env_params(rewards=rewards), "env"), ckpt, buffer, 0)
    with pytest.raises(BmiError, match="unknown params key 'env.reward_scale'"):
        from_dict(EnvConfig, env_params(reward_scale=1.0), "env")


def test_tracked_step_pairs_the_target_latent_with_the_state(ckpt: LatentCheckpoint,
                                                             buffer: LatentBuffer) -> None:
    env = TrackingEnv(_quiet(num_envs=3), ckpt, buffer, seed=10)
    phase, target = env.references.phase.clone(), env.target.clone()
    env.step(torch.zeros(3, 18))
    tracked = env.tracked
    assert tracked is not None and tracked.valid.all()
    torch.testing.assert_close(tracked.phase, phase)
    with torch.inference_mode():
        decoded = ckpt.denormalize(ckpt.model.decode_target(
            tracked.phase, tracked.frequency, tracked.amplitude, tracked.offset))
    torch.testing.assert_close(decoded, target)  # the step was rewarded against this target
    assert not torch.equal(env.references.phase, phase)  # and the phase moved on
    torch.testing.assert_close(tracked.state, env.state)
    env.close()


def test_critic_sees_the_decoded_target_when_asked(ckpt: LatentCheckpoint,
                                                  buffer: LatentBuffer) -> None:
    cfg = dataclasses.replace(_quiet(num_envs=3), critic_target=True)
    cfg = dataclasses.replace(cfg, domain_rand=dataclasses.replace(
        cfg.domain_rand, added_base_mass=(-1.0, 1.0)))
    env = TrackingEnv(cfg, ckpt, buffer, seed=11)
    for _ in range(10):  # the robots land
        obs, _, dones, _ = env.step(torch.zeros(3, 18))
    assert not dones.any()
    assert obs["policy"].shape == (3, 103) and obs["critic"].shape == (3, 107 + 27)
    torch.testing.assert_close(obs["critic"][:, 107:], env.target)
    # privileged: base height, the robot's added mass, left and right foot contacts
    torch.testing.assert_close(obs["critic"][:, 103], env.sim.qpos[:, 2].float())
    torch.testing.assert_close(obs["critic"][:, 104], env.added_base_mass.float())
    assert env.added_base_mass.abs().min() > 0
    touch = [env.sim.sensordata[:, env.sim.sensor(f"{f}_touch")][:, 0] > 0
             for f in ("left_foot", "right_foot")]
    torch.testing.assert_close(obs["critic"][:, 105:107], torch.stack(touch, 1).float())
    assert obs["critic"][:, 105:107].any()  # standing: a foot touches the floor
    env.close()


def _no_tracking(cfg: EnvConfig) -> EnvConfig:
    tracking = dataclasses.replace(cfg.termination.tracking, enabled=False)
    return dataclasses.replace(cfg, termination=dataclasses.replace(cfg.termination,
                                                                    tracking=tracking))


@pytest.mark.parametrize("only_positive", [True, False])
def test_step_reward_is_the_sum_of_the_terms_clipped_at_zero(
        ckpt: LatentCheckpoint, buffer: LatentBuffer, only_positive: bool) -> None:
    rewards = dict(env_params()["rewards"]) | {"action_rate": {"weight": -50.0, "params": {}}}
    cfg = from_dict(EnvConfig, env_params(rewards=rewards, num_envs=2,
                                          only_positive_rewards=only_positive), "env")
    cfg = _no_tracking(dataclasses.replace(cfg, domain_rand=_quiet().domain_rand))
    env = TrackingEnv(cfg, ckpt, buffer, seed=4)
    # robot 0 holds still; robot 1 jumps its action by 1.5 on every joint:
    # action rate -50 x 18 x 1.5^2 x 0.02 = -40.5, far below the tracking terms' <= 0.1
    action = torch.zeros(2, 18)
    action[1] = 1.5
    _, reward, _, _ = env.step(action)
    total = env.last_terms.sum(dim=1)
    rate = [t.name for t in env.terms].index("action_rate")
    assert env.last_terms[1, rate].item() == pytest.approx(-50.0 * 18 * 1.5 ** 2 * 0.02)
    assert total[0] > 0 > total[1]
    expected = total.clamp_min(0.0) if only_positive else total
    torch.testing.assert_close(reward, expected)
    env.close()


def test_episode_reward_logs_are_episode_sums_over_the_episode_length_s(
        ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    env = TrackingEnv(_no_tracking(_quiet(num_envs=3, episode_length_s=0.1)), ckpt, buffer,
                      seed=5)  # 5 policy steps, then every robot times out together
    sums = torch.zeros(3, len(env.terms))
    for step in range(5):
        _, _, dones, extras = env.step(torch.full((3, 18), 0.1 * step))
        sums += env.last_terms
    assert dones.all() and extras["time_outs"].all()
    for k, term in enumerate(env.terms):
        assert extras["log"][f"Episode_Reward/{term.name}"] == pytest.approx(
            float(sums[:, k].mean()) / 0.1, rel=1e-5)
    # the next episodes' sums start from zero
    sums = torch.zeros(3, len(env.terms))
    for step in range(5):
        _, _, dones, extras = env.step(torch.full((3, 18), -0.1 * step))
        sums += env.last_terms
    assert dones.all()
    for k, term in enumerate(env.terms):
        assert extras["log"][f"Episode_Reward/{term.name}"] == pytest.approx(
            float(sums[:, k].mean()) / 0.1, rel=1e-5)
    env.close()


def test_phase_advances_by_f_dt_and_wraps(ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    env = TrackingEnv(_no_tracking(_quiet(num_envs=4)), ckpt, buffer, seed=6)
    refs = env.references
    refs.phase[:] = torch.tensor([0.0, 0.49, -0.5, 0.3]).unsqueeze(1)
    refs.frequency[:] = torch.tensor([1.0, 2.0, 0.5, -1.0]).unsqueeze(1)
    _, _, dones, _ = env.step(torch.zeros(4, 18))
    assert not dones.any()
    # + f dt (dt 0.02), wrapped to [-0.5, 0.5): 0.02, 0.53 -> -0.47, -0.49, 0.28
    expected = torch.tensor([0.02, -0.47, -0.49, 0.28]).unsqueeze(1).expand_as(refs.phase)
    torch.testing.assert_close(refs.phase, expected.to(refs.phase.dtype), atol=1e-6, rtol=0)
    env.close()


def test_evaluation_episodes_carry_the_added_mass(ckpt: LatentCheckpoint,
                                                  buffer: LatentBuffer) -> None:
    from bmi.eval.rollout import run_episodes

    env = TrackingEnv(_no_tracking(_quiet(num_envs=2, episode_length_s=0.06)), ckpt, buffer,
                      seed=7)
    base = env._model.body("base").mass[0]
    episodes = run_episodes(env, lambda obs: torch.zeros(2, 18), [0, 5], ["a", "b"], 5.0)
    np.testing.assert_allclose(env.sim.body_mass("base"), base + 5.0)
    assert [e.row for e in episodes] == [0, 5] and [len(e.arrays.qpos) for e in episodes] == [3, 3]
    run_episodes(env, lambda obs: torch.zeros(2, 18), [0, 5], ["a", "b"], 0.0)
    np.testing.assert_allclose(env.sim.body_mass("base"), base)
    env.close()


def test_pushes_set_the_base_velocity_every_interval(ckpt: LatentCheckpoint,
                                                     buffer: LatentBuffer) -> None:
    cfg = _no_tracking(_quiet(num_envs=64))
    dr = dataclasses.replace(cfg.domain_rand, push_interval_s=0.04, max_push_vel=0.5)
    env = TrackingEnv(dataclasses.replace(cfg, domain_rand=dr), ckpt, buffer, seed=3)
    assert env.push_interval == 2  # policy steps
    # a push *sets* the horizontal base velocity (legged_gym), uniform in +-max_push_vel
    qpos, qvel = env.sim.qpos.clone(), env.sim.qvel.clone()
    qvel[:, :3] = torch.tensor([3.0, -3.0, 0.7], dtype=torch.float64)
    env.sim.reset(torch.arange(64), qpos, qvel)
    env._push()
    v = env.sim.qvel
    assert v[:, :2].abs().max() <= 0.5 and v[:, :2].std() > 0.2
    assert float(v[:, :2].mean()) == pytest.approx(0.0, abs=0.1)
    assert (v[:, 2] == 0.7).all()  # vertical untouched
    calls = []
    env._push = lambda: calls.append(env.common_step_counter)  # type: ignore[method-assign]
    for _ in range(6):
        env.step(torch.zeros(64, 18))
    assert calls == [2, 4, 6]
    env.close()


def test_a_fall_on_the_last_step_is_no_time_out(ckpt: LatentCheckpoint,
                                                buffer: LatentBuffer) -> None:
    """PPO bootstraps time-outs only: an episode that ends by a fall on its last step is
    terminated, not timed out."""
    cfg = _no_tracking(_quiet(num_envs=3, episode_length_s=0.02))  # one policy step
    low = dataclasses.replace(cfg.termination, min_base_height=5.0)  # every base too low
    env = TrackingEnv(dataclasses.replace(cfg, termination=low), ckpt, buffer, seed=2)
    _, _, dones, extras = env.step(torch.zeros(3, 18))
    assert dones.all() and not extras["time_outs"].any()
    assert extras["log"]["Episode_Termination/fall"] == 3.0
    assert extras["log"]["Episode_Termination/time_out"] == 0.0
    env.close()


def test_finished_episodes_feed_the_curriculum_and_the_sampler(
        ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    cfg = _no_tracking(_quiet(num_envs=3, episode_length_s=0.1))  # 5 steps, then time-outs
    env = TrackingEnv(cfg, ckpt, buffer, seed=8)
    a_len, a_fail = cfg.termination.tracking.curriculum.length_ema, cfg.sampling.failure_ema
    cells = env.cell.clone()
    for _ in range(4):
        env.step(torch.zeros(3, 18))
    refs = env.references
    continued = advance_phase(refs.phase, refs.frequency, env.dt)
    _, _, _, extras = env.step(torch.zeros(3, 18))
    assert extras["time_outs"].all()
    # every finished robot drew a new reference: its phase is not the old one's next
    assert ((refs.phase - continued).abs() > 1e-4).all(dim=1).all()
    # three full-length episodes (length fraction 1.0) into the EMA, from 0
    assert env.curriculum.mean_length == pytest.approx(1 - (1 - a_len) ** 3)
    # none failed: each episode's cell moves from 1 towards 0 by the EMA weight
    expected = torch.ones(env.sampler.num_cells)
    for c in cells.tolist():
        expected[c] += a_fail * (0.0 - expected[c])
    torch.testing.assert_close(env.sampler.failure_rate, expected)
    env.close()


def test_the_episode_log_only_reads(ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    """The log of finished episodes changes nothing: the curriculum, the sampler, the
    reward sums and the divergence count stay; the same call gives the same log."""
    env = TrackingEnv(_no_tracking(_quiet(num_envs=3)), ckpt, buffer, seed=8)
    env.step(torch.full((3, 18), 0.3))
    done = torch.arange(3)
    flags = torch.tensor([True, False, False]), torch.zeros(3, dtype=torch.bool)
    before = (env.curriculum.state_dict(), env.sampler.failure_rate.clone(),
              {k: v.clone() for k, v in env.episode_sums.items()}, env.diverged_total)
    first = env._episode_log(done, flags[0], flags[0], ~flags[0], flags[1])
    assert env._episode_log(done, flags[0], flags[0], ~flags[0], flags[1]) == first
    assert env.curriculum.state_dict() == before[0] and env.diverged_total == before[3]
    torch.testing.assert_close(env.sampler.failure_rate, before[1])
    for k, v in env.episode_sums.items():
        torch.testing.assert_close(v, before[2][k])
    assert first["Episode_Termination/fall"] == 1.0
    env.close()


def test_a_restarted_robot_starts_with_zero_actions(ckpt: LatentCheckpoint,
                                                    buffer: LatentBuffer) -> None:
    cfg = _no_tracking(_quiet(num_envs=2, episode_length_s=0.1))  # 5 steps, then time-outs
    env = TrackingEnv(cfg, ckpt, buffer, seed=1)
    for _ in range(5):
        obs, _, dones, _ = env.step(torch.full((2, 18), 0.3))
    assert dones.all()
    assert not env.action.any() and not env.last_action.any()
    assert not obs["policy"][:, env.obs_layout["last_action"]].any()
    # the new episode's first action rate is against zero: -w |a - 0|^2 dt
    env.step(torch.full((2, 18), 0.2))
    k = [t.name for t in env.terms].index("action_rate")
    w = cfg.rewards["action_rate"].weight
    torch.testing.assert_close(env.last_terms[:, k], torch.full((2,), w * 18 * 0.04 * env.dt))
    env.close()


def test_restart_starts_chosen_windows_and_refreshes_the_state(ckpt: LatentCheckpoint,
                                                               buffer: LatentBuffer) -> None:
    from bmi.motion.state import robot_state

    env = TrackingEnv(_no_tracking(_quiet(num_envs=3)), ckpt, buffer, seed=12)
    for _ in range(3):
        env.step(torch.full((3, 18), 0.2))
    rows = torch.tensor([7, 8, 9])
    env.restart(torch.tensor([0, 2]), rows[[0, 2]], buffer.params.phase[rows[[0, 2]]])
    assert env.references.row[[0, 2]].tolist() == [7, 9]
    torch.testing.assert_close(env.references.phase[[0, 2]], buffer.params.phase[[7, 9]])
    fresh = robot_state(env.sim.qpos, env.sim.qvel).float()
    torch.testing.assert_close(env.state, fresh)  # what the policy sees next is the restart
    scale = env.cfg.observation.lin_vel_scale
    torch.testing.assert_close(env.obs["policy"][:, env.obs_layout["lin_vel"]],
                               fresh[:, layout.LIN_VEL] * scale)
    assert env.episode_length_buf[[0, 2]].tolist() == [0, 0] and env.episode_length_buf[1] == 3
    env.close()


def test_a_latent_model_on_another_device_is_refused(ckpt: LatentCheckpoint,
                                                     buffer: LatentBuffer) -> None:
    elsewhere = copy.deepcopy(ckpt).to("meta")
    with pytest.raises(BmiError, match="the latent model is on meta, the environment on cpu"):
        TrackingEnv(_quiet(num_envs=2), elsewhere, buffer, seed=0)


def test_the_heading_terms_see_the_robots_yaw_and_the_references_turn(
        ckpt: LatentCheckpoint, buffer: LatentBuffer) -> None:
    from bmi.motion.rotations import heading, wrap_angle

    rewards = dict(env_params()["rewards"]) | {
        "track_heading": {"weight": 1.0, "params": {"tolerance": 0.16}}}
    cfg = _no_tracking(dataclasses.replace(
        from_dict(EnvConfig, env_params(rewards=rewards, num_envs=3), "env"),
        domain_rand=_quiet().domain_rand))
    env = TrackingEnv(cfg, ckpt, buffer, seed=5)
    # a restart starts the robot at the zero-yaw orientation of its target's tilt, and
    # its reference's heading at 0 too
    assert env.heading.abs().max() < 1e-6 and env.reference_bodies.heading.abs().max() == 0
    column = [t.name for t in env.terms].index("track_heading")
    for _ in range(5):
        env.step(torch.zeros(3, 18))
        yaw = heading(env.sim.qpos[:, 3:7].to(env.device)).float()
        torch.testing.assert_close(env.heading, torch.nan_to_num(yaw))
        error = wrap_angle(env.heading - env.reference_bodies.heading.float())
        torch.testing.assert_close(env.last_terms[:, column],
                                   torch.exp(-error.square() / 0.16) * env.dt)
    assert env.reference_bodies.heading.abs().min() > 0  # the references turn
    env.close()
