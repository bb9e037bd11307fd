"""The stand-through gap: what the objective pays a robot that follows its reference, and
what it pays one that only stands, on the same decoded references.

Both robots are kinematic; nothing is simulated. Each motion's references are exactly
the ones evaluation tracks (``bmi.latent.buffer.pick_rows``, each from its window's own
encoded phase, ``steps`` policy steps; ``bmi.latent.sequence.decode_sequences``), and the
reference's body heights are rebuilt step by step as the environment rebuilds them
(``bmi.env.reference_bodies``). Then:

- the **follower** is the reference itself: its latent state is the target's at every
  step, its joint velocities the targets' finite differences, its action the one whose
  PD target is the reference's joints (``(q_ref - default) / action_scale``, or 0 with
  ``action_offset: reference``), its body heights the reference's;
- the **stander** holds the default pose upright (gravity straight down, no velocity,
  action 0) with its base at the reference's base height, so that only its limbs differ
  from the reference's;
- the **legs-down** robot is what a policy that stands through a kick does: it follows
  the reference's tilt and arms but keeps its legs in the default pose and its base
  still (no velocity), its lowest foot on the floor (the reference's own contact rule,
  ``bmi.env.reference_bodies``, with no vertical velocity: it never takes off); its
  action puts the PD targets at those joints.
- the **grounded follower** is what a policy that follows a jump without leaving the
  floor does: the follower's state, joints, velocities and tilt, with its lowest foot
  always on the floor (the reference's contact rule with no flight);
- the **no-spin follower** is what a policy that follows a spin without turning does:
  the follower's state with its heading held (the vertical part of its angular velocity
  taken out, its heading 0), its bodies at the reference's heights.

Every robot's heading is the reference's (follower, grounded follower) or held at its
start (the others), as the environment's heading terms see it.

Neither knows its torques (a kinematic robot has none); both get 0, which leaves out a
penalty of weight -1e-5 per N^2 m^2, about -0.005 per second for a robot holding its own
weight. The torso-contact fall is left out for the same reason; the base-height and tilt
falls are kept.

Every reward term is evaluated per step exactly as the environment's
(``bmi.env.rewards``: weight x kernel; the environment multiplies the sum by ``dt`` and
clips it at 0 with ``only_positive_rewards``), and every termination term
(``bmi.env.terminations``) per step, for each set of body-height thresholds asked for.
A robot's return is the sum of its clipped step rewards times ``dt`` up to and
including the step at which its first termination fires (the environment pays that
step too).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import mujoco
import torch

from bmi.config import BodyHeightConfig, EnvConfig
from bmi.env import terminations
from bmi.env.reference_bodies import ReferenceBodies
from bmi.env.rewards import RewardTerm, StepData, build_terms
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer, pick_rows
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.model import LatentParams
from bmi.latent.sequence import decode_sequences
from bmi.motion import layout
from bmi.motion.rotations import quat_from_gravity, quat_rotate, quat_rotate_inverse
from bmi.robot.kinematics import TRACKED_BODIES, default_joint_pos, pose_heights

ROBOTS = ("follow", "stand", "legs_down", "grounded", "no_spin")
CAUSES = ("gravity_z", "base_height", "feet_height", "hands_height", "heading", "fall")
"""Termination causes, in the order they are reported."""
RESET_CLEARANCE = 0.002
"""m between the reference's lowest foot corner and the floor at its start (the env's)."""


class RobotSteps(NamedTuple):
    """One kinematic robot's steps against its references. Shapes ``(E, T, ...)``."""

    state: torch.Tensor  # (E, T, 27)
    action: torch.Tensor  # (E, T, 18)
    joint_vel: torch.Tensor  # (E, T, 18)
    body_heights: torch.Tensor  # (E, T, 5) m
    heading: torch.Tensor  # (E, T) rad


