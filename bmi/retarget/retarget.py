"""Retargeting one clip: the steps in order, from the human's frames to motion files.

1. sample the looped clip at the output rate (``bmi.retarget.clip``), ``warmup_s`` of it
   before the first kept frame, so the solver has settled by then;
2. the human's forward kinematics, z up (``bmi.retarget.character``);
3. stance of each human foot; robot targets scaled segment by segment
   (``bmi.retarget.scaling``), standing feet held flat and still (``bmi.retarget.contacts``);
4. inverse kinematics frame by frame (``bmi.retarget.solver``);
5. the base height follows: each frame's base is moved up or down so that the standing
   feet touch the floor and no sole is under it (``contacts.floor_offsets``);
6. velocities by central differences and the dataset's columns
   (``bmi.retarget.motion_data``), cut into trajectories that start at phases spread over
   one cycle.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np
import torch

from bmi.config import IkConfig, RetargetConfig
from bmi.motion.metrics import foot_heights
from bmi.retarget.character import Character, forward_kinematics
from bmi.retarget.clip import Clip, cycle_keys, sample_clip
from bmi.retarget.contacts import floor_offsets, human_sole_corners, lock_feet, stance_mask
from bmi.retarget.motion_data import cut, poses_to_raw, trajectory_starts
from bmi.retarget.scaling import SIDES, proportions, scale_targets
from bmi.retarget.solver import IkSolver
from bmi.robot.constants import FOOT_GEOMS, JOINT_NAMES, VELOCITY_LIMIT


@dataclass(frozen=True)
class Retargeted:
    """One retargeted clip. ``qpos (F, 25)``: the kept poses (one more at each end than the
    rows); ``human (F, J, 3)``: the human's joints at those frames (z up, unscaled);
    ``stance (F, 2)``: standing feet (left, right); ``rows (F - 2, 52)``: dataset rows of
    the inner frames; ``motion [trajectories, steps, 52]``: the motion file's tensor;
    ``starts``: each trajectory's first row; ``period_s``: the loop's cycle."""

    name: str
    qpos: np.ndarray
    human: np.ndarray
    stance: np.ndarray
    rows: torch.Tensor
    motion: torch.Tensor
    starts: list[int]
    period_s: float


def foot_box(model: mujoco.MjModel, geom: str) -> tuple[np.ndarray, np.ndarray]:
    """A foot geom's centre and half sizes in its body's frame (axis-aligned there)."""
    g = model.geom(geom).id
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[g])
    return model.geom_pos[g].copy(), np.abs(rot.reshape(3, 3)) @ model.geom_size[g]


SHOULDER_BRANCH = ("shoulder_pitch", "shoulder_yaw")
"""The joints that align when the upper arm points sideways: their posture cost picks the
arm's branch (bmi/retarget/solver.py)."""


def ik_solver(model: mujoco.MjModel, cfg: IkConfig) -> IkSolver:
    """The solver of ``cfg``; ``joint_ranges`` narrow a copy of the model's ranges."""
    ik_model = copy.copy(model)
    for joint, (lo, hi) in cfg.joint_ranges.items():
        for side in SIDES:
            j = ik_model.joint(f"{side}_{joint}").id
            ik_model.jnt_range[j] = (max(lo, ik_model.jnt_range[j, 0]),
                                     min(hi, ik_model.jnt_range[j, 1]))
    costs = {"base": (cfg.base_position_cost, cfg.base_orientation_cost),
             "ankle": (cfg.foot_position_cost, cfg.foot_orientation_cost),
             "knee": (cfg.knee_cost, 0.0), "elbow": (cfg.elbow_cost, 0.0),
             "hand": (cfg.hand_cost, 0.0)}
    posture = {n: cfg.shoulder_posture_cost if n.endswith(SHOULDER_BRANCH) else cfg.posture_cost
               for n in JOINT_NAMES}
    return IkSolver(ik_model, costs, posture,
                    {n: VELOCITY_LIMIT[n] for n in JOINT_NAMES}, cfg.iterations, cfg.damping)


def retarget_clip(cfg: RetargetConfig, clip: Clip, character: Character,
                  model: mujoco.MjModel) -> Retargeted:
    """Retarget ``clip`` onto ``model`` (see the module's steps)."""
    _, _, period = cycle_keys(clip, cfg.close_s)
    starts = trajectory_starts(cfg.trajectories, period / cfg.dt)
    warm = round(cfg.warmup_s / cfg.dt)
    kept = max(starts) + cfg.steps + 2
    # -- 1-2: the human, sampled and posed
    sampled = sample_clip(clip, np.arange(warm + kept) * cfg.dt, cfg.close_s)
    pos, rots = forward_kinematics(character, sampled.root_pos, sampled.root_rot,
                                   sampled.local)
    # -- 3: stance and targets
    corners = human_sole_corners(character, pos, rots)  # (T, 2, 8, 3)
    st = cfg.stance
    stance = stance_mask(corners[..., 2].min(axis=-1), corners[..., :2].mean(axis=-2), cfg.dt,
                         st.height, st.speed, st.min_frames, st.release)
    centre, half = foot_box(model, FOOT_GEOMS[0])
    targets = lock_feet(scale_targets(proportions(model, character), character, pos, rots,
                                      cfg.torso_blend),
                        stance, centre, half, st.blend_frames)
    # -- 4-5: inverse kinematics, then the base height follows the standing feet
    qpos = ik_solver(model, cfg.ik).solve(targets, cfg.dt)
    qpos[:, 2] += floor_offsets(foot_heights(model, qpos), stance)
    qpos, stance, human = qpos[warm:], stance[warm:], pos[warm:]
    # -- 6: the dataset's columns, cut into trajectories
    rows = poses_to_raw(model, qpos, cfg.dt)
    return Retargeted(f"{cfg.motion_prefix}{clip.name}", qpos, human, stance, rows,
                      cut(rows, starts, cfg.steps), starts, period)
