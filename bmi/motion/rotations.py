"""Quaternion helpers, w, x, y, z order (MuJoCo's). Shapes: ``q (N, 4)``, ``v (N, 3)``."""

from __future__ import annotations

import torch


def quat_rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """``R(q) v``: a base-frame vector in the world frame."""
    w, xyz = q[:, :1], q[:, 1:]
    t = 2.0 * torch.linalg.cross(xyz, v, dim=-1)
    return v + w * t + torch.linalg.cross(xyz, t, dim=-1)


def quat_rotate_inverse(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """``R(q)^T v``: a world-frame vector in the base frame."""
    w, xyz = q[:, :1], q[:, 1:]
    t = 2.0 * torch.linalg.cross(xyz, v, dim=-1)
    return v - w * t + torch.linalg.cross(xyz, t, dim=-1)


def projected_gravity(q: torch.Tensor) -> torch.Tensor:
    """The unit gravity vector (0, 0, -1) in the base frame."""
    down = torch.zeros_like(q[:, 1:])
    down[:, 2] = -1.0
    return quat_rotate_inverse(q, down)


def quat_from_gravity(g: torch.Tensor) -> torch.Tensor:
    """The zero-yaw orientation whose projected gravity is ``g`` (normalised first).

    With ``R = Ry(pitch) Rx(roll)``, the projected gravity is
    ``(sin p, -sin r cos p, -cos r cos p)``.
    """
    g = g / g.norm(dim=-1, keepdim=True).clamp_min(1e-9)
    pitch = torch.asin(g[:, 0].clamp(-1.0, 1.0))
    roll = torch.atan2(-g[:, 1], -g[:, 2])
    cr, sr = torch.cos(roll / 2), torch.sin(roll / 2)
    cp, sp = torch.cos(pitch / 2), torch.sin(pitch / 2)
    return torch.stack([cp * cr, cp * sr, sp * cr, -sp * sr], dim=-1)


def quat_multiply(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """The Hamilton product ``a b``: rotate by ``b``, then by ``a``."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack([aw * bw - ax * bx - ay * by - az * bz,
                        aw * bx + ax * bw + ay * bz - az * by,
                        aw * by - ax * bz + ay * bw + az * bx,
                        aw * bz + ax * by - ay * bx + az * bw], dim=-1)


def quat_from_rotation_vector(r: torch.Tensor) -> torch.Tensor:
    """The rotation by ``|r|`` rad about ``r``'s direction (the exponential map)."""
    angle = r.norm(dim=-1, keepdim=True)
    half = 0.5 * angle
    # sin(half) / angle, continued to 1/2 at angle 0
    scale = torch.where(angle > 1e-9, torch.sin(half) / angle.clamp_min(1e-9), 0.5)
    return torch.cat([torch.cos(half), scale * r], dim=-1)


def heading(q: torch.Tensor) -> torch.Tensor:
    """The yaw of ``q`` (the ZYX Euler angle about the world's vertical): the direction
    of the base's x axis projected on the floor, rad in (-pi, pi]. Shape ``(N,)``.
    ``quat_from_gravity``'s orientations have heading 0."""
    w, x, y, z = q.unbind(-1)
    return torch.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def wrap_angle(a: torch.Tensor) -> torch.Tensor:
    """``a`` wrapped to [-pi, pi)."""
    return torch.remainder(a + torch.pi, 2.0 * torch.pi) - torch.pi


def heading_increment(gravity: torch.Tensor, angular_velocity: torch.Tensor,
                      dt: float) -> torch.Tensor:
    """How far (rad) a base turns about the vertical in ``dt`` s, tilted as ``gravity``
    ``(N, 3)`` says (zero heading) and turning at the base-frame ``angular_velocity``
    ``(N, 3)``: the heading of ``quat_from_gravity(g) exp(w dt)``. Shape ``(N,)``."""
    q = quat_multiply(quat_from_gravity(gravity), quat_from_rotation_vector(angular_velocity * dt))
    return heading(q)