class ReferenceTrack(NamedTuple):
    """The reference's rebuilt pose at every step. Shapes ``(E, T, ...)``."""

    heights: torch.Tensor  # (E, T, 5) body heights, m
    base: torch.Tensor  # (E, T) base height, m
    heading: torch.Tensor  # (E, T) rad


def reference_heights(model: mujoco.MjModel, targets: torch.Tensor, dt: float
                      ) -> ReferenceTrack:
    """The reference's body heights, base heights and heading at each step of ``targets
    (E, T, 27)``, rebuilt as the environment does (restart on the floor at step 0, then
    one ``advance`` per step)."""
    e, t, _ = targets.shape
    bodies = ReferenceBodies(model, e, dt, RESET_CLEARANCE)
    heights = torch.empty(e, t, len(TRACKED_BODIES))
    base = torch.empty(e, t)
    heading = torch.empty(e, t)
    bodies.restart(torch.arange(e), targets[:, 0])
    for k in range(t):
        if k:
            bodies.advance(targets[:, k])
        heights[:, k] = bodies.heights
        base[:, k] = bodies.base_height.float()
        heading[:, k] = bodies.heading.float()
    return ReferenceTrack(heights, base, heading)


def grounded_heights(model: mujoco.MjModel, targets: torch.Tensor) -> torch.Tensor:
    """Body heights ``(E, T, 5)`` (m) of ``targets (E, T, 27)``' poses with the lowest
    foot corner ``RESET_CLEARANCE`` above the floor at every step: never in flight."""
    e, t, _ = targets.shape
    bodies = ReferenceBodies(model, e * t, 1.0, RESET_CLEARANCE)
    floor, heights, _ = bodies.pose(targets.reshape(e * t, -1))
    return (heights + (floor + RESET_CLEARANCE)[:, None]).float().view(e, t, -1)


def without_vertical(gravity: torch.Tensor, vector: torch.Tensor) -> torch.Tensor:
    """A base-frame ``vector (n, 3)`` with its world-vertical part taken out, for a base
    tilted as ``gravity (n, 3)`` says."""
    quat = quat_from_gravity(gravity.double())
    world = quat_rotate(quat, vector.double())
    world[:, 2] = 0.0
    return quat_rotate_inverse(quat, world).to(vector.dtype)


def joint_velocity(q: torch.Tensor, dt: float) -> torch.Tensor:
    """Joint velocities ``(E, T, J)`` of joint positions ``q (E, T, J)`` by backward
    differences; step 0 takes step 1's."""
    joint_vel = torch.zeros_like(q)
    joint_vel[:, 1:] = (q[:, 1:] - q[:, :-1]) / dt
    joint_vel[:, 0] = joint_vel[:, 1] if q.shape[1] > 1 else 0.0
    return joint_vel


def follower(targets: torch.Tensor, track: ReferenceTrack, dt: float, action_scale: float,
             reference_offset: bool) -> RobotSteps:
    """The robot that is its reference: ``targets (E, T, 27)`` at the reference's pose."""
    q = targets[..., layout.JOINT_POS]
    joint_vel = joint_velocity(q, dt)
    default = torch.from_numpy(default_joint_pos()).float()
    action = torch.zeros_like(q) if reference_offset else (q - default) / action_scale
    return RobotSteps(targets.float(), action, joint_vel, track.heights, track.heading)


def grounded(model: mujoco.MjModel, targets: torch.Tensor, track: ReferenceTrack, dt: float,
             action_scale: float, reference_offset: bool) -> RobotSteps:
    """The follower of ``targets (E, T, 27)`` whose lowest foot never leaves the floor:
    the reference's joints, velocities, tilt and heading, its bodies where that pose
    stands on the floor (``grounded_heights``)."""
    robot = follower(targets, track, dt, action_scale, reference_offset)
    return robot._replace(body_heights=grounded_heights(model, targets))


