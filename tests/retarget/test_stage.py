"""The fetch_mocap and retarget stages, prepare with retargeted motions, ``bmi retarget``."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from bmi.config import PrepareConfig, from_dict
from bmi.data.motion_file import validate_motion
from bmi.data.prepare import checks_from, prepare, split_params
from bmi.data.prepared_dataset import PreparedDataset, write_prepared
from bmi.data.synthetic import write_synthetic_dataset
from bmi.errors import BmiError
from bmi.io import save_tensors, write_json
from bmi.retarget.fetch import CHARACTER_FILE, PINNED, fetch_mocap
from tests.conftest import ROOT, profile


def _stage(script: str, cwd: Path, args: list[str], env: dict | None = None,
           params: dict | None = None) -> subprocess.CompletedProcess:
    (cwd / "params.yaml").write_text(yaml.safe_dump(params or profile("cpu")))
    return subprocess.run([sys.executable, str(ROOT / "pipeline" / script), *args],
                          capture_output=True, text=True, cwd=cwd,
                          env={**os.environ, "PYTHONPATH": str(ROOT), **(env or {})})


def test_fetch_from_a_local_copy_ignores_whitespace(tmp_path: Path, shared_mocap: Path) -> None:
    src = tmp_path / "src"
    shutil.copytree(shared_mocap, src)
    with open(src / "humanoid3d_run.txt", "a") as f:
        f.write("\n\n\n")  # the upstream files end so; the content is the same
    sums = fetch_mocap(tmp_path / "out", "master", 5.0, source=str(src))
    assert set(sums) == set(PINNED)
    assert sorted(p.name for p in (tmp_path / "out").glob("*.txt")) == sorted(PINNED)


def test_fetch_mismatch_and_missing_file_write_nothing(tmp_path: Path,
                                                       shared_mocap: Path) -> None:
    src = tmp_path / "src"
    shutil.copytree(shared_mocap, src)
    doc = json.loads((src / "humanoid3d_kick.txt").read_text())
    doc["Frames"][3][5] += 0.01  # one number of one frame
    (src / "humanoid3d_kick.txt").write_text(json.dumps(doc))
    proc = _stage("fetch_mocap.py", tmp_path, ["--out", "out"], {"BMI_MOCAP_SOURCE": str(src)})
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "humanoid3d_kick.txt: checksum mismatch: expected content sha256 76132e" in proc.stderr
    assert not (tmp_path / "out").exists() and not list(tmp_path.glob(".out*"))
    (src / "humanoid3d_kick.txt").unlink()
    with pytest.raises(BmiError, match=r"BMI_MOCAP_SOURCE=.*: humanoid3d_kick.txt not found"):
        fetch_mocap(tmp_path / "out", "master", 5.0, source=str(src))


def _manifest(folder: Path, motions: dict[str, torch.Tensor]) -> Path:
    entries = []
    for name, x in motions.items():
        (folder / "motions").mkdir(parents=True, exist_ok=True)
        save_tensors(folder / "motions" / f"motion_data_{name}.pt", x)
        entries.append({"name": name, "file": f"motions/motion_data_{name}.pt"})
    write_json(folder / "manifest.json", {"motions": entries})
    return folder


def test_the_retargeted_switch_decides_what_trains_and_what_is_only_evaluated(
        tmp_path: Path, smoke_params: dict) -> None:
    write_synthetic_dataset(tmp_path / "raw", trajectories=2, steps=80, seed=1)
    mine = torch.load(tmp_path / "raw" / "motion_data_kick.pt", weights_only=True)
    folder = _manifest(tmp_path / "rt", {"mocap_run": mine[:1]})
    dataset = list(smoke_params["prepare"]["motions"])
    cfg = from_dict(PrepareConfig, smoke_params["prepare"], "prepare")
    assert cfg.retargeted == "unseen"  # every profile's default
    splits = prepare(cfg, tmp_path / "raw", folder)
    assert splits.train.motion_names == dataset and len(dataset) == 13
    assert splits.unseen.motion_names == ["mocap_run"]
    assert (splits.unseen.frames.motion == "mocap_run").sum() == 80
    assert set(splits.unseen.frames.motion_id) == {0}  # its own labels
    # normalised with the training motions' statistics alone
    alone = prepare(cfg, tmp_path / "raw").train
    np.testing.assert_array_equal(splits.train.mean, alone.mean)
    np.testing.assert_array_equal(splits.unseen.std, alone.std)
    np.testing.assert_array_equal(splits.train.full, alone.full)

    train = dataclasses.replace(cfg, retargeted="train")
    splits = prepare(train, tmp_path / "raw", folder)
    assert splits.train.motion_names == [*dataset, "mocap_run"]
    assert splits.unseen.motion_names == [] and splits.unseen.full.shape == (0, 52)
    assert not np.array_equal(splits.train.mean, alone.mean)  # the clip is trained on

    # what each split records of its making: the training split's is the same with the
    # clips unseen or left out (its DVC hash does not move), the unseen split's is not
    unseen_splits = prepare(cfg, tmp_path / "raw", folder)
    (folder / "manifest.json").write_text('{"motions": {"a": 1}}')
    none = dataclasses.replace(cfg, retargeted="none")
    splits = prepare(none, tmp_path / "raw", folder)  # the manifest is not even read
    assert splits.train.motion_names == dataset and splits.unseen.motion_names == []
    assert split_params(none, splits.train) == split_params(cfg, unseen_splits.train)
    assert split_params(cfg, unseen_splits.unseen)["motions"] == ["mocap_run"]
    assert split_params(none, splits.unseen)["motions"] == []
    assert "retargeted" not in split_params(cfg, splits.train)["prepare"]
    with pytest.raises(BmiError, match=r"rt/manifest.json: not a retarget manifest"):
        prepare(cfg, tmp_path / "raw", folder)


def test_an_empty_unseen_split_is_written_and_read_back(tmp_path: Path,
                                                        smoke_params: dict) -> None:
    write_synthetic_dataset(tmp_path / "raw", trajectories=2, steps=60, seed=1)
    cfg = from_dict(PrepareConfig, smoke_params["prepare"], "prepare")
    unseen = prepare(cfg, tmp_path / "raw").unseen
    write_prepared(tmp_path / "unseen", unseen)
    again = PreparedDataset.load(tmp_path / "unseen")
    assert again.motion_names == [] and again.full.shape == (0, 52) and again.segments() == []
    np.testing.assert_array_equal(again.mean, unseen.mean)


def test_a_clip_named_like_a_dataset_motion_is_an_error_naming_both(
        tmp_path: Path, smoke_params: dict) -> None:
    write_synthetic_dataset(tmp_path / "raw", trajectories=2, steps=60, seed=1)
    mine = torch.load(tmp_path / "raw" / "motion_data_run.pt", weights_only=True)
    folder = _manifest(tmp_path / "rt", {"run": mine})
    for use in ("unseen", "train"):
        cfg = from_dict(PrepareConfig, smoke_params["prepare"] | {"retargeted": use},
                        "prepare")
        with pytest.raises(BmiError, match=r"motion name 'run' is used twice, by "
                           r".*raw/motion_data_run.pt and .*rt/motions/motion_data_run.pt"):
            prepare(cfg, tmp_path / "raw", folder)


@pytest.mark.slow
def test_stage_on_the_shared_clips(tmp_path: Path, shared_mocap: Path,
                                   real_dataset: Path) -> None:
    """The acceptance's plausibility on every frame of every shared clip; the output
    passes prepare's checks; validation.json holds the distances to FLD's versions."""
    own = tmp_path / "data/raw/clips"  # and one clip of one's own, under another name
    own.mkdir(parents=True)
    shutil.copy(shared_mocap / "humanoid3d_jog.txt", own / "humanoid3d_my_jog.txt")
    shutil.copy(shared_mocap / CHARACTER_FILE, own / "my_character.txt")
    params = profile("cpu")
    params["retarget"]["extra_clips"] = [{"name": "hop", "file": str(own.relative_to(
        tmp_path) / "humanoid3d_my_jog.txt"), "character": "data/raw/clips/my_character.txt"}]
    proc = _stage("retarget.py", tmp_path, ["--mocap", str(shared_mocap), "--dataset",
                                             str(real_dataset), "--out", "out"],
                  params=params)
    assert proc.returncode == 0, proc.stderr
    assert "every frame plausible" in proc.stdout
    out = tmp_path / "out"
    manifest = json.loads((out / "manifest.json").read_text())["motions"]
    clips = profile("cpu")["retarget"]["clips"]
    assert [e["name"] for e in manifest] == [f"mocap_{c}" for c in [*clips, "hop"]]
    mine, fetched = (torch.load(out / e["file"], weights_only=True)
                     for e in (manifest[-1], manifest[clips.index("jog")]))
    assert torch.equal(mine, fetched)  # the same clip, retargeted alike under its own name
    checks = checks_from(from_dict(PrepareConfig, profile("cpu")["prepare"], "prepare"))
    for entry in manifest:
        x = torch.load(out / entry["file"], weights_only=True)
        assert x.shape == (10, 240, 52) and x.dtype == torch.float32
        validate_motion(x, out / entry["file"], checks)
    report = json.loads((out / "validation.json").read_text())
    for clip, p in report["plausibility"].items():
        assert abs(p["lowest_sole_p10_m"]) <= 0.01, clip
        assert p["lowest_sole_min_m"] >= -0.01, clip
        assert p["joint_range_excess_rad"] <= 1e-9, clip
        assert p["stance_slide_max_m"] < 0.01, clip
        assert p["base_lin_vel_vs_differences_max"] < 1e-3, clip
        assert p["ok"], clip
    assert set(report["versus_fld"]) == {"run", "jog", "jump", "kick", "spinkick"}
    run = report["versus_fld"]["run"]
    # the legs follow FLD's run closely (measured: every leg joint within 0.02 rad)
    legs = [v for k, v in run["distance"]["joint_mean_abs_diff"].items()
            if "hip" in k or "knee" in k or "ankle" in k]
    assert max(legs) < 0.15
    assert (out / "figures" / "kick.png").stat().st_size > 10_000


def _extra(tmp_path: Path, shared_mocap: Path, clip: str | None = None,
           character: str | None = None) -> Path:
    """A repository folder with one clip of its own and its character file under
    data/raw/clips/ (``clip``/``character``: their text instead of the shared ones)."""
    own = tmp_path / "data/raw/clips"
    own.mkdir(parents=True, exist_ok=True)
    (own / "humanoid3d_hop.txt").write_text(clip if clip is not None else
                                            (shared_mocap / "humanoid3d_jog.txt").read_text())
    (own / "character.txt").write_text(character if character is not None else
                                       (shared_mocap / CHARACTER_FILE).read_text())
    return tmp_path


def test_an_extra_clip_that_is_missing_malformed_or_of_another_character_is_one_line(
        tmp_path: Path, shared_mocap: Path) -> None:
    from bmi.config import RetargetConfig
    from bmi.retarget.run import retarget_all

    params = profile("cpu")["retarget"] | {"clips": [], "validate": {}, "extra_clips": [
        {"name": "hop", "file": "data/raw/clips/humanoid3d_hop.txt",
         "character": "data/raw/clips/character.txt"}]}
    cfg = from_dict(RetargetConfig, params, "retarget")
    folder = tmp_path / "missing"
    (folder / "data/raw/clips").mkdir(parents=True)
    shutil.copy(shared_mocap / CHARACTER_FILE, folder / "data/raw/clips/character.txt")
    with pytest.raises(BmiError) as err:
        retarget_all(cfg, shared_mocap, folder)
    assert str(err.value) == (f"{folder}/data/raw/clips/humanoid3d_hop.txt: clip 'hop' "
                              "(retarget.extra_clips) not found")
    root = _extra(tmp_path / "malformed", shared_mocap, clip='{"Loop": "wrap", "Frames": [')
    with pytest.raises(BmiError, match=r"humanoid3d_hop.txt: not a JSON clip file"):
        retarget_all(cfg, shared_mocap, root)
    doc = json.loads((shared_mocap / CHARACTER_FILE).read_text())
    for joint in doc["Skeleton"]["Joints"]:  # another character: its own joint names
        joint["Name"] = joint["Name"].replace("chest", "torso")
    root = _extra(tmp_path / "other", shared_mocap, character=json.dumps(doc))
    with pytest.raises(BmiError) as err:
        retarget_all(cfg, shared_mocap, root)
    assert str(err.value) == (f"{root}/data/raw/clips/character.txt: not a humanoid3d "
                              "character (retarget.extra_clips): it lacks the joints chest "
                              "that the retargeting reads")
    with pytest.raises(BmiError, match=r"params key 'retarget.extra_clips\[0\].file' "
                                       "'/tmp/x.txt' must lie under data/raw/clips/"):
        from_dict(RetargetConfig, params | {"extra_clips": [
            {"name": "hop", "file": "/tmp/x.txt", "character": "data/raw/clips/c.txt"}]},
            "retarget")


def _two_joint_clip(tmp_path: Path, shared_mocap: Path, edit: object = None) -> Path:
    doc = json.loads((shared_mocap / "humanoid3d_run.txt").read_text())
    if edit is not None:
        edit(doc["Frames"])  # type: ignore[operator]
    folder = tmp_path / "clips"
    folder.mkdir(exist_ok=True)
    shutil.copy(shared_mocap / CHARACTER_FILE, folder)
    (folder / "humanoid3d_mine.txt").write_text(json.dumps(doc))
    return folder / "humanoid3d_mine.txt"


def test_bmi_retarget_writes_a_checked_file(tmp_path: Path, shared_mocap: Path) -> None:
    clip = _two_joint_clip(tmp_path, shared_mocap)
    out = tmp_path / "mine.pt"
    proc = subprocess.run([sys.executable, "-m", "bmi.cli", "retarget", str(clip), "--out",
                           str(out)], capture_output=True, text=True, cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    assert "default profile's retarget section" in proc.stdout and "plausible" in proc.stdout
    x = torch.load(out, weights_only=True)
    assert x.shape == (10, 240, 52) and bool(torch.isfinite(x).all())
    np.testing.assert_allclose(x[..., 3:7].norm(dim=-1), 1.0, atol=1e-5)


@pytest.mark.parametrize(("edit", "message"), [
    (lambda f: f[3].pop(), r"humanoid3d_mine.txt: frame 3 has 43 numbers, expected 44"),
    (lambda f: f[5].__setitem__(20, float("nan")), r"humanoid3d_mine.txt: frame 5: non-finite"),
    (lambda f: f[7].__setitem__(slice(16, 20), [0, 0, 0, 0]),
     r"humanoid3d_mine.txt: frame 7: right_hip quaternion is zero"),
])
def test_bmi_retarget_rejects_a_bad_clip_and_writes_nothing(
        tmp_path: Path, shared_mocap: Path, edit: object, message: str) -> None:
    clip = _two_joint_clip(tmp_path, shared_mocap, edit)
    out = tmp_path / "mine.pt"
    proc = subprocess.run([sys.executable, "-m", "bmi.cli", "retarget", str(clip), "--out",
                           str(out)], capture_output=True, text=True, cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    import re
    assert re.search(message, proc.stderr), proc.stderr
    assert not out.exists() and not list(tmp_path.glob("*.pt*")) and \
        not list(tmp_path.glob(".mine*"))
