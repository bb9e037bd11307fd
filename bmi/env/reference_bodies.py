"""Heights of the reference's base, feet and hands, for the tracking terminations.

A decoded target is a 27-d latent state with no base position. Its pose is rebuilt as
``bmi.motion.replay`` rebuilds a whole reference: tilt from the target's projected
gravity, the target's joints, and a base height in contact or in ballistic flight
(``contact_or_flight``), stepped once per policy step from the previous target's. At a
restart the reference starts on the floor, as the robot does. The body heights are
those of ``bmi.robot.kinematics.TRACKED_BODIES`` at that pose.

A 27-d state has no heading either. The reference's heading starts where the robot's
does (0: a restart gives both the zero-yaw orientation of the target's tilt) and turns
each step by what the target's base-frame angular velocity turns that tilted base about
the vertical in one step (``heading_increment``).
"""

from __future__ import annotations

import mujoco
import torch

from bmi.motion import layout
from bmi.motion.rotations import heading_increment, quat_from_gravity, quat_rotate, wrap_angle
from bmi.robot.kinematics import TRACKED_BODIES, contact_or_flight, pose_heights


class ReferenceBodies:
    """Reference base height and vertical velocity of N environments, body heights and
    heading.

    ``heights``: ``(N, len(TRACKED_BODIES))`` float32 m, for the targets last given to
    ``advance`` or ``restart``; ``heading``: ``(N,)`` float64 rad in [-pi, pi); all state on
    ``device``.
    """

    def __init__(self, model: mujoco.MjModel, num_envs: int, dt: float,
                 clearance: float, device: torch.device | str = "cpu") -> None:
        self._model = model
        self.dt, self.clearance = dt, clearance
        self.base_height = torch.zeros(num_envs, dtype=torch.float64, device=device)
        self.vertical_velocity = torch.zeros(num_envs, dtype=torch.float64, device=device)
        self.heights = torch.zeros(num_envs, len(TRACKED_BODIES), device=device)
        self.heading = torch.zeros(num_envs, dtype=torch.float64, device=device)
        self._last_pose: tuple[torch.Tensor, torch.Tensor, torch.Tensor] | None = None

    def pose(self, target: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Floor height ``(n,)``, body heights at base height 0 ``(n, B)``, world v_z ``(n,)``."""
        t = target.double()
        quat = quat_from_gravity(t[:, layout.GRAVITY])
        qpos = torch.zeros(len(t), self._model.nq, dtype=torch.float64, device=t.device)
        qpos[:, 3:7] = quat
        qpos[:, 7:] = t[:, layout.JOINT_POS]
        soles, bodies = pose_heights(self._model, qpos)
        v_z = quat_rotate(quat, t[:, layout.LIN_VEL])[:, 2]
        return -soles.amin(dim=1), bodies, v_z

    def restart(self, env_ids: torch.Tensor, target: torch.Tensor | None = None) -> None:
        """Put ``env_ids``' references on the floor at their targets ``(n, 27)``; without
        ``target``, at the targets of the last ``advance`` (their pose is reused)."""
        if len(env_ids) == 0:
            return
        if target is None:
            if self._last_pose is None:
                raise ValueError("restart without targets reuses the last advance's: none yet")
            floor, bodies, v_z = (x[env_ids] for x in self._last_pose)
        else:
            floor, bodies, v_z = self.pose(target)
        self.base_height[env_ids] = floor + self.clearance
        self.vertical_velocity[env_ids] = v_z
        self.heights[env_ids] = (bodies + self.base_height[env_ids, None]).float()
        self.heading[env_ids] = 0.0

    def advance(self, target: torch.Tensor) -> None:
        """One policy step of every reference to its new target ``(N, 27)``."""
        floor, bodies, v_z = self._last_pose = self.pose(target)
        self.base_height, self.vertical_velocity = contact_or_flight(
            self.base_height, self.vertical_velocity, floor, v_z, self.dt)
        self.heights = (bodies + self.base_height[:, None]).float()
        t = target.double()
        self.heading = wrap_angle(self.heading + heading_increment(
            t[:, layout.GRAVITY], t[:, layout.ANG_VEL], self.dt))
