"""Checks of a retargeted motion: physical plausibility, and distances to FLD's version.

Plausibility (every kept frame): the lowest sole's 10th percentile within ``FLOOR_P10`` of
the floor and never below ``-FLOOR_MIN``; joints inside the model's ranges and below the
URDF's speeds; standing feet moving less than ``MAX_SLIDE`` per frame on the ground
plane; the rows' base-frame velocities equal to the central differences of the rows'
own poses (the convention check the dataset passes, recomputed from the file's columns).

Validation against FLD's hand-made motion from the same clip, both measured by the same
functions: per-joint mean and range, base height, forward speed, sole-height statistics,
floor-contact share, and the evaluation's own kick and jump metrics (``bmi.motion.metrics``).
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch

from bmi.data.convert import raw_to_full
from bmi.motion.metrics import foot_heights, kicking_foot, motion_metrics
from bmi.motion.rotations import quat_rotate_inverse
from bmi.retarget.motion_data import central_velocities
from bmi.retarget.retarget import Retargeted
from bmi.robot import JOINT_NAMES
from bmi.robot.constants import VELOCITY_LIMIT
from bmi.robot.kinematics import joint_qpos_index

FLOOR_P10 = 0.01
FLOOR_MIN = 0.01
MAX_SLIDE = 0.01
CONTACT_HEIGHT = 0.01
"""m: a sole this close to the floor counts as touching it (the contact share)."""
JOINT_MEAN_TOL = 0.15
METRIC_TOL = 0.25
METRICS_OF: dict[str, tuple[str, ...]] = {"kick": ("kick_time_pct", "kick_height"),
                                          "jump": ("jump_time_pct",)}
"""The evaluation metrics each of FLD's motions is judged by (Table 1's)."""


def _sole_centres(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    data = mujoco.MjData(model)
    out = np.empty((len(qpos), 2, 3))
    ids = [model.geom(g).id for g in ("left_foot", "right_foot")]
    for t, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        out[t] = data.geom_xpos[ids]
    return out


def plausibility(model: mujoco.MjModel, r: Retargeted, dt: float) -> dict[str, float | bool]:
    """Every plausibility figure of one retargeted clip, and ``ok``."""
    q = r.qpos[1:-1]  # the frames the rows hold
    stance = r.stance[1:-1]
    low = foot_heights(model, q).min(axis=1)
    joints = q[:, joint_qpos_index(model)]
    ranges = model.jnt_range[[model.joint(n).id for n in JOINT_NAMES]]
    excess = np.maximum(ranges[:, 0] - joints, joints - ranges[:, 1]).max()
    speeds = np.abs(central_velocities(model, r.qpos, dt)[:, 6:])
    limits = np.array([VELOCITY_LIMIT[n] for n in JOINT_NAMES])
    centres = _sole_centres(model, q)
    both = stance[1:] & stance[:-1]
    slide = np.linalg.norm(np.diff(centres[:, :, :2], axis=0), axis=-1)[both]
    # the convention check, recomputed from the rows' own poses
    full = raw_to_full(r.rows).double().numpy()
    poses = np.concatenate([full[:, :7], full[:, 16:34]], axis=1)
    v = central_velocities(model, poses, dt)
    quat = torch.from_numpy(poses[1:-1, 3:7])
    lin = quat_rotate_inverse(quat, torch.from_numpy(v[:, :3])).numpy()
    vel_err = float(np.abs(lin - full[1:-1, 7:10]).max())
    ang_err = float(np.abs(v[:, 3:6] - full[1:-1, 10:13]).max())
    out: dict[str, float | bool] = {
        "lowest_sole_p10_m": float(np.percentile(low, 10)),
        "lowest_sole_min_m": float(low.min()),
        "joint_range_excess_rad": float(max(excess, 0.0)),
        "joint_speed_max_share_of_limit": float((speeds / limits).max()),
        "stance_slide_max_m": float(slide.max()) if len(slide) else 0.0,
        "stance_share": float(stance.mean()),
        "base_lin_vel_vs_differences_max": vel_err,
        "base_ang_vel_vs_differences_max": ang_err,
    }
    out["ok"] = bool(abs(out["lowest_sole_p10_m"]) <= FLOOR_P10
                     and out["lowest_sole_min_m"] >= -FLOOR_MIN
                     and out["joint_range_excess_rad"] <= 1e-9
                     and out["joint_speed_max_share_of_limit"] <= 1.0 + 1e-3
                     and out["stance_slide_max_m"] < MAX_SLIDE
                     and vel_err < 1e-3 and ang_err < 1e-3)
    return out


def motion_stats(model: mujoco.MjModel, motion: torch.Tensor, kick_height: float,
                 jump_height: float) -> dict[str, object]:
    """The compared figures of one motion file's tensor ``[trajectories, steps, 52]``."""
    full = raw_to_full(motion.double()).numpy()
    flat = full.reshape(-1, 52)
    qpos = np.concatenate([flat[:, :7], flat[:, 16:34]], axis=1)
    heights = foot_heights(model, qpos)
    foot = kicking_foot(heights)
    per_traj = [motion_metrics(h, foot, kick_height, jump_height)
                for h in heights.reshape(full.shape[0], full.shape[1], 2)]
    metrics = {k: float(np.nanmean([p[k] for p in per_traj])) for k in per_traj[0]}
    joints = flat[:, 16:34]
    return {
        "joint_mean": dict(zip(JOINT_NAMES, joints.mean(axis=0).tolist(), strict=True)),
        "joint_range": dict(zip(JOINT_NAMES, np.ptp(joints, axis=0).tolist(), strict=True)),
        "base_height_m": float(flat[:, 2].mean()),
        "forward_speed_mps": float(flat[:, 7].mean()),
        "sole_height_mean_m": float(heights.mean()),
        "sole_height_p90_m": float(np.percentile(heights, 90)),
        "contact_share": float((heights < CONTACT_HEIGHT).mean()),
        "kicking_foot": foot,
        **metrics,
    }


def compare(ours: dict[str, object], theirs: dict[str, object]) -> dict[str, object]:
    """Distances of our figures to FLD's: per joint |mean difference| and |range
    difference| (rad), their largest, and the relative differences of the metrics."""
    def rel(k: str) -> float:
        a, b = float(ours[k]), float(theirs[k])  # type: ignore[arg-type]
        return abs(a - b) / abs(b) if b else float("inf") if a else 0.0

    mean_d = {n: abs(ours["joint_mean"][n] - theirs["joint_mean"][n])  # type: ignore[index]
              for n in JOINT_NAMES}
    range_d = {n: abs(ours["joint_range"][n] - theirs["joint_range"][n])  # type: ignore[index]
               for n in JOINT_NAMES}
    worst = max(mean_d, key=mean_d.__getitem__)
    return {
        "joint_mean_abs_diff": mean_d, "joint_range_abs_diff": range_d,
        "joint_mean_max_abs_diff": mean_d[worst], "joint_mean_worst": worst,
        "joint_means_within_tol": bool(mean_d[worst] <= JOINT_MEAN_TOL),
        "base_height_diff_m": float(ours["base_height_m"]) - float(theirs["base_height_m"]),
        "forward_speed_diff_mps": float(ours["forward_speed_mps"])
        - float(theirs["forward_speed_mps"]),
        "contact_share_diff": float(ours["contact_share"]) - float(theirs["contact_share"]),
        "kick_time_pct_rel": rel("kick_time_pct"), "kick_height_rel": rel("kick_height"),
        "jump_time_pct_rel": rel("jump_time_pct"),
    }
