"""A policy's rollout beside its reference: the stick figure's bodies and bones, the
rollout against the evaluation's own, and ``bmi view policy`` end to end."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from PIL import Image

from bmi.cli import main
from bmi.config import EvaluateConfig, PretrainConfig, from_dict
from bmi.eval.beside import body_skeleton, policy_rollout
from bmi.eval.evaluation import evaluation_env
from bmi.eval.rollout import run_episodes
from bmi.latent.buffer import pick_rows
from bmi.motion import layout
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.ppo import make_ppo
from bmi.robot.kinematics import default_joint_pos, load_model
from tests.conftest import profile
from tests.env.conftest import env_config, tiny_buffer, tiny_checkpoint, write_latent_files


def _pose(x: float, y: float, z: float) -> np.ndarray:
    q = np.zeros(25)
    q[:3], q[3], q[7:] = (x, y, z), 1.0, default_joint_pos()
    return q


def test_the_reference_stands_beside_the_robot_with_a_bone_per_body() -> None:
    model = load_model()
    reference = np.stack([_pose(5.0, -2.0, 0.6), _pose(5.5, -2.0, 0.7)])
    robot = np.stack([_pose(0.0, 0.0, 0.6), _pose(0.1, 0.2, 0.3)])
    points, bones = body_skeleton(model, reference, robot, beside=np.array([0.0, 1.0, 0.0]))
    assert points.shape == (2, model.nbody - 1, 3)
    # the base body stands 1 m to the robot's left (+y), at the reference's own height
    np.testing.assert_allclose(points[:, 0], [[0.0, 1.0, 0.6], [0.1, 1.2, 0.7]], atol=1e-12)
    # every other body keeps its place relative to the reference's base
    data = mujoco.MjData(model)
    data.qpos[:] = reference[1]
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(points[1] - points[1, 0], data.xpos[1:] - data.xpos[1],
                               atol=1e-12)
    # one bone per body below the base, each to its parent
    assert bones.shape == (model.nbody - 2, 2)
    for child, parent in bones:
        assert model.body_parentid[child + 1] == parent + 1
    with pytest.raises(ValueError, match=r"reference \(2, 25\) and robot \(1, 25\) must both "
                                         r"be \(T, 25\)"):
        body_skeleton(model, reference, robot[:1])


def _evaluate_section() -> dict:
    return profile("smoke")["evaluate"] | {"episode_length_s": 0.2}  # 10 policy steps


def _policy(tmp_path: Path) -> Path:
    """An untrained policy checkpoint of the smoke profile's networks on the tiny model."""
    from bmi.env.tracking_env import TrackingEnv

    ckpt = tiny_checkpoint()
    pre = from_dict(PretrainConfig, profile("smoke")["pretrain"], "pretrain")
    env = TrackingEnv(env_config(), ckpt, tiny_buffer(ckpt), seed=0)
    alg = make_ppo(env, pre, "cpu")
    path = tmp_path / "policy.pt"
    ckpt_io.save_policy(path, alg, 1, [], "f" * 64, {}, env.learning_state())
    env.close()
    return path


def test_the_rollout_is_the_evaluations_episode_and_its_reference(tmp_path: Path) -> None:
    ckpt, path = tiny_checkpoint(), _policy(tmp_path)
    buffer = tiny_buffer(ckpt)
    cfg = from_dict(EvaluateConfig, _evaluate_section(), "evaluate")
    pre = from_dict(PretrainConfig, profile("smoke")["pretrain"], "pretrain")
    data = ckpt_io.load_policy(path)
    r = policy_rollout(env_config(), cfg, pre, ckpt, buffer, data, path, "jog", episode=1)
    row = pick_rows(buffer, "jog", cfg.episodes_per_motion)[1]
    env, policy = evaluation_env(env_config(), cfg, pre, ckpt, buffer, data, path, 1)
    ep = run_episodes(env, policy, [row], ["jog"], 0.0)[0]
    env.close()
    assert (r.motion, r.row, r.fell, r.dt) == ("jog", row, ep.fell, ep.arrays.dt)
    np.testing.assert_allclose(r.qpos, ep.arrays.qpos)
    assert r.reference.shape == r.qpos.shape
    # the reference's joints are the decoded targets' own
    np.testing.assert_allclose(r.reference[:, 7:], ep.arrays.target[:, layout.JOINT_POS],
                               atol=1e-6)


def test_cli_view_policy_writes_the_rollout_and_refuses_bad_choices(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    files = write_latent_files(tmp_path)
    folder = tmp_path / "pretrain"
    folder.mkdir()
    _policy(folder)
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump(profile("smoke") | {"evaluate": _evaluate_section()}))
    common = ["view", "policy", str(folder), "--model", str(files["model"]), "--buffer",
              str(files["buffer"]), "--params", str(params), "--headless"]
    out = tmp_path / "jog.gif"
    with pytest.raises(SystemExit) as done:
        main([*common, "--motion", "jog", "--every", "5", "--out", str(out)])
    assert done.value.code == 0
    said = capsys.readouterr().out
    assert f"{folder / 'policy.pt'}: jog, buffer row " in said
    assert f"wrote {out}" in said or "skipped: no OpenGL" in said
    first = tmp_path / "first.gif"
    with pytest.raises(SystemExit) as done:  # 0.06 s of the 0.2-s episode: 3 frames
        main([*common, "--motion", "run", "--every", "1", "--seconds", "0.06", "--out",
              str(first)])
    assert done.value.code == 0
    if f"wrote {first}" in capsys.readouterr().out:
        assert Image.open(first).n_frames == 3
    with pytest.raises(SystemExit) as done:
        main([*common, "--motion", "kick"])
    assert done.value.code == 2
    assert capsys.readouterr().err.strip() == (
        f"error: {files['buffer']}: no motion 'kick' (it has run, jog)")
    with pytest.raises(SystemExit) as done:
        main([*common, "--episode", "99"])
    assert done.value.code == 2
    assert "--episode must be in [0, " in capsys.readouterr().err
