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
