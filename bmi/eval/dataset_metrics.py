"""The ``reference`` row: the motion metrics of the dataset motions themselves.

Every trajectory of every motion is replayed kinematically (its frames set as the robot's
pose) and measured with the same functions and thresholds as the policies' rollouts,
so every policy number has its yardstick.
"""

from __future__ import annotations

import numpy as np

from bmi.data.prepared_dataset import PreparedDataset
from bmi.motion.metrics import foot_heights, kicking_foot, leg_amplitude, motion_metrics


def dataset_qpos(data: PreparedDataset) -> np.ndarray:
    """MuJoCo poses of every dataset frame: base pose and joints. ``(F, 25)``."""
    return np.concatenate([data.full[:, :7], data.full[:, 16:34]], axis=1)


def reference_metrics(model: object, data: PreparedDataset, kick_height: float,
                      jump_height: float) -> tuple[dict[str, dict[str, float]], dict[str, int]]:
    """Per motion: kick and jump metrics averaged over trajectories; and kicking feet."""
    qpos = dataset_qpos(data)
    heights = foot_heights(model, qpos)  # type: ignore[arg-type]
    frames = data.frames
    out, feet = {}, {}
    for motion in data.motion_names:
        rows = (frames["motion"] == motion).to_numpy()
        foot = kicking_foot(heights[rows])
        feet[motion] = foot
        per_traj = []
        for traj in sorted(frames.loc[rows, "trajectory"].unique()):
            sel = rows & (frames["trajectory"] == traj).to_numpy()
            h = heights[sel]
            per_traj.append(motion_metrics(h, foot, kick_height, jump_height)
                            | {"max_foot_height": float(h.max()),
                               "leg_amplitude": leg_amplitude(data.latent[sel])})
        out[motion] = {k: float(np.nanmean([r[k] for r in per_traj])) for k in per_traj[0]}
        out[motion] |= {"survival_rate": 1.0, "kicking_foot": float(foot)}
    return out, feet
