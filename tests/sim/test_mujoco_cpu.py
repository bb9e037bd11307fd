"""The CPU simulator: shapes, resets, reproducibility across thread counts, divergence."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch

from bmi.errors import BmiError
from bmi.robot.kinematics import default_joint_pos, load_model
from bmi.sim.mujoco_cpu import MujocoCpuSimulator
from tests.sim.poses import standing


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return load_model()


def _targets(n: int) -> torch.Tensor:
    return torch.from_numpy(np.tile(default_joint_pos(), (n, 1)))


def _run(model: mujoco.MjModel, nthread: int, steps: int = 10) -> torch.Tensor:
    sim = MujocoCpuSimulator(model, 6, decimation=4, nthread=nthread)
    qpos, qvel = standing(model, 6)
    qvel[:, 0] = torch.linspace(-0.5, 0.5, 6, dtype=torch.float64)  # different motions
    sim.reset(torch.arange(6), qpos, qvel)
    rng = np.random.default_rng(0)
    out = []
    for _ in range(steps):
        noise = torch.from_numpy(0.3 * rng.standard_normal((6, 18)))
        assert not sim.step(_targets(6) + noise).any()
        out.append(torch.cat([sim.qpos, sim.qvel, sim.sensordata], 1))
    sim.close()
    return torch.stack(out)


def test_step_advances_time_and_shapes(model: mujoco.MjModel) -> None:
    sim = MujocoCpuSimulator(model, 3, decimation=4, nthread=1)
    qpos, qvel = standing(model, 3)
    sim.reset(torch.arange(3), qpos, qvel)
    assert sim.qpos.shape == (3, 25) and sim.qvel.shape == (3, 24)
    assert sim.sensordata.shape == (3, model.nsensordata)
    for _ in range(3):
        diverged = sim.step(_targets(3))
        assert diverged.shape == (3,) and diverged.dtype == torch.bool and not diverged.any()
    # 3 policy steps = 12 physics steps of MuJoCo itself, robot by robot
    ref = mujoco.MjData(model)
    ref.qpos[:], ref.qvel[:] = qpos[0].numpy(), qvel[0].numpy()
    ref.ctrl[:] = default_joint_pos()
    for _ in range(12):
        mujoco.mj_step(model, ref)
    np.testing.assert_allclose(sim.qpos[0].numpy(), ref.qpos, atol=1e-9)
    torque = sim.sensordata[:, sim.sensor("left_knee_torque")]
    assert bool((torque < -1.0).all())  # landed: gravity bends the knee, the servo pushes back
    assert bool((sim.sensordata[:, sim.sensor("left_foot_touch")] > 0).all())
    with pytest.raises(BmiError, match="no sensor 'nope'"):
        sim.sensor("nope")
    with pytest.raises(BmiError, match=r"targets must be \(3, 18\)"):
        sim.step(torch.zeros(2, 18))
    sim.close()


def test_results_do_not_depend_on_thread_count(model: mujoco.MjModel) -> None:
    one, two = _run(model, 1), _run(model, 2)
    torch.testing.assert_close(one, two, rtol=0, atol=0)


def test_reset_of_a_subset_leaves_the_others(model: mujoco.MjModel) -> None:
    sim = MujocoCpuSimulator(model, 4, decimation=2, nthread=2)
    qpos, qvel = standing(model, 4)
    sim.reset(torch.arange(4), qpos, qvel)
    sim.step(_targets(4))
    before, sensors = sim.qpos.clone(), sim.sensordata.clone()
    new = qpos[:1].clone()
    new[0, 0] = 5.0
    sim.reset(torch.tensor([2]), new, qvel[:1])
    assert sim.qpos[2, 0] == 5.0
    torch.testing.assert_close(sim.qpos[[0, 1, 3]], before[[0, 1, 3]], rtol=0, atol=0)
    torch.testing.assert_close(sim.sensordata[[0, 1, 3]], sensors[[0, 1, 3]], rtol=0, atol=0)
    with pytest.raises(BmiError, match="reset of 1 robots needs qpos"):
        sim.reset(torch.tensor([0]), qpos, qvel)
    sim.close()


def test_body_mass_per_robot(model: mujoco.MjModel) -> None:
    sim = MujocoCpuSimulator(model, 2, decimation=1, nthread=1)
    base = model.body("base").mass[0]
    sim.set_body_mass(torch.tensor([1]), "base", torch.tensor([base + 1.0]))
    assert sim.body_mass("base").tolist() == [base, base + 1.0]
    qpos, qvel = standing(model, 2)
    qpos[:, 2] += 0.3  # free fall for one step: equal; then standing torques differ
    sim.reset(torch.arange(2), qpos, qvel)
    for _ in range(60):
        sim.step(_targets(2))
    assert not torch.allclose(sim.qpos[0], sim.qpos[1])
    with pytest.raises(BmiError, match="no body 'torso_x'"):
        sim.set_body_mass(torch.tensor([0]), "torso_x", torch.tensor([1.0]))
    with pytest.raises(BmiError, match="no body 'torso_x'"):
        sim.body_mass("torso_x")
    with pytest.raises(BmiError, match="must be positive"):
        sim.set_body_mass(torch.tensor([0]), "base", torch.tensor([-1.0]))
    sim.close()


def test_divergence_is_reported_per_robot(model: mujoco.MjModel) -> None:
    sim = MujocoCpuSimulator(model, 3, decimation=4, nthread=2)
    qpos, qvel = standing(model, 3)
    qvel[1, 6:] = 1e12  # absurd joint velocities: MuJoCo's instability check trips
    sim.reset(torch.arange(3), qpos, qvel)
    diverged = sim.step(_targets(3))
    assert diverged.tolist() == [False, True, False]
    assert bool(torch.isfinite(sim.qpos[[0, 2]]).all())


def test_bad_sizes_are_errors(model: mujoco.MjModel) -> None:
    with pytest.raises(BmiError, match="num_envs must be positive, got 0"):
        MujocoCpuSimulator(model, 0, decimation=4)
    with pytest.raises(BmiError, match="decimation must be positive"):
        MujocoCpuSimulator(model, 1, decimation=0)


def test_state_is_shared_float64_tensors(model: mujoco.MjModel) -> None:
    """The protocol's views are CPU float64 tensors over the rollout's own arrays (no copy)."""
    sim = MujocoCpuSimulator(model, 2, decimation=2, nthread=1)
    assert sim.device == torch.device("cpu")
    qpos, qvel, sensors = sim.qpos, sim.qvel, sim.sensordata
    assert qpos.dtype == qvel.dtype == sensors.dtype == torch.float64
    start, fresh = standing(model, 2)
    sim.reset(torch.arange(2), start, fresh)
    torch.testing.assert_close(qpos, start, rtol=0, atol=0)  # the same memory, updated
    sim.step(_targets(2))
    assert not torch.equal(qpos, start)
    torch.testing.assert_close(qpos, sim.qpos, rtol=0, atol=0)
    sim.add_base_velocity(torch.tensor([1]), torch.tensor([[0.5, 0.0, 0.0]]))
    assert float(sim.qvel[1, 0] - qvel[0, 0]) == pytest.approx(0.5, abs=1e-12)
    sim.close()
