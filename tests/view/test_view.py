"""Kinematic replay: poses from latent states, dataset motions, headless files, no-GL skip."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch
from PIL import Image

from bmi.cli import main
from bmi.motion import layout
from bmi.motion.state import robot_state
from bmi.robot.kinematics import default_joint_pos, load_model, lowest_foot_point
from bmi.view import frames, show


def _states(steps: int, vx: float = 1.0, pitch: float = 0.1) -> torch.Tensor:
    s = torch.zeros(steps, layout.STATE_DIM, dtype=torch.float64)
    s[:, 0] = vx
    s[:, layout.GRAVITY] = torch.tensor([math.sin(pitch), 0.0, -math.cos(pitch)])
    s[:, layout.JOINT_POS] = torch.from_numpy(default_joint_pos())
    return s


def test_states_to_qpos_keeps_joints_tilt_and_feet_on_floor() -> None:
    model = load_model()
    states = _states(5)
    qpos = frames.states_to_qpos(model, states, dt=0.02)
    assert qpos.shape == (5, model.nq)
    back = robot_state(torch.from_numpy(qpos), torch.zeros(5, model.nv, dtype=torch.float64))
    torch.testing.assert_close(back[:, layout.GRAVITY], states[:, layout.GRAVITY])
    torch.testing.assert_close(back[:, layout.JOINT_POS], states[:, layout.JOINT_POS])
    data = mujoco.MjData(model)
    for pose in qpos:
        data.qpos[:] = pose
        mujoco.mj_kinematics(model, data)
        assert lowest_foot_point(model, data) == pytest.approx(0.0, abs=1e-9)
    # 1 m/s along the pitched base x axis: cos(0.1) * 0.02 m per frame, forward
    np.testing.assert_allclose(np.diff(qpos[:, 0]), math.cos(0.1) * 0.02, rtol=1e-9)
    np.testing.assert_allclose(qpos[:, 1], 0.0, atol=1e-12)


def test_motion_qpos_reads_the_dataset(real_dataset: Path) -> None:
    from bmi.data.motion_file import MotionChecks

    qpos = frames.motion_qpos(real_dataset, "jump", 3, MotionChecks(0.2, 1.5, 1e-3))
    assert qpos.shape == (240, 25)
    np.testing.assert_allclose(np.linalg.norm(qpos[:, 3:7], axis=1), 1.0, atol=1e-5)


def test_headless_replay_writes_gif_and_strip(tmp_path: Path) -> None:
    qpos = frames.states_to_qpos(load_model(), _states(6), dt=0.02)
    written, message = show.headless(qpos, 50.0, tmp_path / "walk.gif", every=2)
    if not written:  # no GL library on this machine: the skip message is the behaviour
        assert message.startswith("skipped: no OpenGL backend")
        pytest.skip(message)
    gif = Image.open(tmp_path / "walk.gif")
    assert gif.n_frames == 3 and gif.size == (320, 240)
    strip = Image.open(tmp_path / "walk.png")
    assert strip.size == (3 * 320, 240)
    assert np.asarray(strip.convert("L")).std() > 5  # a picture, not a blank frame


def test_no_gl_backend_is_skipped_with_a_message(tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MUJOCO_GL", "osmesa-not-a-backend")
    qpos = frames.states_to_qpos(load_model(), _states(2), dt=0.02)
    written, message = show.headless(qpos, 50.0, tmp_path / "x.gif")
    assert not written and not (tmp_path / "x.gif").exists()
    assert message.startswith("skipped: no OpenGL backend could be loaded")
    assert "libegl1 libegl-mesa0" in message and "libosmesa6" in message


def test_cli_view_motion_headless(real_dataset: Path, tmp_path: Path,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run.gif"
    with pytest.raises(SystemExit) as done:
        main(["view", "motion", "run", "--dataset", str(real_dataset), "--headless",
              "--every", "40", "--out", str(out)])
    assert done.value.code == 0
    said = capsys.readouterr().out
    assert f"wrote {out}" in said or said.startswith("skipped: no OpenGL")
    with pytest.raises(SystemExit) as done:
        main(["view", "motion", "walk_on_hands", "--dataset", str(real_dataset), "--headless"])
    assert done.value.code == 2
    assert "motion_data_walk_on_hands.pt" in capsys.readouterr().err


def test_cli_lists_trained_and_unseen_motions_apart(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    from bmi.latent.buffer import LatentBuffer
    from tests.env.conftest import tiny_buffer, tiny_checkpoint

    ckpt = tiny_checkpoint()
    tiny_buffer(ckpt).save(tmp_path / "buffer.pt")  # run, jog
    g = tiny_buffer(ckpt, rows=6, seed=1)
    LatentBuffer(g.params, torch.arange(6) % 2, g.trajectory, g.start_frame,
                 ["mocap_kick", "mocap_cartwheel"], g.model_sha256,
                 g.encoder_digest).save(tmp_path / "unseen.pt")
    with pytest.raises(SystemExit) as done:
        main(["view", "motions", "--buffer", str(tmp_path / "buffer.pt")])
    assert done.value.code == 0
    assert capsys.readouterr().out.splitlines() == ["trained (2): run, jog",
                                                    "unseen (2): mocap_kick, mocap_cartwheel"]
    with pytest.raises(SystemExit) as done:
        main(["view", "latent", "--motion", "backflip", "--buffer", str(tmp_path / "buffer.pt"),
              "--headless"])
    assert done.value.code == 2
    assert capsys.readouterr().err.strip() == (
        "error: no motion 'backflip' in the latent buffers (trained (2): run, jog; "
        "unseen (2): mocap_kick, mocap_cartwheel)")
    group, buffer, rows = frames.find_motion(
        {"trained": LatentBuffer.load(tmp_path / "buffer.pt"),
         "unseen": LatentBuffer.load(tmp_path / "unseen.pt")}, "mocap_cartwheel")
    assert group == "unseen" and rows.tolist() == [1, 3, 5]
    assert buffer.motion_names == ["mocap_kick", "mocap_cartwheel"]
