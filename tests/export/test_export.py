"""bmi export / bmi play: ONNX against torch, the metadata, the torch-free loop, bad files."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import onnxruntime as ort
import pytest
import torch
import yaml
from mcap.reader import make_reader
from tensordict import TensorDict

from bmi.config import EnvConfig, PretrainConfig, load_section
from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.eval.mcap_log import TOPICS
from bmi.export.controller import ExportedController
from bmi.export.exporter import FILES, METADATA_KEYS, export
from bmi.export.sim_to_sim import ACTION_TOLERANCE, sim_to_sim
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model
from bmi.latent.model import LatentParams
from bmi.latent.sequence import decode_frames, decode_targets
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.ppo import make_ppo
from tests.conftest import ROOT, profile
from tests.env.conftest import write_latent_files

ENV = {**os.environ, "PYTHONPATH": str(ROOT), "DVC_NO_ANALYTICS": "1"}


def _train_and_export(tmp: Path, target_frame: int | None = None,
                      **env: object) -> dict[str, Path]:
    """A tiny latent model, its buffer and a policy pretrained on them for 2 iterations,
    as the pipeline writes them, and their export; ``env``: params of the env section."""
    files = write_latent_files(tmp, target_frame)
    data = profile("smoke")
    data["env"].update(env)
    if target_frame is not None:
        data["train_latent"]["model"]["target_frame"] = target_frame
    data["pretrain"]["iterations"] = 2
    data["evaluate"]["episodes_per_motion"] = 2
    data["evaluate"]["episode_length_s"] = 1.0
    (tmp / "params.yaml").write_text(yaml.safe_dump(data))
    subprocess.run([sys.executable, str(ROOT / "pipeline/pretrain.py"), "--params",
                    "params.yaml", "--model", "model.pt", "--buffer", "buffer.pt",
                    "--variant", "scae", "--out", "pre", "--checkpoints", "ckpt"],
                   cwd=tmp, env=ENV, check=True, capture_output=True)
    paths = {"params": tmp / "params.yaml", "policy": tmp / "pre/policy.pt", **files,
             "out": tmp / "exported"}
    export(paths["policy"], paths["model"], paths["buffer"], paths["params"], paths["out"])
    return paths


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The paper's modes: PD targets around the default pose, no reference frames."""
    return _train_and_export(tmp_path_factory.mktemp("export"))


@pytest.fixture(scope="module")
def levers(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """PD targets around the reference, the target and the frame 2 on observed."""
    env = profile("smoke")["env"]
    env["observation"]["reference_frames"] = [0, 2]
    return _train_and_export(tmp_path_factory.mktemp("levers"), target_frame=25,
                             action_offset="reference", observation=env["observation"])


def test_the_export_folder_holds_its_files_and_metadata(trained: dict[str, Path]) -> None:
    out = trained["out"]
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES)
    meta = json.loads((out / "metadata.json").read_text())
    assert set(meta) >= set(METADATA_KEYS) and meta["format"] == "bmi.export/2"
    assert meta["action"]["offset"] == "default" and meta["observation"]["reference_frames"] == []
    env = TrackingEnv(load_section(EnvConfig, trained["params"], "env"),
                      load_latent_model(trained["model"]), LatentBuffer.load(trained["buffer"]),
                      seed=0)
    try:  # the observation layout is the environment's, entry for entry
        assert meta["observation"]["layout"] == [[k, s.start, s.stop]
                                                 for k, s in env.obs_layout.items()]
        assert meta["policy"]["obs_dim"] == env.num_obs == 103
        assert meta["robot"]["control_dt"] == pytest.approx(env.dt)
        assert meta["robot"]["default_joint_pos"] == env.default_joint_pos.tolist()
        assert meta["observation"]["theta_mean"] == pytest.approx(
            env.references.theta_mean.tolist())
    finally:
        env.close()
    assert meta["robot"]["kp"][:2] == [30.0, 30.0] and meta["robot"]["kd"][0] == 5.0
    assert meta["sources"]["policy"]["sha256"] == hashlib.sha256(
        trained["policy"].read_bytes()).hexdigest()
    with np.load(out / "motions.npz") as npz:
        assert list(npz["motion_names"]) == ["run", "jog"] and npz["phase"].shape == (64, 8)


