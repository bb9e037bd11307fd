"""Differential inverse kinematics of the MIT Humanoid with ``mink``, frame by frame.

Tasks (each weighted by a cost from ``retarget.ik``): the base's pose, each foot's pose,
the knees', elbows' and hands' positions, and a posture task (a cost per joint) that
pulls the joints towards FLD's default pose where the other tasks leave freedom: the
legs' twist about the hip-ankle line, and the arms' branch (with the upper arm out
sideways the shoulder's pitch and yaw axes align, and without a pull a solution can
drift through that singularity into the mirror branch, pitch and yaw near their limits).
Limits: the model's joint ranges (narrowed by ``joint_ranges``) and the URDF's joint
speeds (``max_joint_speed``, rad/s per joint). Each frame takes ``iterations`` solver
steps of ``dt / iterations``, so the speed bound holds between frames, warm-started from
the previous frame's solution.
"""

from __future__ import annotations

import mink
import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from bmi.retarget.scaling import ROBOT_POINTS, SIDES, Targets
from bmi.robot.constants import BASE_BODY
from bmi.robot.kinematics import default_joint_pos, joint_qpos_index


def _se3(pos: np.ndarray, rot: Rotation) -> mink.SE3:
    return mink.SE3(np.concatenate([rot.as_quat(scalar_first=True), pos]))


class IkSolver:
    """Solves a sequence of :class:`Targets` into poses ``(T, nq)``."""

    def __init__(self, model: mujoco.MjModel, costs: dict[str, tuple[float, float]],
                 posture_cost: dict[str, float], max_joint_speed: dict[str, float], iterations: int,
                 damping: float) -> None:
        self.model = model
        self.config = mink.Configuration(model)
        self.iterations, self.damping = iterations, damping
        self.tasks: dict[str, mink.FrameTask] = {
            "base": mink.FrameTask(BASE_BODY, "body", *costs["base"])}
        for point in ("ankle", "knee", "elbow", "hand"):
            for s in SIDES:
                self.tasks[f"{point}_{s}"] = mink.FrameTask(
                    ROBOT_POINTS[point].format(side=s), "body", *costs[point])
        q0 = np.zeros(model.nq)
        q0[3] = 1.0
        q0[joint_qpos_index(model)] = default_joint_pos()
        self.default_q = q0
        per_dof = np.zeros(model.nv)
        for name, cost in posture_cost.items():
            per_dof[model.jnt_dofadr[model.joint(name).id]] = cost
        self.posture = mink.PostureTask(model, cost=per_dof)
        self.posture.set_target(q0)
        self.limits = [mink.ConfigurationLimit(model),
                       mink.VelocityLimit(model, max_joint_speed)]

    def solve(self, targets: Targets, dt: float, first: np.ndarray | None = None,
              ) -> np.ndarray:
        """Poses for every frame; starts from ``first`` (default: the default pose at the
        first base target)."""
        n = len(targets.base_pos)
        q = self.default_q.copy() if first is None else first.copy()
        if first is None:
            q[:3] = targets.base_pos[0]
            q[3:7] = targets.base_rot[0].as_quat(scalar_first=True)
        self.config.update(q)
        out = np.empty((n, self.model.nq))
        sub = dt / self.iterations
        tasks = [*self.tasks.values(), self.posture]
        for t in range(n):
            self.tasks["base"].set_target(_se3(targets.base_pos[t], targets.base_rot[t]))
            for s in SIDES:
                self.tasks[f"ankle_{s}"].set_target(
                    _se3(targets.points["ankle"][s][t], targets.foot_rot[s][t]))
                for point in ("knee", "elbow", "hand"):
                    self.tasks[f"{point}_{s}"].set_target(
                        _se3(targets.points[point][s][t], Rotation.identity()))
            for _ in range(self.iterations):
                v = mink.solve_ik(self.config, tasks, sub, "daqp", damping=self.damping,
                                  limits=self.limits)
                self.config.integrate_inplace(v, sub)
            out[t] = self.config.q
        return out
