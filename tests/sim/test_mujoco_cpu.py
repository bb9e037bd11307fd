"""The CPU simulator: shapes, resets, reproducibility across thread counts, divergence."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bmi.errors import BmiError
from bmi.robot.kinematics import default_joint_pos, floor_height, load_model
from bmi.sim.mujoco_cpu import MujocoCpuSimulator


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return load_model()


def _standing(model: mujoco.MjModel, n: int) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    qpos = model.qpos0.copy()
    qpos[7:] = default_joint_pos()
    qpos[2] = floor_height(model, data, qpos, 0.002)
    return np.tile(qpos, (n, 1)), np.zeros((n, model.nv))


def _run(model: mujoco.MjModel, nthread: int, steps: int = 10) -> np.ndarray:
    sim = MujocoCpuSimulator(model, 6, decimation=4, nthread=nthread)
    qpos, qvel = _standing(model, 6)
    qvel[:, 0] = np.linspace(-0.5, 0.5, 6)  # different robots, different motions
    sim.reset(np.arange(6), qpos, qvel)
    rng = np.random.default_rng(0)
    out = []
    for _ in range(steps):
        assert not sim.step(default_joint_pos() + 0.3 * rng.standard_normal((6, 18))).any()
        out.append(np.concatenate([sim.qpos, sim.qvel, sim.sensordata], 1))
    sim.close()
    return np.stack(out)


def test_step_advances_time_and_shapes(model: mujoco.MjModel) -> None:
    sim = MujocoCpuSimulator(model, 3, decimation=4, nthread=1)
    qpos, qvel = _standing(model, 3)
    sim.reset(np.arange(3), qpos, qvel)
    assert sim.qpos.shape == (3, 25) and sim.qvel.shape == (3, 24)
    assert sim.sensordata.shape == (3, model.nsensordata)
    for _ in range(3):
        diverged = sim.step(np.tile(default_joint_pos(), (3, 1)))
        assert diverged.shape == (3,) and not diverged.any()
    # 3 policy steps = 12 physics steps of MuJoCo itself, robot by robot
    ref = mujoco.MjData(model)
    ref.qpos[:], ref.qvel[:] = qpos[0], qvel[0]
    ref.ctrl[:] = default_joint_pos()
    for _ in range(12):
        mujoco.mj_step(model, ref)
    np.testing.assert_allclose(sim.qpos[0], ref.qpos, atol=1e-9)
    torque = sim.sensordata[:, sim.sensor("left_knee_torque")]
    assert np.all(torque < -1.0)  # landed: gravity bends the knee, the servo pushes back
    assert np.all(sim.sensordata[:, sim.sensor("left_foot_touch")] > 0)
    with pytest.raises(BmiError, match="no sensor 'nope'"):
        sim.sensor("nope")
    with pytest.raises(BmiError, match=r"targets must be \(3, 18\)"):
        sim.step(np.zeros((2, 18)))
    sim.close()


def test_results_do_not_depend_on_thread_count(model: mujoco.MjModel) -> None:
    one, two = _run(model, 1), _run(model, 2)
    np.testing.assert_array_equal(one, two)


def test_reset_of_a_subset_leaves_the_others(model: mujoco.MjModel) -> None:
    sim = MujocoCpuSimulator(model, 4, decimation=2, nthread=2)
    qpos, qvel = _standing(model, 4)
    sim.reset(np.arange(4), qpos, qvel)
    sim.step(np.tile(default_joint_pos(), (4, 1)))
    before = sim.qpos.copy()
    new = qpos[:1].copy()
    new[0, 0] = 5.0
    sim.reset(np.array([2]), new, qvel[:1])
    assert sim.qpos[2, 0] == 5.0
    np.testing.assert_array_equal(sim.qpos[[0, 1, 3]], before[[0, 1, 3]])
    with pytest.raises(BmiError, match="reset of 1 robots needs qpos"):
        sim.reset(np.array([0]), qpos, qvel)
    sim.close()


def test_body_mass_per_robot(model: mujoco.MjModel) -> None:
    sim = MujocoCpuSimulator(model, 2, decimation=1, nthread=1)
    base = model.body("base").mass[0]
    sim.set_body_mass(np.array([1]), "base", np.array([base + 1.0]))
    np.testing.assert_allclose(sim.body_mass("base"), [base, base + 1.0])
    qpos, qvel = _standing(model, 2)
    qpos[:, 2] += 0.3  # free fall for one step: equal; then standing torques differ
    sim.reset(np.arange(2), qpos, qvel)
    for _ in range(60):
        sim.step(np.tile(default_joint_pos(), (2, 1)))
    assert not np.allclose(sim.qpos[0], sim.qpos[1])
    with pytest.raises(BmiError, match="no body 'torso_x'"):
        sim.set_body_mass(np.array([0]), "torso_x", np.array([1.0]))
    with pytest.raises(BmiError, match="must be positive"):
        sim.set_body_mass(np.array([0]), "base", np.array([-1.0]))
    sim.close()


def test_divergence_is_reported_per_robot(model: mujoco.MjModel) -> None:
    sim = MujocoCpuSimulator(model, 3, decimation=4, nthread=2)
    qpos, qvel = _standing(model, 3)
    qvel[1, 6:] = 1e12  # absurd joint velocities: MuJoCo's instability check trips
    sim.reset(np.arange(3), qpos, qvel)
    diverged = sim.step(np.tile(default_joint_pos(), (3, 1)))
    assert diverged.tolist() == [False, True, False]
    assert np.isfinite(sim.qpos[[0, 2]]).all()


def test_bad_sizes_are_errors(model: mujoco.MjModel) -> None:
    with pytest.raises(BmiError, match="num_envs must be positive, got 0"):
        MujocoCpuSimulator(model, 0, decimation=4)
    with pytest.raises(BmiError, match="decimation must be positive"):
        MujocoCpuSimulator(model, 1, decimation=0)