def test_onnx_policy_and_motion_generator_equal_torch(trained: dict[str, Path]) -> None:
    out, g = trained["out"], torch.Generator().manual_seed(1)
    latent = load_latent_model(trained["model"])
    buffer = LatentBuffer.load(trained["buffer"])
    env = TrackingEnv(load_section(EnvConfig, trained["params"], "env"), latent, buffer, 0)
    alg = make_ppo(env, load_section(PretrainConfig, trained["params"], "pretrain"), "cpu")
    ckpt_io.restore(alg, ckpt_io.load_policy(trained["policy"]), trained["policy"],
                    optimizer=False)
    actor = alg.get_policy().eval()
    policy = ort.InferenceSession(str(out / "policy.onnx"))
    motion = ort.InferenceSession(str(out / "motion.onnx"))
    for _ in range(5):
        obs = torch.randn(1, env.num_obs, generator=g) * 2
        with torch.inference_mode():
            expected = actor(TensorDict({"policy": obs}, batch_size=[1])).numpy()
        got = policy.run(None, {"obs": obs.numpy()})[0]
        np.testing.assert_allclose(got, expected, atol=1e-5)
        p = LatentParams(torch.rand(1, 8, generator=g) - 0.5, torch.rand(1, 8, generator=g) * 3,
                         torch.rand(1, 8, generator=g), torch.randn(1, 8, generator=g))
        target, nxt = motion.run(None, {k: v.numpy() for k, v in p._asdict().items()})
        np.testing.assert_allclose(target, decode_targets(latent, p).numpy(), atol=1e-5)
        expected_phase = torch.remainder(p.phase + p.frequency * env.dt + 0.5, 1.0) - 0.5
        np.testing.assert_array_equal(nxt, expected_phase.numpy())  # to the bit
    env.close()


@pytest.mark.parametrize("which", ["trained", "levers"])
def test_the_torch_free_loop_matches_the_evaluation_env(which: str,
                                                        request: pytest.FixtureRequest) -> None:
    trained = request.getfixturevalue(which)
    result = sim_to_sim(trained["out"], trained["policy"], trained["model"], trained["buffer"],
                        trained["params"], "run", steps=50)
    assert result["episodes"] == 2 and result["steps_compared"] >= 2
    assert result["max_action_diff_same_state"] <= ACTION_TOLERANCE
    assert result["max_target_diff_same_phase"] <= 1e-5
    assert result["same_falls"] and result["passed"]


def test_the_reference_modes_are_exported(levers: dict[str, Path]) -> None:
    meta = json.loads((levers["out"] / "metadata.json").read_text())
    assert meta["action"]["offset"] == "reference"
    assert meta["observation"]["reference_frames"] == [0, 2]
    assert meta["policy"]["obs_dim"] == 103 + 2 * 27
    assert meta["motion"]["outputs"] == ["target", "next_phase", "reference"]
    latent, motion = load_latent_model(levers["model"]), ort.InferenceSession(
        str(levers["out"] / "motion.onnx"))
    g = torch.Generator().manual_seed(2)
    p = LatentParams(torch.rand(1, 8, generator=g) - 0.5, torch.rand(1, 8, generator=g) * 3,
                     torch.rand(1, 8, generator=g), torch.randn(1, 8, generator=g))
    target, _, frames = motion.run(None, {k: v.numpy() for k, v in p._asdict().items()})
    expected = decode_frames(latent, p, (0, 2))
    np.testing.assert_allclose(target, expected[:, 0].numpy(), atol=1e-5)
    np.testing.assert_allclose(frames, expected[:, 1:].numpy(), atol=1e-5)


