"""Observation groups of the tracking environment, as small functions.

``policy`` (103-d, the paper's table): ``v * 2``, ``w * 0.25``, ``g``, ``q - q_default``,
``qdot * 0.05`` (scales from params, legged_gym's), last action, ``sin 2 pi phase``,
``cos 2 pi phase``, (f, a, b) standardised with the buffer's statistics, then (with
``observation.reference_frames``, not the paper's) each observed frame of the decoded
reference in the robot's own units (``reference_units``); uniform noise of the table's
levels on the first five entries (``noise_vector``), clipped to ``+-observation.clip``.
``critic`` (privileged): the same without noise, plus base height, the base mass offset,
both feet's contact flags and, with ``env.critic_target``, the decoded target state (27-d,
the latent model's units).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict import TensorDict

from bmi.config import EnvConfig
from bmi.motion import layout


def observation_layout(latent_channels: int,
                       reference_frames: tuple[int, ...] = ()) -> dict[str, slice]:
    """Name -> columns of the policy observation (paper appendix, observation table), then
    one 27-d ``reference_<k>`` block per observed reference frame ``k`` (frames after the
    target frame; ``env.observation.reference_frames``)."""
    sizes = [("lin_vel", 3), ("ang_vel", 3), ("gravity", 3), ("joint_pos", layout.NUM_JOINTS),
             ("joint_vel", layout.NUM_JOINTS), ("last_action", layout.NUM_JOINTS),
             ("phase_sin", latent_channels), ("phase_cos", latent_channels),
             ("frequency", latent_channels), ("amplitude", latent_channels),
             ("offset", latent_channels),
             *((f"reference_{k}", layout.STATE_DIM) for k in reference_frames)]
    columns, start = {}, 0
    for name, size in sizes:
        columns[name] = slice(start, start + size)
        start += size
    return columns


def noise_vector(cfg: EnvConfig, obs_layout: dict[str, slice], num_obs: int) -> torch.Tensor:
    """Per-column noise level of the policy observation. Shape ``(num_obs,)``."""
    obs = cfg.observation
    noise = torch.zeros(num_obs)
    if cfg.domain_rand.observation_noise:
        for name, level in (("lin_vel", obs.lin_vel_noise), ("ang_vel", obs.ang_vel_noise),
                            ("gravity", obs.gravity_noise), ("joint_pos", obs.joint_pos_noise),
                            ("joint_vel", obs.joint_vel_noise)):
            noise[obs_layout[name]] = level
    return noise


@dataclass(frozen=True)
class ObservationData:
    """What the observations are made of. Shapes ``(N, ...)``."""

    state: torch.Tensor  # (N, 27) the robot's latent state
    joint_vel: torch.Tensor  # (N, 18)
    action: torch.Tensor  # (N, 18) the last action
    phase: torch.Tensor  # (N, c)
    theta: torch.Tensor  # (N, 3c) standardised (f, a, b)
    base_height: torch.Tensor  # (N,)
    added_mass: torch.Tensor  # (N,)
    foot_contacts: torch.Tensor  # (N, 2) bool
    target: torch.Tensor  # (N, 27) the decoded target
    reference: torch.Tensor | None = None  # (N, F, 27) observed reference frames


def reference_units(cfg: EnvConfig, frames: torch.Tensor,
                    default_joint_pos: torch.Tensor) -> torch.Tensor:
    """Latent states ``(N, F, 27)`` as the observation shows the robot's own state:
    ``v * lin_vel_scale``, ``w * ang_vel_scale``, ``g``, ``q - q_default``, each frame in
    turn. Shape ``(N, 27 F)``."""
    o = cfg.observation
    scaled = torch.cat([frames[..., layout.LIN_VEL] * o.lin_vel_scale,
                        frames[..., layout.ANG_VEL] * o.ang_vel_scale,
                        frames[..., layout.GRAVITY],
                        frames[..., layout.JOINT_POS] - default_joint_pos], dim=-1)
    return scaled.flatten(1)


def observations(cfg: EnvConfig, d: ObservationData, default_joint_pos: torch.Tensor,
                 noise: torch.Tensor, generator: torch.Generator) -> TensorDict:
    """The ``policy`` and ``critic`` groups (see the module docstring)."""
    o, s = cfg.observation, d.state
    clean = torch.cat([
        s[:, layout.LIN_VEL] * o.lin_vel_scale,
        s[:, layout.ANG_VEL] * o.ang_vel_scale,
        s[:, layout.GRAVITY],
        s[:, layout.JOINT_POS] - default_joint_pos,
        d.joint_vel * o.joint_vel_scale,
        d.action,
        torch.sin(2 * math.pi * d.phase),
        torch.cos(2 * math.pi * d.phase),
        d.theta,
        *(() if d.reference is None else (reference_units(cfg, d.reference,
                                                          default_joint_pos),)),
    ], dim=1)
    uniform = torch.rand(clean.shape, generator=generator, device=clean.device)
    policy = clean + (2 * uniform - 1) * noise
    extra = [d.base_height[:, None], d.added_mass[:, None], d.foot_contacts.float()]
    if cfg.critic_target:
        extra.append(d.target)
    critic = torch.cat([clean, *extra], dim=1)
    return TensorDict({"policy": policy.clamp(-o.clip, o.clip),
                       "critic": critic.clamp(-o.clip, o.clip)}, batch_size=[len(s)])