def no_spin(targets: torch.Tensor, track: ReferenceTrack, dt: float, action_scale: float,
            reference_offset: bool) -> RobotSteps:
    """The follower of ``targets (E, T, 27)`` with its heading held: no angular velocity
    about the vertical, heading 0, bodies at the reference's heights."""
    state = targets.float().clone()
    e, t, _ = state.shape
    w = state[..., layout.ANG_VEL].reshape(e * t, 3)
    g = state[..., layout.GRAVITY].reshape(e * t, 3)
    state[..., layout.ANG_VEL] = without_vertical(g, w).view(e, t, 3)
    robot = follower(state, track, dt, action_scale, reference_offset)
    return robot._replace(heading=torch.zeros(e, t))


def stander(model: mujoco.MjModel, base_heights: torch.Tensor) -> RobotSteps:
    """The robot that holds the default pose upright, its base at ``base_heights (E, T)``."""
    e, t = base_heights.shape
    default = torch.from_numpy(default_joint_pos()).double()
    qpos = torch.zeros(1, model.nq, dtype=torch.float64)
    qpos[0, 3] = 1.0  # identity quaternion, w first
    qpos[0, 7:] = default
    _, bodies = pose_heights(model, qpos)  # (1, 5) with the base at height 0
    state = torch.zeros(e, t, layout.STATE_DIM)
    state[..., layout.GRAVITY] = torch.tensor([0.0, 0.0, -1.0])
    state[..., layout.JOINT_POS] = default.float()
    zeros = torch.zeros(e, t, len(default))
    return RobotSteps(state, zeros, zeros.clone(),
                      (bodies.float()[None] + base_heights[..., None]).expand(e, t, -1),
                      torch.zeros(e, t))


def legs_down(model: mujoco.MjModel, targets: torch.Tensor, dt: float, action_scale: float,
              reference_offset: bool) -> RobotSteps:
    """The robot that follows ``targets (E, T, 27)`` with its legs in the default pose and
    its base still, on the floor."""
    state = targets.float().clone()
    state[..., layout.LIN_VEL] = 0.0
    state[..., layout.ANG_VEL] = 0.0
    default = torch.from_numpy(default_joint_pos()).float()
    legs = [layout.JOINT_POS.start + i for i in layout.LEG_INDEX]
    state[..., legs] = default[list(layout.LEG_INDEX)]
    track = reference_heights(model, state, dt)
    q = state[..., layout.JOINT_POS]
    joint_vel = joint_velocity(q, dt)
    action = (q - targets[..., layout.JOINT_POS].float()) / action_scale if reference_offset \
        else (q - default) / action_scale
    return RobotSteps(state, action, joint_vel, track.heights, track.heading)


def step_rewards(terms: list[RewardTerm], robot: RobotSteps, targets: torch.Tensor,
                 track: ReferenceTrack, dt: float) -> torch.Tensor:
    """Every term's weight x kernel at every step, ``(E, T, K)`` (not yet times ``dt``)."""
    e, t, _ = targets.shape

    def flat(x: torch.Tensor) -> torch.Tensor:
        return x.reshape(e * t, *x.shape[2:]).float()

    def previous(x: torch.Tensor, first: torch.Tensor) -> torch.Tensor:
        return torch.cat([first[:, None], x[:, :-1]], dim=1)

    data = StepData(flat(robot.state), flat(targets), flat(robot.action),
                    flat(previous(robot.action, torch.zeros_like(robot.action[:, 0]))),
                    flat(robot.joint_vel), flat(previous(robot.joint_vel,
                                                         robot.joint_vel[:, 0])),
                    torch.zeros(e * t, robot.action.shape[-1]), flat(robot.body_heights),
                    flat(track.heights), flat(robot.heading), flat(track.heading), dt)
    values = [torch.nan_to_num(term(data), nan=0.0, posinf=0.0, neginf=0.0) for term in terms]
    return torch.stack(values, dim=-1).view(e, t, len(terms))