@pytest.mark.parametrize(("key", "value", "message"), [
    ("action", {"offset": "mirror"}, "action offset 'mirror' is unknown to this controller; "
                                     "it knows: default, reference"),
    ("observation", {"layout": [["lin_vel", 0, 3], ["height_map", 3, 90]]},
     "observation entry 'height_map' is unknown to this controller")])
def test_an_unknown_mode_is_refused_in_one_line(trained: dict[str, Path], tmp_path: Path,
                                                key: str, value: dict, message: str) -> None:
    folder = tmp_path / "copy"
    shutil.copytree(trained["out"], folder)
    meta = json.loads((folder / "metadata.json").read_text())
    meta[key] |= value
    (folder / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(BmiError, match=message) as err:
        ExportedController(folder)
    assert "\n" not in str(err.value) and "metadata.json" in str(err.value)


_NO_TORCH = """
import sys
sys.modules["torch"] = None  # any import of torch now raises ImportError
from bmi.cli import main
main(["play", "--onnx", sys.argv[1], "--motion", "jog", "--episodes", "2", "--seconds", "0.5",
      "--mcap", sys.argv[2]])
"""


def test_bmi_play_runs_without_torch(trained: dict[str, Path], tmp_path: Path) -> None:
    mcap = tmp_path / "jog.mcap"
    proc = subprocess.run([sys.executable, "-c", _NO_TORCH, str(trained["out"]), str(mcap)],
                          env=ENV, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 4 and lines[2].startswith("jog: survival ")
    assert "over 2 episodes" in lines[2] and lines[3].startswith(f"{mcap}: the episode of row")
    with open(mcap, "rb") as f:  # the evaluation's topics but the reward, one message a step
        reader = make_reader(f, validate_crcs=True)
        topics = [c.topic for c in reader.get_summary().channels.values()]
        counts = {t: 0 for t in topics}
        for _, channel, _ in reader.iter_messages():
            counts[channel.topic] += 1
    assert set(topics) == set(TOPICS) - {"/reward"}
    steps = counts["/robot/state"]
    assert 1 <= steps <= 25 and counts["/tf"] == steps and counts["/scene"] == 1


def test_an_unknown_motion_names_the_exports_motions(trained: dict[str, Path]) -> None:
    controller = ExportedController(trained["out"])
    with pytest.raises(BmiError, match="no motion 'kick' in this export; its motions: run, jog"):
        controller.rows("kick", 1)
    controller.close()


@pytest.mark.parametrize(("name", "damage", "message"), [
    ("motion.onnx", "delete", "motion.onnx: missing"),
    ("policy.onnx", "truncate", "policy.onnx: not a readable ONNX model"),
    ("metadata.json", "truncate", "metadata.json: not JSON"),
    ("motions.npz", "truncate", "motions.npz: cannot read the references"),
])
def test_a_broken_or_missing_file_is_named_in_one_line(trained: dict[str, Path], tmp_path: Path,
                                                       name: str, damage: str,
                                                       message: str) -> None:
    folder = tmp_path / "exp"
    shutil.copytree(trained["out"], folder)
    if damage == "delete":
        (folder / name).unlink()
    else:
        data = (folder / name).read_bytes()
        (folder / name).write_bytes(data[: len(data) // 3])
    proc = subprocess.run([sys.executable, "-m", "bmi.cli", "play", "--onnx", str(folder),
                           "--motion", "run"], env=ENV, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("error: ") and message in line and str(folder) in line


def test_export_of_a_folder_without_a_policy_is_one_line(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "bmi.cli", "export", str(tmp_path),
                           "--out", str(tmp_path / "out")], env=ENV, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip() == (f"error: {tmp_path / 'policy.pt'}: missing (POLICY_DIR is a "
                                   "pretrain or finetune output folder, e.g. "
                                   "artifacts/pretrain/scae)")
    assert not (tmp_path / "out").exists()
