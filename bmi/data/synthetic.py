"""Small synthetic motions in the dataset's raw format, for the ``smoke`` profile.

Each motion is a periodic gait-like pattern with its own frequency: the base bobs,
sways and moves forward; joints oscillate around FLD's default pose with left/right
phase offsets. Velocities are the analytic time derivatives. Files have exactly the
dataset's layout (quaternion x, y, z, w; Isaac Gym joint order), so they exercise the
same loading, checking and conversion code as the real data.
"""

from __future__ import annotations

import math
from pathlib import Path

import torch

from bmi.data.fetch import MOTIONS, motion_filename
from bmi.io import atomic_dir, save_tensors, sha256, write_json
from bmi.robot import MODEL_TO_DATASET

# FLD's default joint angles, in JOINT_NAMES order (legs: hip_pitch, knee, ankle).
_DEFAULT_LEG = (0.0, 0.0, -0.4, 0.9, -0.45)
DEFAULT_POSE: tuple[float, ...] = (*_DEFAULT_LEG, *_DEFAULT_LEG, *(0.0,) * 8)


def _quat_xyzw(roll: torch.Tensor, pitch: torch.Tensor, yaw: torch.Tensor) -> torch.Tensor:
    cr, sr = torch.cos(roll / 2), torch.sin(roll / 2)
    cp, sp = torch.cos(pitch / 2), torch.sin(pitch / 2)
    cy, sy = torch.cos(yaw / 2), torch.sin(yaw / 2)
    w = cr * cp * cy + sr * sp * sy
    x = sr * cp * cy - cr * sp * sy
    y = cr * sp * cy + sr * cp * sy
    z = cr * cp * sy - sr * sp * cy
    return torch.stack([x, y, z, w], dim=-1)


def _rotate_inverse(q_xyzw: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate world vectors into the base frame: R(q)^T v."""
    xyz, w = q_xyzw[..., :3], q_xyzw[..., 3:4]
    t = 2.0 * torch.cross(xyz, v, dim=-1)
    return v - w * t + torch.cross(xyz, t, dim=-1)


def synthetic_motion(index: int, trajectories: int, steps: int, dt: float,
                     generator: torch.Generator) -> torch.Tensor:
    """One motion. Shape: ``(trajectories, steps, 52)`` in the raw dataset format."""
    freq = 0.8 + 0.1 * index  # Hz, distinct per motion
    speed = 0.3 + 0.05 * index
    amp = 0.15 + 0.02 * (index % 5)
    t = torch.arange(steps, dtype=torch.float64) * dt
    out = []
    for _ in range(trajectories):
        jitter = 1.0 + 0.05 * (torch.rand((), generator=generator, dtype=torch.float64) - 0.5)
        phase0 = 2 * math.pi * torch.rand((), generator=generator, dtype=torch.float64)
        w = 2 * math.pi * freq * jitter
        arg = w * t + phase0
        roll, pitch, yaw = 0.05 * torch.sin(arg), 0.03 * torch.cos(arg), 0.04 * torch.sin(arg)
        droll, dpitch, dyaw = 0.05 * w * torch.cos(arg), -0.03 * w * torch.sin(arg), \
            0.04 * w * torch.cos(arg)
        quat = _quat_xyzw(roll, pitch, yaw)
        vel_w = torch.stack([speed * jitter + 0 * t, 0.05 * w * torch.cos(arg),
                             0.02 * 2 * w * torch.cos(2 * arg)], dim=-1)
        pos = torch.stack([speed * jitter * t, 0.05 * torch.sin(arg),
                           0.66 + 0.02 * torch.sin(2 * arg)], dim=-1)
        lin_b = _rotate_inverse(quat, vel_w)
        ang_b = torch.stack([droll, dpitch, dyaw], dim=-1)  # small-angle body rates
        grav_b = _rotate_inverse(quat, torch.tensor([0.0, 0.0, -1.0], dtype=torch.float64)
                                 .expand(steps, 3))
        q, qd = [], []
        for j, base in enumerate(DEFAULT_POSE):
            side = math.pi if j in (5, 6, 7, 8, 9, 14, 15, 16, 17) else 0.0  # right side
            a = amp * (1.5 if j % 5 in (2, 3) else 0.5)
            q.append(base + a * torch.sin(arg + side + 0.3 * j))
            qd.append(a * w * torch.cos(arg + side + 0.3 * j))
        q_model, qd_model = torch.stack(q, -1), torch.stack(qd, -1)
        perm = list(MODEL_TO_DATASET)
        frame = torch.cat([pos, quat, lin_b, ang_b, grav_b, q_model[:, perm], qd_model[:, perm]],
                          dim=-1)
        out.append(frame)
    return torch.stack(out).to(torch.float32)


def write_synthetic_dataset(out_dir: Path, trajectories: int, steps: int, seed: int,
                            dt: float = 0.02) -> dict[str, str]:
    """Write the 13 synthetic motion files (named like the real ones) and a manifest."""
    generator = torch.Generator().manual_seed(seed)
    sums = {}
    with atomic_dir(out_dir) as tmp:
        for i, motion in enumerate(MOTIONS):
            path = tmp / motion_filename(motion)
            save_tensors(path, synthetic_motion(i, trajectories, steps, dt, generator))
            sums[motion_filename(motion)] = sha256(path)
        write_json(tmp / "manifest.json", {"dataset": "synthetic", "files": sums})
    return sums
