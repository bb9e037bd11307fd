"""The MJCF robot: structure, mass, gains and limits, and kinematic replay of the dataset."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch

from bmi.data.convert import raw_to_full
from bmi.data.fetch import MOTIONS, motion_filename
from bmi.robot import DATASET_TO_MODEL, JOINT_NAMES
from bmi.robot.constants import (
    DEFAULT_POSE,
    EFFORT_LIMIT,
    KD,
    KP,
    MJCF_PATH,
    TOTAL_MASS,
)
from bmi.robot.kinematics import lowest_foot_point


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(MJCF_PATH))


def test_names_and_order(model: mujoco.MjModel) -> None:
    assert model.joint(0).name == "base" and model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert tuple(model.joint(i).name for i in range(1, model.njnt)) == JOINT_NAMES
    assert tuple(model.actuator(i).name for i in range(model.nu)) == JOINT_NAMES
    for name in ("base", "left_foot", "right_foot", "floor"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY if name != "floor"
                                 else mujoco.mjtObj.mjOBJ_GEOM, name) >= 0
    assert model.opt.timestep == 0.005
    assert set(DEFAULT_POSE) == set(JOINT_NAMES) and DEFAULT_POSE["right_knee"] == 0.9


def test_total_mass_within_one_percent(model: mujoco.MjModel) -> None:
    assert abs(model.body_mass.sum() - TOTAL_MASS) / TOTAL_MASS < 0.01


def test_gains_and_force_limits(model: mujoco.MjModel) -> None:
    for i, name in enumerate(JOINT_NAMES):
        assert model.actuator_gainprm[i, 0] == KP[name]
        assert model.actuator_biasprm[i, 1] == -KP[name]
        assert model.actuator_biasprm[i, 2] == -KD[name]
        jnt = model.joint(name).id
        assert tuple(model.jnt_actfrcrange[jnt]) == (-EFFORT_LIMIT[name], EFFORT_LIMIT[name])
    assert EFFORT_LIMIT["left_knee"] == 144.0 and KP["left_elbow"] == 40.0
    knee = model.joint("left_knee").id
    assert tuple(model.jnt_range[knee]) == (0.0, 3.0)


def test_pd_torque_is_saturated_at_the_effort_limit(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    data.qpos[2], data.qpos[3] = 1.0, 1.0
    data.ctrl[:] = 3.0  # far from every joint: kp * 3 exceeds the 34 N m of the hip yaw
    mujoco.mj_forward(model, data)
    dof = model.joint("left_hip_yaw").dofadr[0]
    assert data.qfrc_actuator[dof] == pytest.approx(34.0)  # 30 * 3 clamped to the limit
    knee = model.joint("left_knee").dofadr[0]
    assert data.qfrc_actuator[knee] == pytest.approx(90.0)  # under its 144 N m


def _replay(model: mujoco.MjModel, path: Path, joint_index: list[int]) -> np.ndarray:
    raw = torch.load(path, map_location="cpu", weights_only=True).reshape(-1, 52).double()
    full = raw_to_full(raw).numpy()
    data = mujoco.MjData(model)
    low = np.empty(len(full))
    for k, frame in enumerate(full):
        data.qpos[:7] = frame[:7]  # position, quaternion w x y z
        data.qpos[7:] = raw[k, 16:34].numpy()[joint_index]
        mujoco.mj_kinematics(model, data)
        low[k] = lowest_foot_point(model, data)
    return low


def test_kinematic_replay_puts_the_lower_foot_on_the_floor(model: mujoco.MjModel,
                                                           real_dataset: Path) -> None:
    for motion in MOTIONS:
        low = _replay(model, real_dataset / motion_filename(motion), list(DATASET_TO_MODEL))
        assert abs(np.percentile(low, 10)) <= 0.005, motion
        assert np.percentile(low, 1) > -0.010, motion


def test_replay_in_the_wrong_joint_order_fails(model: mujoco.MjModel,
                                               real_dataset: Path) -> None:
    """The check can fail: reading the columns in the model's order sinks the feet."""
    for motion in ("jump", "crossover"):
        low = _replay(model, real_dataset / motion_filename(motion), list(range(18)))
        assert np.percentile(low, 10) < -0.010, motion


