"""The MuJoCo Warp simulator against the CPU one, on Warp's CPU device.

Slow: Warp compiles its kernels on first use (about a minute on its CPU device; seconds
with a warm kernel cache, ``~/.cache/warp`` or ``WARP_CACHE_PATH``), and its CPU device
steps a few hundred physics steps per second. Skipped where the gpu extra is not
installed (``BMI_EXTRAS=gpu bin/setup``; CI installs it).

Tolerances: Warp computes in float32, the CPU backend in float64. Over 50 policy steps
(200 physics steps) of 8 robots from the default pose (every joint off its limits: float32
rounding would switch limit rows on and off) with smooth PD targets, the largest gaps
measured were 2e-6 (qpos) and 6e-5 (qvel); a contact that switches on a step apart
reaches 2e-5 and 4e-3. The tests allow qpos 1e-4 (m, rad) and qvel 1e-2 (m/s, rad/s).

``BMI_WARP_TEST_DEVICE=cuda`` runs the same checks on a GPU (``benchmarks/gpu_check.sh``).
"""

from __future__ import annotations

import dataclasses
import math
import os

import mujoco
import numpy as np
import pytest
import torch

pytest.importorskip("mujoco_warp", reason="MuJoCo Warp is not installed (the gpu extra: "
                    "BMI_EXTRAS=gpu bin/setup)")

from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.robot.kinematics import default_joint_pos, load_model
from bmi.sim.mujoco_cpu import MujocoCpuSimulator
from bmi.sim.mujoco_warp import MujocoWarpSimulator
from tests.env.conftest import env_config, tiny_buffer, tiny_checkpoint
from tests.sim.poses import standing

pytestmark = pytest.mark.slow

DEVICE = os.environ.get("BMI_WARP_TEST_DEVICE", "cpu")
N, DECIMATION, STEPS = 8, 4, 50
QPOS_TOL, QVEL_TOL = 1e-4, 1e-2


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return load_model()


@pytest.fixture(scope="module")
def shared_sim(model: mujoco.MjModel) -> MujocoWarpSimulator:
    """One Warp simulator for the module (each new one reloads every kernel)."""
    return MujocoWarpSimulator(model, N, DECIMATION, device=DEVICE, nconmax=32, njmax=256)


@pytest.fixture
def warp_sim(model: mujoco.MjModel, shared_sim: MujocoWarpSimulator) -> MujocoWarpSimulator:
    """The shared simulator with the model's own masses (tests change them)."""
    nominal = float(model.body("base").mass[0])
    shared_sim.set_body_mass(torch.arange(N), "base", torch.full((N,), nominal))
    return shared_sim


def _start(model: mujoco.MjModel, seed: int) -> tuple[torch.Tensor, torch.Tensor,
                                                      torch.Tensor]:
    """Perturbed standing states of N robots and per-joint phases of their targets."""
    qpos, qvel = standing(model, N)
    g = torch.Generator().manual_seed(seed)
    qpos[:, 7:] += 0.02 * torch.randn(N, 18, generator=g, dtype=torch.float64)
    qvel[:, :2] = 0.05 * torch.randn(N, 2, generator=g, dtype=torch.float64)
    return qpos, qvel, 2 * math.pi * torch.rand(N, 18, generator=g, dtype=torch.float64)


def _host(x: torch.Tensor) -> torch.Tensor:
    """A Warp tensor as the CPU backend's: float64 on the host."""
    return x.double().cpu()


def _targets(phase: torch.Tensor, k: int) -> torch.Tensor:
    """Smooth PD targets: the default pose plus 0.05 rad sines at 1 Hz (50 Hz steps)."""
    return torch.from_numpy(default_joint_pos()) + 0.05 * torch.sin(2 * math.pi * k * 0.02
                                                                      + phase)


def test_views_are_float32_tensors_on_the_device(warp_sim: MujocoWarpSimulator) -> None:
    assert warp_sim.device.type == torch.device(DEVICE).type
    assert warp_sim.qpos.shape == (N, 25) and warp_sim.qvel.shape == (N, 24)
    assert warp_sim.sensordata.dtype == torch.float32
    touch = mujoco.mj_name2id(warp_sim._base, mujoco.mjtObj.mjOBJ_SENSOR, "left_foot_touch")
    start = int(warp_sim._base.sensor_adr[touch])
    assert warp_sim.sensor("left_foot_touch") == slice(start, start + 1)
    with pytest.raises(BmiError, match="no sensor 'nope'"):
        warp_sim.sensor("nope")
    with pytest.raises(BmiError, match=r"targets must be \(8, 18\)"):
        warp_sim.step(torch.zeros(2, 18))
    with pytest.raises(BmiError, match="reset of 1 robots needs qpos"):
        warp_sim.reset(torch.tensor([0]), torch.zeros(2, 25), torch.zeros(2, 24))


