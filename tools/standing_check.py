"""Can the robot stand at FLD's default pose with zero action? Prints one JSON object.

Evidence for the standing criterion of the robot model (see docs/environment.md). Zero action
means PD targets = the default pose (hip pitch -0.4, knee 0.9, ankle -0.45 rad). For
each leg stiffness kp (kd 5, arms unchanged) the robot starts at the default pose with
the lower foot 1 mm above the floor and is simulated for 5 s:

- ``free``: on the floor as in the environment: first time the base drops below 0.60 m;
- ``welded``: both feet welded to the floor (no tipping, no slipping possible): the final
  base height, which shows whether the servos can carry the weight at all;
- ``static_torque``: the leg torques that hold the default pose in symmetric double
  support (each foot carries half the weight, straight under the centre of mass:
  ``tau = J^T F - gravity``), and the sag ``torque / kp`` they imply at the paper's kp 30.

    python tools/standing_check.py
"""

from __future__ import annotations

import argparse
import json

import mujoco
import numpy as np

from bmi.robot.constants import FOOT_BODIES, LEG_JOINTS, MJCF_PATH
from bmi.robot.kinematics import default_joint_pos, floor_height

SECONDS = 5.0


def _model(kp: float, weld: bool) -> tuple[mujoco.MjModel, np.ndarray]:
    spec = mujoco.MjSpec.from_file(str(MJCF_PATH))
    probe = spec.compile()
    data = mujoco.MjData(probe)
    qpos = probe.qpos0.copy()
    qpos[7:] = default_joint_pos()
    qpos[2] = floor_height(probe, data, qpos, 0.001)
    if weld:
        for foot in FOOT_BODIES:
            eq = spec.add_equality()
            eq.type, eq.objtype, eq.name1 = (mujoco.mjtEq.mjEQ_WELD, mujoco.mjtObj.mjOBJ_BODY,
                                             foot)
    model = spec.compile()
    for i in range(model.nu):
        if model.joint(model.actuator_trnid[i, 0]).name in LEG_JOINTS:
            model.actuator_gainprm[i, 0] = kp
            model.actuator_biasprm[i, 1] = -kp
    if weld:  # weld each foot where it starts: relpose = the world's pose in the foot frame
        data = mujoco.MjData(model)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        for k, foot in enumerate(FOOT_BODIES):
            b = model.body(foot).id
            inv_pos, inv_quat = np.zeros(3), np.zeros(4)
            mujoco.mju_negPose(inv_pos, inv_quat, data.xpos[b], data.xquat[b])
            model.eq_data[k, :3] = 0.0
            model.eq_data[k, 3:6] = inv_pos
            model.eq_data[k, 6:10] = inv_quat
    return model, qpos


def _simulate(kp: float, weld: bool) -> tuple[np.ndarray, np.ndarray]:
    model, qpos = _model(kp, weld)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.ctrl[:] = default_joint_pos()
    heights = []
    for _ in range(round(SECONDS / model.opt.timestep)):
        mujoco.mj_step(model, data)
        heights.append(data.qpos[2])
    return np.array(heights), data.actuator_force.copy()


def _static_torque() -> dict[str, dict[str, float]]:
    model, qpos = _model(30, weld=False)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.qpos[2] = floor_height(model, data, qpos, 0.0)
    mujoco.mj_forward(model, data)
    com = data.subtree_com[model.body("base").id]
    weight = mujoco.mj_getTotalmass(model) * -model.opt.gravity[2]
    generalized = -data.qfrc_bias.copy()  # gravity (qvel = 0)
    for foot in FOOT_BODIES:
        point = np.array([com[0], data.geom_xpos[model.geom(foot).id][1], 0.0])
        jac = np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, jac, None, point, model.body(foot).id)
        generalized += jac.T @ np.array([0.0, 0.0, weight / 2])
    torque = {n: -float(generalized[model.jnt_dofadr[model.joint(n).id]])
              for n in LEG_JOINTS if n.startswith("left_")}
    return {"torque_Nm": {k: round(v, 2) for k, v in torque.items()},
            "sag_at_kp30_rad": {k: round(abs(v) / 30, 3) for k, v in torque.items()}}


def main(argv: list[str] | None = None) -> None:
    argparse.ArgumentParser(description=__doc__, epilog="It takes no options.",
                            formatter_class=argparse.RawDescriptionHelpFormatter
                            ).parse_args(argv)
    out: dict[str, object] = {"seconds": SECONDS, "start_height": None, "free": {},
                              "welded": {}}
    for kp in (30, 60, 120, 240, 500):
        h, _ = _simulate(kp, weld=False)
        out["start_height"] = round(float(h[0]), 3)
        below = np.flatnonzero(h < 0.60)
        out["free"][kp] = {"falls_below_0.60_at_s": round(float(below[0] * 0.005), 3)
                           if len(below) else None, "final_height": round(float(h[-1]), 3)}
        h, _ = _simulate(kp, weld=True)
        out["welded"][kp] = {"final_height": round(float(h[-1]), 3),
                             "min_height": round(float(h.min()), 3)}
    out["static_torque"] = _static_torque()
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