def test_batch_kinematics_equals_mujoco(model: mujoco.MjModel) -> None:
    from bmi.robot.kinematics import (
        FOOT_GEOMS,
        TRACKED_BODIES,
        batch_kinematics,
        pose_heights,
        sole_heights,
    )

    rng = np.random.default_rng(0)
    qpos = np.tile(model.qpos0, (40, 1))
    qpos[:, :3] = rng.normal(size=(40, 3))
    quat = rng.normal(size=(40, 4))
    qpos[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    qpos[:, 7:] = rng.uniform(model.jnt_range[1:, 0], model.jnt_range[1:, 1], size=(40, 18))
    kin = batch_kinematics(model)
    pos, rot = kin.bodies(torch.from_numpy(qpos))
    geoms = [model.geom(n).id for n in FOOT_GEOMS]
    gpos, grot = (x.numpy() for x in kin.geoms(pos, rot, geoms))
    soles, heights = (x.numpy() for x in pose_heights(model, torch.from_numpy(qpos)))
    pos, rot = pos.numpy(), rot.numpy()
    assert kin.bodies(torch.from_numpy(qpos).float())[0].dtype == torch.float32
    data = mujoco.MjData(model)
    for k in range(40):
        data.qpos[:] = qpos[k]
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(pos[k], data.xpos, atol=1e-12)
        np.testing.assert_allclose(rot[k], data.xmat.reshape(-1, 3, 3), atol=1e-12)
        np.testing.assert_allclose(gpos[k], data.geom_xpos[geoms], atol=1e-12)
        np.testing.assert_allclose(grot[k], data.geom_xmat[geoms].reshape(-1, 3, 3), atol=1e-12)
        np.testing.assert_allclose(soles[k], sole_heights(model, data), atol=1e-12)
        ids = [model.body(n).id for n in TRACKED_BODIES]
        np.testing.assert_allclose(heights[k], data.xpos[ids, 2], atol=1e-12)
    assert batch_kinematics(model) is kin  # cached per model


def test_a_few_poses_take_mujocos_path_with_the_same_heights(model: mujoco.MjModel) -> None:
    from bmi.robot.kinematics import SMALL_BATCH, pose_heights

    rng = np.random.default_rng(1)
    qpos = np.tile(model.qpos0, (SMALL_BATCH + 8, 1))
    qpos[:, :3] = rng.normal(size=(len(qpos), 3))
    quat = rng.normal(size=(len(qpos), 4))
    qpos[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    qpos[:, 7:] = rng.uniform(model.jnt_range[1:, 0], model.jnt_range[1:, 1],
                              size=(len(qpos), 18))
    batched = pose_heights(model, torch.from_numpy(qpos))  # above SMALL_BATCH: in torch
    few = pose_heights(model, torch.from_numpy(qpos[:5]))  # MuJoCo, pose by pose
    for a, b in zip(few, batched, strict=True):
        assert a.dtype == torch.float64 and a.shape == (5, b.shape[1])
        torch.testing.assert_close(a, b[:5], rtol=0, atol=1e-12)
    assert pose_heights(model, torch.from_numpy(qpos[:2]).float())[0].dtype == torch.float32


TREE_XML = """
<mujoco>
  <worldbody>
    <body name="root" pos="0 0 1">
      <freejoint/>
      <geom type="box" size="0.1 0.1 0.1"/>
      <body name="a" pos="0.2 0 0" quat="0.9 0.1 0.3 0"><joint type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="0.05"/>
        <body name="a1" pos="0 0.1 -0.3"><joint type="hinge" axis="1 0 0"/>
          <geom name="a1_box" type="box" size="0.02 0.03 0.04" pos="0.01 0 -0.05"
                quat="0.8 0 0.6 0"/>
        </body>
      </body>
      <body name="c" pos="0 -0.2 0"><joint type="hinge" axis="0 0 1"/>
        <geom type="sphere" size="0.05"/>
      </body>
      <body name="fixed" pos="0 0.2 0"><geom type="sphere" size="0.05"/>
        <body name="f1" pos="0 0 -0.2"><joint type="hinge" axis="0 0 1"/>
          <geom type="sphere" size="0.05"/>
        </body>
      </body>
      <body name="b" pos="-0.2 0 0"><joint type="hinge" axis="0.6 0.8 0"/>
        <geom type="sphere" size="0.05"/>
        <body name="b1" pos="0 -0.1 -0.3" quat="0.7 0 0 0.7"><joint type="hinge" axis="0 1 0"/>
          <geom name="b1_box" type="box" size="0.03 0.02 0.05"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def test_batch_kinematics_of_another_tree_equals_mujoco() -> None:
    """A tree whose levels need each way of finding the parents: a broadcast root, a
    fixed body among hinged ones, and hinged children of non-adjacent parents (a1, b1)."""
    from bmi.robot.kinematics import _CORNERS, BatchKinematics

    tree = mujoco.MjModel.from_xml_string(TREE_XML)
    kin = BatchKinematics(tree)
    assert any(isinstance(k.get("parent_index"), torch.Tensor)
               for k in kin._level_constants(torch.zeros(1, dtype=torch.float64)))
    rng = np.random.default_rng(2)
    qpos = np.tile(tree.qpos0, (30, 1))
    qpos[:, :3] = rng.normal(size=(30, 3))
    quat = rng.normal(size=(30, 4))
    qpos[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    qpos[:, 7:] = rng.uniform(-3, 3, size=(30, tree.nq - 7))
    q = torch.from_numpy(qpos)
    pos, rot = kin.bodies(q)
    bodies = [tree.body(n).id for n in ("root", "a1", "c", "fixed", "f1", "b1")]
    geoms = [tree.geom(n).id for n in ("a1_box", "b1_box")]
    points = torch.from_numpy(_CORNERS[None] * tree.geom_size[geoms][:, None])
    heights, corners = kin.heights(q, bodies, geoms, points)
    data = mujoco.MjData(tree)
    for k in range(30):
        data.qpos[:] = qpos[k]
        mujoco.mj_kinematics(tree, data)
        np.testing.assert_allclose(pos[k].numpy(), data.xpos, atol=1e-12)
        np.testing.assert_allclose(rot[k].numpy(), data.xmat.reshape(-1, 3, 3), atol=1e-12)
        np.testing.assert_allclose(heights[k].numpy(), data.xpos[bodies, 2], atol=1e-12)
        for g, want in zip(geoms, corners[k].numpy(), strict=True):
            world = data.geom_xpos[g] + points[geoms.index(g)].numpy() @ data.geom_xmat[g].reshape(
                3, 3).T
            np.testing.assert_allclose(want, world[:, 2], atol=1e-12)
