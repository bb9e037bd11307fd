"""A policy's evaluation rollout beside the reference it tracked, for ``bmi view policy``.

One episode is rolled out exactly as ``evaluate`` rolls out its first episode of a motion
(``bmi.eval.evaluation.evaluation_env``, ``bmi.eval.rollout.run_episodes``: the decoded
reference from the motion's first evaluated window, at that window's own phase,
deterministic policy, no randomisation). The robot is drawn as simulated; its reference,
the decoded states the policy was asked to follow, is rebuilt into poses
(``bmi.motion.replay``) and drawn as a stick figure of the robot's bodies standing
``BESIDE`` the robot's base, so the two are compared pose against pose (the reference's
own drift over the ground is not drawn).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import torch

from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig
from bmi.eval.evaluation import evaluation_env
from bmi.eval.rollout import run_episodes
from bmi.latent.buffer import LatentBuffer, pick_rows
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.motion.replay import replay
from bmi.robot.kinematics import load_model

BESIDE = np.array([0.0, 1.0, 0.0])
"""m: where the reference stands relative to the robot's base (to its left, as the human
stands beside the robot in ``bmi view retarget``)."""


@dataclass(frozen=True)
class Rollout:
    """One episode: the robot's poses ``qpos (T, nq)``, the reference's ``reference
    (T, nq)`` (rebuilt from the decoded states it tracked), the step ``dt`` (s) and whether
    it fell before the time limit."""

    qpos: np.ndarray
    reference: np.ndarray
    dt: float
    fell: bool
    motion: str
    row: int


def policy_rollout(env_cfg: EnvConfig, cfg: EvaluateConfig, pre: PretrainConfig,
                   latent: LatentCheckpoint, buffer: LatentBuffer,
                   policy_data: dict[str, Any], policy_path: Path, motion: str,
                   episode: int = 0) -> Rollout:
    """Evaluation episode ``episode`` (of ``evaluate.episodes_per_motion``) of ``motion``."""
    rows = pick_rows(buffer, motion, cfg.episodes_per_motion)
    row = rows[episode]
    env, policy = evaluation_env(env_cfg, cfg, pre, latent, buffer, policy_data, policy_path,
                                 1)
    try:
        ep = run_episodes(env, policy, [row], [motion], 0.0)[0]
    finally:
        env.close()
    reference = replay(load_model(), torch.from_numpy(ep.arrays.target), ep.arrays.dt).qpos
    return Rollout(ep.arrays.qpos, np.asarray(reference), ep.arrays.dt, ep.fell, motion, row)


def body_skeleton(model: mujoco.MjModel, reference: np.ndarray, robot: np.ndarray,
                  beside: np.ndarray = BESIDE) -> tuple[np.ndarray, np.ndarray]:
    """``(points (T, K, 3), bones (B, 2))``: the world positions of the model's K bodies
    (the world body left out) in each reference pose ``reference (T, nq)``, moved on the
    ground plane so that the reference's base stands at the robot's base
    (``robot (T, nq)``) plus ``beside``; a bone joins each body to its parent."""
    if reference.shape != robot.shape or reference.ndim != 2 or reference.shape[1] != model.nq:
        raise ValueError(f"reference {reference.shape} and robot {robot.shape} must both be "
                         f"(T, {model.nq})")
    data = mujoco.MjData(model)
    points = np.empty((len(reference), model.nbody - 1, 3))
    for t, pose in enumerate(reference):
        data.qpos[:] = pose
        mujoco.mj_kinematics(model, data)
        points[t] = data.xpos[1:]
    points[..., :2] += (robot[:, None, :2] - reference[:, None, :2]) + beside[:2]
    bones = np.array([(b - 1, int(model.body_parentid[b]) - 1) for b in range(2, model.nbody)
                      if model.body_parentid[b] > 0], dtype=np.int64)
    return points, bones
