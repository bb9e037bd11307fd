"""The latent-conditioned tracking environment, an rsl-rl-lib 5.5.1 ``VecEnv``.

One policy step (``step``), in this order:

1. actions: non-finite entries become 0, then clip to ``+-action_clip``;
   PD targets = offset + ``action_scale`` * action, the offset the default pose (the
   paper's) or, with ``action_offset: reference``, the current target's joints;
2. pushes: every ``push_interval_s`` every robot's base gets a random horizontal
   velocity in ``+-max_push_vel`` (legged_gym's push);
3. physics: ``decimation`` steps of the simulator; robots that diverge are flagged;
4. the robot's 27-d latent state (base-frame velocities, projected gravity, joints),
   its body heights and its heading;
5. rewards against the current target, the decoded reference at the phase the policy
   observed (FLD's order); each term times its weight times ``dt``, summed, clipped at 0
   when ``only_positive_rewards``; diverged robots get 0; adaptive tolerances follow the
   step's tracking errors (``bmi.env.adaptive_tolerance``);
6. terminations (``bmi.env.terminations``): falls (torso contact, base below
   ``min_base_height``, tilt above ``max_tilt``), tracking (gravity-z, body-height and,
   where enabled, heading errors against the current target's pose,
   ``bmi.env.reference_bodies``), divergence;
   time-outs at ``episode_length_s`` (``time_limit``; see ``spread_time_outs``), reported
   as ``extras["time_outs"]``, so PPO bootstraps them;
7. finished episodes: the learning they feed (``_finish_episodes``: the height
   curriculum, the sampler's failure rates, the divergence count), then the episode log
   (``_episode_log``, read-only: reward sums, termination causes, curriculum, tolerances,
   sampler) in ``extras["log"]``;
8. phases advance by ``f dt``; finished environments draw new references
   (``bmi.env.sampling``);
9. one batched decode gives every environment its next target (and the observed
   reference frames after it, ``observation.reference_frames``); the reference bodies
   follow it;
10. finished environments restart from their new reference state (``bmi.env.reset``),
    their episode reward sums from zero;
11. observations (``bmi.env.observations``).

Evaluation builds the environment with ``end_on_tracking=False``: tracking failures are
then recorded (``tracking_failed``) but end no episode, so episodes end on falls only.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from bmi.config import EnvConfig
from bmi.env import terminations
from bmi.env.adaptive_tolerance import TrackingTolerances
from bmi.env.latent_references import LatentReferences
from bmi.env.observations import (
    ObservationData,
    noise_vector,
    observation_layout,
    observations,
)
from bmi.env.reference_bodies import ReferenceBodies
from bmi.env.reset import reference_state
from bmi.env.rewards import StepData, build_terms
from bmi.env.sampling import ReferenceSampler, failure_signal
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.motion import layout
from bmi.motion.rotations import heading
from bmi.motion.state import robot_state
from bmi.robot.constants import BASE_BODY
from bmi.robot.kinematics import (
    TRACKED_BODIES,
    actuator_order_ok,
    default_joint_pos,
    joint_qpos_index,
    load_model,
)
from bmi.sim.make import make_simulator
from bmi.sim.simulator import Simulator

RESET_CLEARANCE = 0.002
"""m between the lowest foot corner and the floor at reset."""


class PhysicsRecord(NamedTuple):
    """The robots right after a step's physics, before any restart. CPU tensors, ``(N, ...)``."""

    qpos: torch.Tensor  # (N, 25)
    qvel: torch.Tensor  # (N, 24)
    torque: torch.Tensor  # (N, 18), applied in the last physics step
    contacts: torch.Tensor  # (N, 3) bool: torso, left foot, right foot
    pd_target: torch.Tensor  # (N, 18)
    action: torch.Tensor  # (N, 18) the step's action, clipped (a restart zeroes env.action)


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
        device: where the environment computes (its state, rewards, references, the
            decoder: ``checkpoint`` must be on it) and returns observations, rewards and
            dones; the simulator may be elsewhere (its state is copied at its edge).
        simulator: a ready simulator (default: ``cfg.backend``'s, ``bmi.sim.make``).
        end_on_tracking: whether tracking failures end episodes (training) or are only
            recorded (evaluation).
        normalization: the buffer the policy was trained on, when ``buffer`` holds other
            motions (evaluating unseen ones): its statistics standardise the observed
            (f, a, b) (``LatentReferences``).
    """

    def __init__(self, cfg: EnvConfig, checkpoint: LatentCheckpoint, buffer: LatentBuffer,
                 seed: int, device: str = "cpu", simulator: Simulator | None = None,
                 end_on_tracking: bool = True, normalization: LatentBuffer | None = None
                 ) -> None:
        model = load_model()
        if not actuator_order_ok(model) or not np.array_equal(
                joint_qpos_index(model), np.arange(7, model.nq)):
            raise BmiError("the robot model's joints or actuators are not in JOINT_NAMES order")
        if checkpoint.model.state_dim != layout.STATE_DIM:
            raise BmiError(f"the latent model has state size {checkpoint.model.state_dim}, "
                           f"the environment needs {layout.STATE_DIM}")
        if checkpoint.device != torch.empty(0, device=device).device:  # "cuda" is cuda:0
            raise BmiError(f"the latent model is on {checkpoint.device}, the environment on "
                           f"{device}: pass checkpoint.to(device)")
        self.cfg = cfg
        self.device = device
        self.num_envs = cfg.num_envs
        self.num_actions = model.nu
        self.terms = build_terms(cfg.rewards)
        self.tolerances = TrackingTolerances(self.terms, cfg.adaptive_tolerance)
        self.sim = simulator or make_simulator(model, cfg)
        self._model = model
        self.dt = self.sim.physics_dt * self.sim.decimation
        self.max_episode_length = math.ceil(cfg.episode_length_s / self.dt)
        self.push_interval = (round(cfg.domain_rand.push_interval_s / self.dt)
                              if cfg.domain_rand.push_interval_s > 0 else 0)
        self.generator = torch.Generator(device=device).manual_seed(seed)
        self.references = LatentReferences(checkpoint, buffer, self.num_envs, self.dt, device,
                                           normalization)
        self.sampler = ReferenceSampler(cfg.sampling, buffer, device)
        self.reference_bodies = ReferenceBodies(model, self.num_envs, self.dt, RESET_CLEARANCE,
                                                device)
        self.curriculum = terminations.HeightCurriculum(cfg.termination.tracking)
        self.end_on_tracking = end_on_tracking

        n, j, dev = self.num_envs, self.num_actions, device
        self.default_joint_pos = torch.from_numpy(default_joint_pos()).to(dev)
        self._touch = {name: self.sim.sensor(f"{name}_touch")
                       for name in ("base", "left_foot", "right_foot")}
        self._torque = slice(self.sim.sensor(f"{model.actuator(0).name}_torque").start,
                             self.sim.sensor(f"{model.actuator(j - 1).name}_torque").stop)
        self._limb_z = [self.sim.sensor(f"{name}_pos").start + 2 for name in TRACKED_BODIES[1:]]
        self.reference_frames = tuple(cfg.observation.reference_frames)
        model_cfg = checkpoint.model
        if self.reference_frames and (model_cfg.target_frame + max(self.reference_frames)
                                      >= model_cfg.window):
            raise BmiError(f"env.observation.reference_frames {list(self.reference_frames)} "
                           f"lie past the latent model's window (target frame "
                           f"{model_cfg.target_frame} of {model_cfg.window})")
        self.observed_reference: torch.Tensor | None = None
        self.obs_layout = observation_layout(self.references.channels,
                                             self.reference_frames)
        self.num_obs = max(s.stop for s in self.obs_layout.values())
        self._noise = noise_vector(cfg, self.obs_layout, self.num_obs).to(dev)

        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        self.time_limit = torch.full((n,), self.max_episode_length, dtype=torch.long,
                                     device=dev)
        self.common_step_counter = 0
        self.action = torch.zeros(n, j, device=dev)
        self.last_action = torch.zeros(n, j, device=dev)
        self.joint_vel = torch.zeros(n, j, device=dev)
        self.state = torch.zeros(n, layout.STATE_DIM, device=dev)
        self.target = torch.zeros(n, layout.STATE_DIM, device=dev)
        self.cell = torch.zeros(n, dtype=torch.long, device=dev)
        self.episode_sums = {t.name: torch.zeros(n, device=dev) for t in self.terms}
        self.diverged_total = 0
        self.tracked: TrackedStep | None = None
        self.record_physics = True
        """Keep ``post_physics`` (host copies, for evaluation); training turns it off."""
        self.post_physics: PhysicsRecord | None = None
        self.last_terms = torch.zeros(self.num_envs, len(self.terms), device=dev)
        self.tracking_failed = torch.zeros(n, dtype=torch.bool, device=dev)

        low, high = cfg.domain_rand.added_base_mass
        self.set_added_base_mass(low + (high - low) * torch.rand(
            n, generator=self.generator, dtype=torch.float64, device=dev))

        everyone = torch.arange(n, device=dev)
        self._draw(everyone)
        self._decode()
        self.reference_bodies.restart(everyone, self.target)
        self._reset_robots(everyone)
        self._read_state()
        self.obs = self._observations()

    # ------------------------------------------------------------------ public API
    def get_observations(self) -> TensorDict:
        return self.obs.to(self.device)

    def set_added_base_mass(self, added: torch.Tensor) -> None:
        """Base mass = the model's + ``added (N,)`` kg, per robot."""
        base = float(self._model.body(BASE_BODY).mass[0])
        self.added_base_mass = added.to(self.device, torch.float64)
        self.sim.set_body_mass(torch.arange(self.num_envs, device=self.sim.device), BASE_BODY,
                               (base + self.added_base_mass).to(self.sim.device))

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor,
                                                    dict]:
        cfg = self.cfg
        # 1. actions -> PD targets
        clip = cfg.action_clip
        action = torch.nan_to_num(actions.detach().to(self.device, torch.float32), nan=0.0,
                                  posinf=clip, neginf=-clip).clamp(-clip, clip)
        self.last_action, self.action = self.action, action
        offset = (self.default_joint_pos if cfg.action_offset == "default"
                  else self.target[:, layout.JOINT_POS].double())
        targets = offset + cfg.action_scale * action.double()
        # 2. pushes
        self.common_step_counter += 1
        if self.push_interval and self.common_step_counter % self.push_interval == 0:
            self._push()
        # 3. physics
        diverged = self.sim.step(targets.to(self.sim.device)).to(self.device)
        # 4. robot state
        last_joint_vel = self.joint_vel
        self._read_state()
        self.episode_length_buf += 1
        # 5. rewards
        reward = self._rewards(StepData(self.state, self.target, self.action,
                                        self.last_action, self.joint_vel, last_joint_vel,
                                        self.torque, self.body_heights,
                                        self.reference_bodies.heights, self.heading,
                                        self.reference_bodies.heading.float(), self.dt),
                               diverged)
        # 6. terminations
        fell, self.tracking_failed = self._terminations()
        terminated = fell | diverged
        if self.end_on_tracking:
            terminated |= self.tracking_failed
        time_outs = (self.episode_length_buf >= self.time_limit) & ~terminated
        dones = terminated | time_outs
        done_ids = dones.nonzero().flatten()
        # 7. finished episodes: learning, then the log
        self._finish_episodes(done_ids, terminated, diverged)
        extras = {"time_outs": time_outs.to(self.device),
                  "log": self._episode_log(done_ids, fell, terminated, time_outs, diverged)}
        if self.record_physics:
            self.post_physics = PhysicsRecord(*(x.to("cpu", copy=True) for x in (
                self.sim.qpos, self.sim.qvel, self.torque, self.contacts, targets, action)))
        refs = self.references
        self.tracked = TrackedStep(refs.phase, refs.frequency.clone(), refs.amplitude.clone(),
                                   refs.offset.clone(), self.state.clone(), ~diverged)
        # 8. phases and new references
        self.references.advance()
        self._draw(done_ids)
        # 9. next targets
        self._decode()
        self.reference_bodies.advance(self.target)
        # 10. restarts
        if len(done_ids):
            self.reference_bodies.restart(done_ids)  # at the targets just advanced to
            self._reset_robots(done_ids)
            self._read_state(done_ids)
        # 11. observations
        self.obs = self._observations()
        return (self.obs.to(self.device), reward.to(self.device), dones.to(self.device),
                extras)

    def restart(self, env_ids: torch.Tensor, rows: torch.Tensor, phase: torch.Tensor) -> None:
        """Start new episodes in ``env_ids`` on buffer ``rows`` at ``phase (n, c)``.

        The robots restart from the reference state (as at any reset); observations are
        refreshed. Evaluation uses this to choose each episode's motion window.
        """
        env_ids, rows, phase = (x.to(self.device) for x in (env_ids, rows, phase))
        self.references.assign(env_ids, rows, phase)
        self.cell[env_ids] = self.sampler.cell(rows, self.references.phase[env_ids])
        self._decode()
        self.reference_bodies.restart(env_ids, self.target[env_ids])
        self._reset_robots(env_ids)
        self._read_state(env_ids)
        self.obs = self._observations()

    def spread_time_outs(self) -> None:
        """Give each running episode a random time limit in ``[1, max_episode_length]``.

        legged_gym's ``init_at_random_ep_len``, for a run that starts from a policy that
        already survives: otherwise every robot that survives times out on the same step,
        and that burst of full-length episodes jerks the height curriculum's mean length
        (and so its threshold, which never loosens) far above what the policy sustains.
        Episode lengths stay true (counted from each episode's start), so the cut-short
        first episodes can only delay the curriculum. Every later episode has the full
        limit.
        """
        self.time_limit = torch.randint(1, self.max_episode_length + 1, (self.num_envs,),
                                        generator=self.generator, device=self.device)

    def learning_state(self) -> dict[str, Any]:
        """What the environment learns during training (resumed with a checkpoint)."""
        return {"tolerances": self.tolerances.state_dict(),
                "curriculum": self.curriculum.state_dict(),
                "sampler": self.sampler.state_dict()}

    def load_learning_state(self, state: dict[str, Any], sampler: bool = True) -> None:
        """Load ``learning_state()``'s dict; ``sampler=False`` keeps this sampler's failure
        rates (its cells are another buffer's motions than the saved ones)."""
        self.tolerances.load_state_dict(state["tolerances"])
        self.curriculum.load_state_dict(state["curriculum"])
        if sampler:
            self.sampler.load_state_dict(state["sampler"])

    def close(self) -> None:
        self.sim.close()

    # ------------------------------------------------------------------ pieces
    @property
    def torque(self) -> torch.Tensor:
        """``(N, 18)`` joint torques applied in the last physics step, N m."""
        return self._torque_buf

    def _draw(self, env_ids: torch.Tensor) -> None:
        """New references for ``env_ids`` from the sampler."""
        if len(env_ids) == 0:
            return
        rows, phase = self.sampler.draw(len(env_ids), self.generator)
        self.references.assign(env_ids, rows, phase)
        self.cell[env_ids] = self.sampler.cell(rows, self.references.phase[env_ids])

    def _decode(self) -> None:
        """Every environment's target at its current phase, ``(N, 27)``, and the observed
        reference frames after it, ``(N, F, 27)``, from one decode."""
        if not self.reference_frames:
            self.target = self.references.decode().float()
            return
        frames = self.references.decode_frames(self.reference_frames).float()
        self.target, self.observed_reference = frames[:, 0].contiguous(), frames[:, 1:]

    def _read_state(self, env_ids: torch.Tensor | None = None) -> None:
        """Robot state from the simulator (all robots, or refresh only ``env_ids``)."""
        rows = slice(None) if env_ids is None else env_ids.to(self.sim.device)
        qpos = self.sim.qpos[rows].to(self.device)
        qvel = self.sim.qvel[rows].to(self.device)
        sensors = self.sim.sensordata[rows].to(self.device)
        state = torch.nan_to_num(robot_state(qpos, qvel).float(), nan=0.0, posinf=0.0,
                                 neginf=0.0)
        joint_vel = torch.nan_to_num(qvel[:, 6:].float(), nan=0.0, posinf=0.0, neginf=0.0)
        torque = torch.nan_to_num(sensors[:, self._torque].float())
        heights = torch.nan_to_num(torch.cat([qpos[:, 2:3], sensors[:, self._limb_z]],
                                             dim=1).float())
        contacts = sensors[:, [self._touch[k].start for k in ("base", "left_foot",
                                                               "right_foot")]] > 0
        yaw = torch.nan_to_num(heading(qpos[:, 3:7]).float())
        if env_ids is None:
            self.state, self.joint_vel, self._torque_buf = state, joint_vel, torque
            self.body_heights, self.contacts, self.heading = heights, contacts, yaw
        else:
            self.state[env_ids] = state
            self.joint_vel[env_ids] = joint_vel
            self._torque_buf[env_ids] = torque
            self.body_heights[env_ids] = heights
            self.contacts[env_ids] = contacts
            self.heading[env_ids] = yaw

    @property
    def base_height(self) -> torch.Tensor:
        """``(N,)`` m."""
        return self.body_heights[:, 0]

    def _rewards(self, step: StepData, diverged: torch.Tensor) -> torch.Tensor:
        """Every term times ``dt`` (0 for diverged robots), summed; episode sums kept."""
        reward = torch.zeros(self.num_envs, device=self.device)
        terms = torch.empty(self.num_envs, len(self.terms), device=self.device)
        tolerance, errors = self.tolerances.tolerance, {}
        for k, term in enumerate(self.terms):
            value, error = term.evaluate(step, tolerance.get(term.name))
            if error is not None:
                errors[term.name] = error
            value = torch.nan_to_num(value, nan=0.0, posinf=0.0, neginf=0.0) * self.dt
            value = torch.where(diverged, 0.0, value)
            self.episode_sums[term.name] += value
            terms[:, k] = value
            reward += value
        self.last_terms = terms
        self.tolerances.update(errors, ~diverged)
        if self.cfg.only_positive_rewards:
            reward = reward.clamp_min(0.0)
        return reward

    def _terminations(self) -> tuple[torch.Tensor, torch.Tensor]:
        """``(fell, tracking_failed)``, each ``(N,)`` bool, against the current target."""
        term = self.cfg.termination
        d = terminations.TerminationData(
            self.contacts[:, 0], self.state[:, layout.GRAVITY], self.target[:, layout.GRAVITY],
            self.body_heights, self.reference_bodies.heights, self.heading,
            self.reference_bodies.heading.float())
        fell = (terminations.base_too_low(d, term.min_base_height)
                | terminations.tilted(d, term.max_tilt))
        if term.base_contact:
            fell |= terminations.base_contact(d)
        tracking = torch.zeros_like(fell)
        if term.tracking.enabled:
            tracking = (terminations.gravity_z_error(d, term.tracking.gravity_z_error)
                        | terminations.body_height_error(
                            d, self.curriculum.compared(self.device)))
            if term.tracking.heading_error > 0:
                tracking |= terminations.heading_error(d, term.tracking.heading_error)
        return fell, tracking

    def _push(self) -> None:
        v = self.cfg.domain_rand.max_push_vel
        new = (2 * torch.rand(self.num_envs, 2, generator=self.generator,
                              dtype=torch.float64, device=self.device) - 1) * v
        dv = torch.zeros(self.num_envs, 3, dtype=torch.float64, device=self.device)
        dv[:, :2] = new - self.sim.qvel[:, :2].to(self.device)
        sim = self.sim
        sim.add_base_velocity(torch.arange(self.num_envs, device=sim.device), dv.to(sim.device))

    def _reset_robots(self, env_ids: torch.Tensor) -> None:
        """Reference-state initialisation of ``env_ids`` from ``self.target``."""
        qpos, qvel = reference_state(self._model, self.target[env_ids], RESET_CLEARANCE)
        dev = self.sim.device
        self.sim.reset(env_ids.to(dev), qpos.to(dev), qvel.to(dev))
        self.episode_length_buf[env_ids] = 0
        for sums in self.episode_sums.values():
            sums[env_ids] = 0.0
        self.time_limit[env_ids] = self.max_episode_length
        self.action[env_ids] = 0.0
        self.last_action[env_ids] = 0.0

    def _observations(self) -> TensorDict:
        refs = self.references
        return observations(self.cfg, ObservationData(
            self.state, self.joint_vel, self.action, refs.phase, refs.normalized_theta(),
            self.base_height, self.added_base_mass.float(), self.contacts[:, 1:], self.target,
            self.observed_reference),
            self.default_joint_pos.float(), self._noise, self.generator)

    def _finish_episodes(self, done_ids: torch.Tensor, terminated: torch.Tensor,
                         diverged: torch.Tensor) -> None:
        """What finished episodes teach: the height curriculum their lengths, the sampler
        their cells' failures; and the count of diverged robots."""
        self.diverged_total += int(diverged.sum())
        if len(done_ids) == 0:
            return
        lengths = self.episode_length_buf[done_ids].float() / self.max_episode_length
        self.curriculum.update(lengths)
        self.sampler.record(self.cell[done_ids], failure_signal(
            terminated[done_ids], self.episode_length_buf[done_ids] * self.dt,
            self.cfg.sampling.failure_horizon_s))

    def _episode_log(self, done_ids: torch.Tensor, fell: torch.Tensor,
                     terminated: torch.Tensor, time_outs: torch.Tensor,
                     diverged: torch.Tensor) -> dict[str, float]:
        """The step's log (read-only): divergence, and for finished episodes their mean
        reward sums per second, termination causes and the learning state."""
        log: dict[str, float] = {"Sim/diverged": float(diverged.sum()),
                                 "Sim/diverged_total": float(self.diverged_total)}
        if len(done_ids) == 0:
            return log
        for name, sums in self.episode_sums.items():
            log[f"Episode_Reward/{name}"] = float(sums[done_ids].mean()) / \
                self.cfg.episode_length_s
        log |= {f"Episode_Termination/{cause}": float(count) for cause, count in
                terminations.termination_counts(fell, terminated, time_outs, diverged).items()}
        return log | self.curriculum.log() | self.tolerances.log() | self.sampler.motion_log()
