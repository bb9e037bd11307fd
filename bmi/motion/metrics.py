"""Motion metrics of one episode, from arrays (pure functions).

Foot height is the height of the lowest corner of a foot's sole box above the floor.
Thresholds come from the ``evaluate`` params section:

- kicking: the kicking foot's height above ``kick_height``; kick time % is the share
  of the episode's steps spent so; a kick is a maximal run of such steps and its
  height is the foot's peak height during it; standing-foot height is the other
  foot's mean height during kicks (lower = steadier);
- jumping: both feet above ``jump_height`` at once; jump time % is the share of steps.

The kicking foot of a motion is the foot that is higher on average in the dataset's
own frames of that motion (``kicking_foot``), the same for every policy.
"""

from __future__ import annotations

import mujoco
import numpy as np

from bmi.motion.layout import LEG_INDEX
from bmi.robot.kinematics import sole_heights


def foot_heights(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """Sole height of both feet for every pose. ``(T, nq) -> (T, 2)``, m."""
    data = mujoco.MjData(model)
    out = np.empty((len(qpos), 2))
    for t, pose in enumerate(qpos):
        data.qpos[:] = pose
        mujoco.mj_kinematics(model, data)
        out[t] = sole_heights(model, data)
    return out


def kicking_foot(heights: np.ndarray) -> int:
    """0 (left) or 1 (right): the foot that is higher on average."""
    return int(np.argmax(heights.mean(axis=0)))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of every maximal run of True."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def kick_metrics(heights: np.ndarray, foot: int, threshold: float) -> dict[str, float]:
    """Kick time %, mean peak height per kick (m), standing-foot height during kicks (m).

    Heights ``(T, 2)`` of the steps the robot was alive. With no kick, the height figures
    are NaN.
    """
    kicking = heights[:, foot] > threshold
    runs = _runs(kicking)
    peaks = [float(heights[a:b, foot].max()) for a, b in runs]
    return {"kick_time_pct": 100.0 * float(kicking.mean()) if len(heights) else float("nan"),
            "kick_height": float(np.mean(peaks)) if peaks else float("nan"),
            "kick_count": float(len(peaks)),
            "standing_foot_height": float(heights[kicking, 1 - foot].mean())
            if kicking.any() else float("nan")}


def jump_time_pct(heights: np.ndarray, threshold: float) -> float:
    """Share of steps (%) with both feet above ``threshold``."""
    if not len(heights):
        return float("nan")
    return 100.0 * float((heights > threshold).all(axis=1).mean())


TABLE1_ENTRIES = {"kick_time_pct": ("kick", "kick_time_pct"),
                  "kick_height": ("kick", "kick_height"),
                  "jump_time_pct": ("jump", "jump_time_pct"),
                  "kick_time_episode_pct": ("kick", "kick_time_episode_pct"),
                  "jump_time_episode_pct": ("jump", "jump_time_episode_pct"),
                  "kick_survival": ("kick", "survival_rate"),
                  "jump_survival": ("jump", "survival_rate")}
"""Table 1's figures: name -> (motion, per-motion key). The paper's three (kick time and
height while alive, jump time), the same times over whole episodes (``whole_episode_pct``:
a fall ends the kick), and the share of kick and jump episodes without a fall."""


def whole_episode_pct(pct_alive: float, alive_steps: int, episode_steps: int) -> float:
    """A share of the steps alive (%) as a share of the whole episode (%): the steps after
    a fall count as not doing it (kicking 2 s of 5 s alive in a 20 s episode: 40 % -> 10 %).
    An episode that fell at once did it 0 % of the time."""
    if episode_steps <= 0:
        raise ValueError(f"an episode has a positive length, got {episode_steps} steps")
    if alive_steps == 0:
        return 0.0
    return pct_alive * min(alive_steps, episode_steps) / episode_steps


def motion_metrics(heights: np.ndarray, foot: int, kick_height: float,
                   jump_height: float) -> dict[str, float]:
    """Kick and jump metrics of one sequence of sole heights ``(T, 2)`` (policy, dataset or
    decoded reference alike), plus the kicking foot's highest point ``kick_foot_peak``."""
    return (kick_metrics(heights, foot, kick_height)
            | {"jump_time_pct": jump_time_pct(heights, jump_height),
               "kick_foot_peak": float(heights[:, foot].max()) if len(heights)
               else float("nan")})


def leg_amplitude(states: np.ndarray) -> float:
    """Mean over the 10 leg joints of each joint's standard deviation over time, rad.

    ``states``: ``(T, 27)`` latent states.
    """
    legs = states[:, 9:][:, list(LEG_INDEX)]
    return float(legs.std(axis=0).mean())


def tracking_errors(actual: np.ndarray, target: np.ndarray) -> dict[str, float]:
    """27-d state MSE, joint RMSE (rad) and base linear velocity error (m/s, mean norm).

    ``actual`` and ``target``: ``(T, 27)`` latent states (v, w, g, q).
    """
    err = actual - target
    return {"state_mse": float(np.mean(err ** 2)),
            "joint_rmse": float(np.sqrt(np.mean(err[:, 9:] ** 2))),
            "base_vel_error": float(np.mean(np.linalg.norm(err[:, :3], axis=1)))}


def saturation_pct(torque: np.ndarray, limits: np.ndarray, fraction: float) -> float:
    """Share (%) of joint-steps whose |torque| is at least ``fraction`` of the limit."""
    if not len(torque):
        return float("nan")
    return 100.0 * float((np.abs(torque) >= fraction * limits).mean())