def causes(robot: RobotSteps, targets: torch.Tensor, track: ReferenceTrack,
           cfg: EnvConfig, thresholds: BodyHeightConfig) -> dict[str, torch.Tensor]:
    """Per cause of ``CAUSES``, ``(E, T)`` bool: whether it fires at each step (the
    environment's termination terms; the tracking ones only where enabled)."""
    e, t, _ = targets.shape
    d = terminations.TerminationData(
        torch.zeros(e * t, dtype=torch.bool), robot.state[..., layout.GRAVITY].reshape(e * t, 3),
        targets[..., layout.GRAVITY].reshape(e * t, 3).float(),
        robot.body_heights.reshape(e * t, -1), track.heights.reshape(e * t, -1),
        robot.heading.reshape(e * t), track.heading.reshape(e * t))
    term = cfg.termination
    out = {"fall": (terminations.base_too_low(d, term.min_base_height)
                    | terminations.tilted(d, term.max_tilt)).view(e, t)}
    tracking = term.tracking.enabled
    never = torch.zeros(e, t, dtype=torch.bool)
    out["gravity_z"] = (terminations.gravity_z_error(d, term.tracking.gravity_z_error).view(e, t)
                        if tracking else never)
    out["heading"] = (terminations.heading_error(d, term.tracking.heading_error).view(e, t)
                      if tracking and term.tracking.heading_error > 0 else never)
    limit = terminations.body_thresholds(thresholds)
    for name, cols in terminations.BODY_COLUMNS.items():
        sub = d._replace(body_heights=d.body_heights[:, list(cols)],
                         target_body_heights=d.target_body_heights[:, list(cols)])
        fired = terminations.body_height_error(sub, limit[list(cols)])
        out[f"{name}_height"] = (fired.view(e, t) if tracking
                                 else torch.zeros(e, t, dtype=torch.bool))
    return {k: out[k] for k in CAUSES}


def first_step(fired: torch.Tensor) -> torch.Tensor:
    """``(E,)`` index of the first True step of ``fired (E, T)``; T where none."""
    t = fired.shape[1]
    index = torch.where(fired, torch.arange(t), t)
    return index.amin(dim=1)


def episode_figures(rewards: torch.Tensor, fired: Mapping[str, torch.Tensor], dt: float,
                    clip_at_zero: bool) -> dict[str, Any]:
    """One robot's episodes under one threshold set: its return until its end, whether
    and when (s) each cause and the first of them ends it. ``rewards (E, T, K)``."""
    t = rewards.shape[1]
    step = rewards.sum(-1)
    if clip_at_zero:
        step = step.clamp_min(0.0)
    first = {name: first_step(f) for name, f in fired.items()}
    end = torch.stack(list(first.values())).amin(dim=0)  # (E,) T: never ended
    alive = torch.arange(t)[None] <= end[:, None]
    returns = (step * alive).sum(1) * dt

    def when(index: torch.Tensor) -> dict[str, Any]:
        hit = index < t
        return {"ended": float(hit.float().mean()),
                "median_s": float(index[hit].float().median() * dt) if hit.any() else None}

    ended_by = {name: float(((first[name] == end) & (end < t)).float().mean()) for name in first}
    return {"return": float(returns.mean()), "return_per_episode": returns.tolist(),
            "end": when(end), "causes": {name: when(first[name]) for name in first},
            "ended_by": ended_by}


def share(stand: Mapping[str, Any], follow: Mapping[str, Any]) -> dict[str, float | None]:
    """The stander's return over the follower's, on the same references: of the mean
    returns (``mean``) and the largest of any one episode (``max``); None where the
    follower earns nothing."""
    pairs = [(s / f if f > 0 else None) for s, f in zip(
        stand["return_per_episode"], follow["return_per_episode"], strict=True)]
    valid = [p for p in pairs if p is not None]
    return {"mean": stand["return"] / follow["return"] if follow["return"] > 0 else None,
            "max": max(valid) if valid else None}


