"""The latent-conditioned tracking environment, an rsl-rl-lib 5.5.1 ``VecEnv``.

One policy step (``step``), in this order:

1. actions: non-finite entries become 0, then clip to ``+-action_clip``;
   PD targets = default pose + ``action_scale`` * action;
2. pushes: every ``push_interval_s`` every robot's base gets a random horizontal
   velocity in ``+-max_push_vel`` (legged_gym's push);
3. physics: ``decimation`` steps of the simulator; robots that diverge are flagged;
4. the robot's 27-d latent state (base-frame velocities, projected gravity, joints);
5. rewards against the current target, the decoded reference at the phase the policy
   observed (FLD's order); each term times its weight times ``dt``, summed, clipped at 0
   when ``only_positive_rewards``; diverged robots get 0;
6. terminations: torso contact, base below ``min_base_height``, tilt above
   ``max_tilt``, divergence; time-outs at ``episode_length_s`` (reported as
   ``extras["time_outs"]``, so PPO bootstraps them);
7. phases advance by ``f dt``; finished environments draw new latent parameters;
8. one batched decode gives every environment its next target;
9. finished environments restart from their new reference state (below);
10. observations.

Reset state (reference-state initialisation, as in DeepMimic and FLD's tracking):
joints at the decoded joint positions (clipped to their ranges) with zero velocity;
base orientation with zero yaw whose projected gravity is the decoded one; base linear
and angular velocity the decoded ones (the linear one rotated to the world frame, as
MuJoCo's free joint wants); base height such that the lowest foot corner is
``_RESET_CLEARANCE`` above the floor.

Observations (``policy``, 103-d, the paper's table): ``v * 2``, ``w * 0.25``, ``g``,
``q - q_default``, ``qdot * 0.05`` (scales from params, legged_gym's), last action,
``sin 2 pi phase``, ``cos 2 pi phase``, (f, a, b) standardised with the buffer's
statistics; uniform noise of the table's levels on the first five entries when
``observation_noise``; clipped to ``+-observation.clip``. ``critic``: the same without
noise, plus base height, the base mass offset and both feet's contact flags.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from bmi.config import EnvConfig
from bmi.env import layout
from bmi.env.references import LatentReferences
from bmi.env.rewards import StepData, build_terms
from bmi.env.rotations import quat_from_gravity, quat_rotate
from bmi.env.state import robot_state
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.robot.constants import BASE_BODY
from bmi.robot.kinematics import (
    actuator_order_ok,
    default_joint_pos,
    floor_height,
    joint_qpos_index,
    load_model,
)
from bmi.sim.mujoco_cpu import MujocoCpuSimulator
from bmi.sim.simulator import Simulator

_RESET_CLEARANCE = 0.002
"""m between the lowest foot corner and the floor at reset."""


class PhysicsRecord(NamedTuple):
    """The robots right after a step's physics, before any restart. NumPy, ``(N, ...)``."""

    qpos: np.ndarray  # (N, 25)
    qvel: np.ndarray  # (N, 24)
    torque: np.ndarray  # (N, 18), applied in the last physics step
    contacts: np.ndarray  # (N, 3) bool: torso, left foot, right foot
    pd_target: np.ndarray  # (N, 18)


class TrackedStep(NamedTuple):
    """What one step tracked: the latent sample behind its target and the state reached.

    ``phase``, ``frequency``, ``amplitude``, ``offset``: ``(N, c)``, the latent parameters
    the step's target was decoded from; ``state``: ``(N, 27)`` the robot's latent state
    after the step; ``valid``: ``(N,)`` False where the physics diverged. BMI's decoder
    update learns from these pairs.
    """

    phase: torch.Tensor
    frequency: torch.Tensor
    amplitude: torch.Tensor
    offset: torch.Tensor
    state: torch.Tensor
    valid: torch.Tensor