def test_50_policy_steps_match_the_cpu_backend(model: mujoco.MjModel,
                                              warp_sim: MujocoWarpSimulator) -> None:
    """Same states, masses and PD targets: same trajectories; the masses matter."""
    cpu = MujocoCpuSimulator(model, N, DECIMATION, nthread=1)
    base = float(model.body("base").mass[0])
    mass = base + torch.linspace(-1.0, 1.0, N, dtype=torch.float64)
    qpos, qvel, phase = _start(model, seed=0)
    for sim in (warp_sim, cpu):
        sim.set_body_mass(torch.arange(N), "base", mass)
        sim.reset(torch.arange(N), qpos, qvel)
    torch.testing.assert_close(warp_sim.body_mass("base").cpu(), mass, rtol=1e-6, atol=0)
    # the sensors at the reset state (forces: a 1e-3 N gap on a ~40 N foot load)
    torch.testing.assert_close(_host(warp_sim.sensordata), cpu.sensordata, rtol=0, atol=1e-2)
    for k in range(STEPS):
        targets = _targets(phase, k)
        assert not warp_sim.step(targets).any() and not cpu.step(targets).any()
        torch.testing.assert_close(_host(warp_sim.qpos), cpu.qpos, rtol=0, atol=QPOS_TOL,
                                   msg=lambda m, k=k: f"qpos after step {k + 1}: {m}")
        torch.testing.assert_close(_host(warp_sim.qvel), cpu.qvel, rtol=0, atol=QVEL_TOL,
                                   msg=lambda m, k=k: f"qvel after step {k + 1}: {m}")
    # the robots moved, and the heavier ones differently: masses are per robot
    moved = _host(warp_sim.qpos)
    assert float((moved - qpos).abs().max()) > 0.05
    assert float((moved[0] - moved[-1]).abs().max()) > 1e-3
    cpu.close()


def test_a_subset_reset_leaves_the_others_and_their_sensors(
        model: mujoco.MjModel, warp_sim: MujocoWarpSimulator) -> None:
    qpos, qvel, phase = _start(model, seed=1)
    warp_sim.reset(torch.arange(N), qpos, qvel)
    warp_sim.step(_targets(phase, 0))
    before, sensors = warp_sim.qpos.clone(), warp_sim.sensordata.clone()
    new = qpos[:1].clone()
    new[0, 0] = 5.0
    warp_sim.reset(torch.tensor([2]), new, qvel[:1])
    others = [0, 1, *range(3, N)]
    assert float(warp_sim.qpos[2, 0]) == 5.0
    torch.testing.assert_close(warp_sim.qpos[others], before[others], rtol=0, atol=0)
    torch.testing.assert_close(warp_sim.sensordata[others], sensors[others], rtol=0, atol=0)
    # robot 2's sensors are recomputed at its new state, as the CPU backend does
    cpu = MujocoCpuSimulator(model, 1, DECIMATION, nthread=1)
    cpu.reset(torch.tensor([0]), new, qvel[:1])
    cpu.step(_targets(phase[2:3], 0))  # the same last targets as robot 2's
    cpu.reset(torch.tensor([0]), new, qvel[:1])
    torch.testing.assert_close(_host(warp_sim.sensordata[2]), cpu.sensordata[0], rtol=0,
                               atol=1e-2)
    cpu.close()


def test_a_diverging_robot_is_flagged_alone_and_a_reset_clears_it(
        model: mujoco.MjModel, warp_sim: MujocoWarpSimulator) -> None:
    qpos, qvel, phase = _start(model, seed=2)
    qvel[3, 6:] = 1e12  # absurd joint velocities, as in the CPU backend's test
    warp_sim.reset(torch.arange(N), qpos, qvel)
    diverged = warp_sim.step(_targets(phase, 0))
    assert diverged.tolist() == [i == 3 for i in range(N)]
    assert bool(torch.isfinite(warp_sim.qpos[[0, 1, 2, 4, 5, 6, 7]]).all())
    assert diverged.device == warp_sim.device
    warp_sim.reset(torch.tensor([3]), qpos[3:4], torch.zeros(1, 24))
    assert not warp_sim.step(_targets(phase, 1)).any()


def test_buffer_overflow_marks_the_robot_diverged(model: mujoco.MjModel) -> None:
    """Too few constraint rows: Warp's sticky overflow flag reports the robot diverged."""
    qpos, qvel = standing(model, 2)
    qpos[0, 2] -= 0.01  # robot 0's feet 8 mm into the floor: 8 contacts, 32+ rows
    qpos[1, 2] += 1.0  # robot 1 in the air: no contact rows
    targets = torch.from_numpy(np.tile(default_joint_pos(), (2, 1)))
    for njmax, expected in ((4, [True, False]), (256, [False, False])):
        sim = MujocoWarpSimulator(model, 2, DECIMATION, device=DEVICE, nconmax=32, njmax=njmax)
        sim.reset(torch.arange(2), qpos, qvel)
        assert sim.step(targets).tolist() == expected, f"njmax {njmax}"
        assert sim.step(targets).tolist() == expected, f"njmax {njmax}: the flag is sticky"
        sim.reset(torch.tensor([0]), qpos[1:], qvel[1:])  # a reset clears it
        assert sim.step(targets).tolist() == [False, False]


def test_tracking_env_on_both_backends(model: mujoco.MjModel,
                                       warp_sim: MujocoWarpSimulator) -> None:
    """The same references, actions and states give the same observations and rewards."""
    ckpt = tiny_checkpoint()
    buffer = tiny_buffer(ckpt)
    cfg = env_config(num_envs=N, decimation=DECIMATION)
    dr = dataclasses.replace(cfg.domain_rand, observation_noise=False, push_interval_s=0.0)
    cfg = dataclasses.replace(cfg, domain_rand=dr)
    envs = [TrackingEnv(cfg, ckpt, buffer, seed=4),
            TrackingEnv(cfg, ckpt, buffer, seed=4, simulator=warp_sim)]
    g = torch.Generator().manual_seed(0)
    for k in range(10):
        action = 0.3 * torch.randn(N, 18, generator=g)
        (obs_c, rew_c, done_c, _), (obs_w, rew_w, done_w, _) = (e.step(action) for e in envs)
        assert torch.equal(done_c, done_w), f"step {k}"
        for group in ("policy", "critic"):
            torch.testing.assert_close(obs_w[group], obs_c[group], rtol=0, atol=2e-3,
                                       msg=lambda m, k=k, g=group: f"{g} after {k}: {m}")
        torch.testing.assert_close(rew_w, rew_c, rtol=0, atol=1e-4)
    envs[0].close()