def kinematic_robot(name: str, model: mujoco.MjModel, targets: torch.Tensor,
                    track: ReferenceTrack, dt: float, action_scale: float,
                    reference_offset: bool) -> RobotSteps:
    """The kinematic robot ``name`` of ``ROBOTS`` on ``targets (E, T, 27)``."""
    if name == "follow":
        return follower(targets, track, dt, action_scale, reference_offset)
    if name == "stand":
        return stander(model, track.base)
    if name == "legs_down":
        return legs_down(model, targets, dt, action_scale, reference_offset)
    if name == "grounded":
        return grounded(model, targets, track, dt, action_scale, reference_offset)
    return no_spin(targets, track, dt, action_scale, reference_offset)


def stand_through(model: mujoco.MjModel, checkpoint: LatentCheckpoint, buffer: LatentBuffer,
                  cfg: EnvConfig, thresholds: Mapping[str, BodyHeightConfig],
                  episodes_per_motion: int, steps: int, dt: float,
                  motions: list[str] | None = None,
                  robots: tuple[str, ...] = ROBOTS[1:]) -> dict[str, Any]:
    """Per motion of the buffer (or ``motions``): the follower's and each of ``robots``'
    per-step term means and, per named threshold set, its ``episode_figures``; and, per
    robot other than the follower and per threshold set, its return as a share of the
    follower's (``share``: what it collects before it is ended, over what the follower
    collects in its episode; the per-episode returns behind it are not kept)."""
    if not thresholds:
        raise BmiError("stand_through needs at least one set of height thresholds")
    unknown = [r for r in robots if r not in ROBOTS[1:]]
    if unknown:
        raise BmiError(f"no kinematic robot {', '.join(unknown)} (known: "
                       f"{', '.join(ROBOTS[1:])})")
    terms = build_terms(cfg.rewards)
    names = motions or list(buffer.motion_names)
    unknown = [m for m in names if m not in buffer.motion_names]
    if unknown:
        raise BmiError(f"the latent buffer holds no motion {', '.join(unknown)} (it has "
                       f"{', '.join(buffer.motion_names)})")
    offset = cfg.action_offset == "reference"
    out: dict[str, Any] = {}
    for motion in names:
        rows = torch.tensor(pick_rows(buffer, motion, episodes_per_motion))
        start = LatentParams(*(p[rows] for p in buffer.params))
        with torch.no_grad():
            targets = decode_sequences(checkpoint, start, steps, dt).float().cpu()
        track = reference_heights(model, targets, dt)
        kinematic = {name: kinematic_robot(name, model, targets, track, dt, cfg.action_scale,
                                           offset)
                     for name in ROBOTS if name == "follow" or name in robots}
        entry: dict[str, Any] = {"episodes": len(rows), "steps": steps, "robots": {}}
        for name, robot in kinematic.items():
            rewards = step_rewards(terms, robot, targets, track, dt)
            per_step = rewards.sum(-1)
            if cfg.only_positive_rewards:
                per_step = per_step.clamp_min(0.0)
            entry["robots"][name] = {
                "terms": {term.name: float(rewards[..., k].mean())
                          for k, term in enumerate(terms)},
                "total": float(per_step.mean()),
                "thresholds": {label: episode_figures(
                    rewards, causes(robot, targets, track, cfg, limit), dt,
                    cfg.only_positive_rewards) for label, limit in thresholds.items()}}
        follow = entry["robots"]["follow"]["thresholds"]
        entry["share"] = {robot: {label: share(entry["robots"][robot]["thresholds"][label],
                                               follow[label]) for label in thresholds}
                          for robot in kinematic if robot != "follow"}
        for robot in entry["robots"].values():  # summarised by the shares: not kept
            for figures in robot["thresholds"].values():
                del figures["return_per_episode"]
        out[motion] = entry
    return out