class TrackingEnv(VecEnv):
    """N robots tracking decoded latent references. See the module docstring.

    Args:
        cfg: the ``env`` params section.
        checkpoint: the latent model whose decoder makes the references.
        buffer: latent parameters encoded by that model (checked).
        seed: seeds every random draw of the environment.
        device: where observations, rewards and dones are returned.
        simulator: a ready simulator (default: the CPU backend from ``cfg``).
    """

    def __init__(self, cfg: EnvConfig, checkpoint: LatentCheckpoint, buffer: LatentBuffer,
                 seed: int, device: str = "cpu", simulator: Simulator | None = None) -> None:
        model = load_model()
        if not actuator_order_ok(model) or not np.array_equal(
                joint_qpos_index(model), np.arange(7, model.nq)):
            raise BmiError("the robot model's joints or actuators are not in JOINT_NAMES order")
        if checkpoint.model.state_dim != layout.STATE_DIM:
            raise BmiError(f"the latent model has state size {checkpoint.model.state_dim}, "
                           f"the environment needs {layout.STATE_DIM}")
        self.cfg = cfg
        self.device = device
        self.num_envs = cfg.num_envs
        self.num_actions = model.nu
        self.terms = build_terms(cfg.rewards)
        self.sim = simulator or MujocoCpuSimulator(model, cfg.num_envs, cfg.decimation,
                                                   cfg.nthread)
        self._model, self._scratch = model, mujoco.MjData(model)
        self.dt = self.sim.physics_dt * self.sim.decimation
        self.max_episode_length = math.ceil(cfg.episode_length_s / self.dt)
        self.push_interval = (round(cfg.domain_rand.push_interval_s / self.dt)
                              if cfg.domain_rand.push_interval_s > 0 else 0)
        self.generator = torch.Generator().manual_seed(seed)
        self.references = LatentReferences(checkpoint, buffer, self.num_envs, self.dt)

        n, j = self.num_envs, self.num_actions
        self.default_joint_pos = torch.from_numpy(default_joint_pos())
        self._joint_range = torch.from_numpy(model.jnt_range[1:].copy())
        self._touch = {name: self.sim.sensor(f"{name}_touch")
                       for name in ("base", "left_foot", "right_foot")}
        self._torque = slice(self.sim.sensor(f"{model.actuator(0).name}_torque").start,
                             self.sim.sensor(f"{model.actuator(j - 1).name}_torque").stop)
        self.obs_layout = layout.observation_layout(self.references.channels)
        self.num_obs = max(s.stop for s in self.obs_layout.values())
        self._noise = self._noise_vector()

        self.episode_length_buf = torch.zeros(n, dtype=torch.long)
        self.common_step_counter = 0
        self.action = torch.zeros(n, j)
        self.last_action = torch.zeros(n, j)
        self.joint_vel = torch.zeros(n, j)
        self.state = torch.zeros(n, layout.STATE_DIM)
        self.target = torch.zeros(n, layout.STATE_DIM)
        self.episode_sums = {t.name: torch.zeros(n) for t in self.terms}
        self.diverged_total = 0
        self.tracked: TrackedStep | None = None
        self.post_physics: PhysicsRecord | None = None
        self.last_terms = torch.zeros(self.num_envs, len(self.terms))

        low, high = cfg.domain_rand.added_base_mass
        self.set_added_base_mass(low + (high - low) * torch.rand(
            n, generator=self.generator, dtype=torch.float64))

        everyone = torch.arange(n)
        self.references.sample(everyone, self.generator)
        self.target = self.references.decode().float()
        self._reset_robots(everyone)
        self._read_state()
        self.obs = self._observations()

    # ------------------------------------------------------------------ public API
    def get_observations(self) -> TensorDict:
        return self.obs.to(self.device)

    def set_added_base_mass(self, added: torch.Tensor) -> None:
        """Base mass = the model's + ``added (N,)`` kg, per robot."""
        base = float(self._model.body(BASE_BODY).mass[0])
        self.added_base_mass = added.to(torch.float64)
        self.sim.set_body_mass(np.arange(self.num_envs), BASE_BODY,
                               (base + self.added_base_mass).numpy())

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor,
                                                    dict]:
        cfg = self.cfg
        # 1. actions -> PD targets
        clip = cfg.action_clip
        action = torch.nan_to_num(actions.detach().to("cpu", torch.float32), nan=0.0,
                                  posinf=clip, neginf=-clip).clamp(-clip, clip)
        self.last_action, self.action = self.action, action
        targets = self.default_joint_pos + cfg.action_scale * action.double()
        # 2. pushes
        self.common_step_counter += 1
        if self.push_interval and self.common_step_counter % self.push_interval == 0:
            self._push()
        # 3. physics
        diverged = torch.from_numpy(self.sim.step(targets.numpy()))
        # 4. robot state
        last_joint_vel = self.joint_vel
        self._read_state()
        self.episode_length_buf += 1
        # 5. rewards
        step = StepData(self.state, self.target, self.action, self.last_action,
                        self.joint_vel, last_joint_vel, self.torque, self.dt)
        reward = torch.zeros(self.num_envs)
        terms = torch.empty(self.num_envs, len(self.terms))
        for k, term in enumerate(self.terms):
            value = torch.nan_to_num(term(step), nan=0.0, posinf=0.0, neginf=0.0) * self.dt
            value = torch.where(diverged, 0.0, value)
            self.episode_sums[term.name] += value
            terms[:, k] = value
            reward += value
        self.last_terms = terms
        if cfg.only_positive_rewards:
            reward = reward.clamp_min(0.0)
        # 6. terminations
        terminated = self._terminated() | diverged
        time_outs = (self.episode_length_buf >= self.max_episode_length) & ~terminated
        dones = terminated | time_outs
        done_ids = dones.nonzero().flatten()
        extras = {"time_outs": time_outs.to(self.device),
                  "log": self._episode_log(done_ids, terminated, time_outs, diverged)}
        self.post_physics = PhysicsRecord(
            self.sim.qpos.copy(), self.sim.qvel.copy(), self.torque.numpy().copy(),
            self.contacts.numpy().copy(), targets.numpy().copy())
        refs = self.references
        self.tracked = TrackedStep(refs.phase, refs.frequency.clone(), refs.amplitude.clone(),
                                   refs.offset.clone(), self.state.clone(), ~diverged)
        # 7. phases and new latent parameters
        self.references.advance()
        self.references.sample(done_ids, self.generator)
        # 8. next targets
        self.target = self.references.decode().float()
        # 9. restarts
        if len(done_ids):
            self._reset_robots(done_ids)
            self._read_state(done_ids)
        # 10. observations
        self.obs = self._observations()
        return (self.obs.to(self.device), reward.to(self.device), dones.to(self.device),
                extras)

    def restart(self, env_ids: torch.Tensor, rows: torch.Tensor, phase: torch.Tensor) -> None:
        """Start new episodes in ``env_ids`` on buffer ``rows`` at ``phase (n, c)``.

        The robots restart from the reference state (as at any reset); observations are
        refreshed. Evaluation uses this to choose each episode's motion window.
        """
        self.references.assign(env_ids, rows, phase)
        self.target = self.references.decode().float()
        self._reset_robots(env_ids)
        self._read_state(env_ids)
        self.joint_vel[env_ids] = 0.0
        for sums in self.episode_sums.values():
            sums[env_ids] = 0.0
        self.obs = self._observations()

    def close(self) -> None:
        self.sim.close()

    # ------------------------------------------------------------------ pieces
    @property
    def torque(self) -> torch.Tensor:
        """``(N, 18)`` joint torques applied in the last physics step, N m."""
        return self._torque_buf

    def _read_state(self, env_ids: torch.Tensor | None = None) -> None:
        """Robot state from the simulator (all robots, or refresh only ``env_ids``)."""
        rows = slice(None) if env_ids is None else env_ids.numpy()
        qpos = torch.from_numpy(self.sim.qpos[rows])
        qvel = torch.from_numpy(self.sim.qvel[rows])
        sensors = torch.from_numpy(self.sim.sensordata[rows])
        state = torch.nan_to_num(robot_state(qpos, qvel).float(), nan=0.0, posinf=0.0,
                                 neginf=0.0)
        joint_vel = torch.nan_to_num(qvel[:, 6:].float(), nan=0.0, posinf=0.0, neginf=0.0)
        torque = torch.nan_to_num(sensors[:, self._torque].float())
        base_height = torch.nan_to_num(qpos[:, 2].float())
        contacts = sensors[:, [self._touch[k].start for k in ("base", "left_foot",
                                                               "right_foot")]] > 0
        if env_ids is None:
            self.state, self.joint_vel, self._torque_buf = state, joint_vel, torque
            self.base_height, self.contacts = base_height, contacts
        else:
            self.state[env_ids] = state
            self.joint_vel[env_ids] = joint_vel
            self._torque_buf[env_ids] = torque
            self.base_height[env_ids] = base_height
            self.contacts[env_ids] = contacts

    def _terminated(self) -> torch.Tensor:
        term = self.cfg.termination
        out = self.base_height < term.min_base_height
        out |= self.state[:, layout.GRAVITY][:, 2] > -math.cos(term.max_tilt)
        if term.base_contact:
            out |= self.contacts[:, 0]
        return out

    def _push(self) -> None:
        v = self.cfg.domain_rand.max_push_vel
        new = (2 * torch.rand(self.num_envs, 2, generator=self.generator,
                              dtype=torch.float64) - 1) * v
        dv = np.zeros((self.num_envs, 3))
        dv[:, :2] = new.numpy() - self.sim.qvel[:, :2]
        self.sim.add_base_velocity(np.arange(self.num_envs), dv)

    def _reset_robots(self, env_ids: torch.Tensor) -> None:
        """Reference-state initialisation of ``env_ids`` from ``self.target``."""
        target = self.target[env_ids].double()
        quat = quat_from_gravity(target[:, layout.GRAVITY])
        joints = torch.minimum(torch.maximum(target[:, layout.JOINT_POS],
                                             self._joint_range[:, 0]), self._joint_range[:, 1])
        qpos = torch.cat([torch.zeros(len(env_ids), 3), quat, joints], dim=1).numpy()
        for k in range(len(env_ids)):
            qpos[k, 2] = floor_height(self._model, self._scratch, qpos[k], _RESET_CLEARANCE)
        qvel = torch.cat([quat_rotate(quat, target[:, layout.LIN_VEL]), target[:, layout.ANG_VEL],
                          torch.zeros(len(env_ids), self.num_actions, dtype=torch.float64)], 1)
        self.sim.reset(env_ids.numpy(), qpos, qvel.numpy())
        self.episode_length_buf[env_ids] = 0
        self.action[env_ids] = 0.0
        self.last_action[env_ids] = 0.0

    def _noise_vector(self) -> torch.Tensor:
        obs, lay = self.cfg.observation, self.obs_layout
        noise = torch.zeros(self.num_obs)
        if self.cfg.domain_rand.observation_noise:
            for name, level in (("lin_vel", obs.lin_vel_noise), ("ang_vel", obs.ang_vel_noise),
                                ("gravity", obs.gravity_noise),
                                ("joint_pos", obs.joint_pos_noise),
                                ("joint_vel", obs.joint_vel_noise)):
                noise[lay[name]] = level
        return noise

    def _observations(self) -> TensorDict:
        o, s, refs = self.cfg.observation, self.state, self.references
        clean = torch.cat([
            s[:, layout.LIN_VEL] * o.lin_vel_scale,
            s[:, layout.ANG_VEL] * o.ang_vel_scale,
            s[:, layout.GRAVITY],
            s[:, layout.JOINT_POS] - self.default_joint_pos.float(),
            self.joint_vel * o.joint_vel_scale,
            self.action,
            torch.sin(2 * math.pi * refs.phase),
            torch.cos(2 * math.pi * refs.phase),
            refs.normalized_theta(),
        ], dim=1)
        noise = (2 * torch.rand(clean.shape, generator=self.generator) - 1) * self._noise
        policy = (clean + noise).clamp(-o.clip, o.clip)
        critic = torch.cat([clean, self.base_height[:, None],
                            self.added_base_mass[:, None].float(),
                            self.contacts[:, 1:].float()], dim=1).clamp(-o.clip, o.clip)
        return TensorDict({"policy": policy, "critic": critic}, batch_size=[self.num_envs])

    def _episode_log(self, done_ids: torch.Tensor, terminated: torch.Tensor,
                     time_outs: torch.Tensor, diverged: torch.Tensor) -> dict[str, float]:
        n_div = int(diverged.sum())
        self.diverged_total += n_div
        log: dict[str, float] = {"Sim/diverged": float(n_div),
                                 "Sim/diverged_total": float(self.diverged_total)}
        if len(done_ids) == 0:
            return log
        for name, sums in self.episode_sums.items():
            log[f"Episode_Reward/{name}"] = float(sums[done_ids].mean()) / \
                self.cfg.episode_length_s
            sums[done_ids] = 0.0
        log["Episode_Termination/fall"] = float((terminated & ~diverged).sum())
        log["Episode_Termination/time_out"] = float(time_outs.sum())
        log["Episode_Termination/diverged"] = float(n_div)
        return log
