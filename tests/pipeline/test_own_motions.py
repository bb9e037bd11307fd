"""A clip and a motion file of one's own join the smoke DAG by params alone
(docs/own_motions.md), and editing one reruns what it touches."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
import torch
import yaml

from bmi.data.synthetic import write_synthetic_dataset
from tests.conftest import profile_text, shared_input
from tests.pipeline.test_dag import _sh, copy_repository
from tests.retarget.conftest import SHARED_MOCAP

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("own_motions")]


def test_an_own_clip_and_an_own_file_are_trained_and_evaluated(tmp_path: Path) -> None:
    mocap = shared_input("BMI_MOCAP_SOURCE", SHARED_MOCAP, "humanoid3d_jog.txt",
                         "the DeepMimic clips")
    repo = copy_repository(tmp_path / "repo")
    clips, extra = repo / "data/raw/clips", repo / "data/raw/extra"
    shutil.copy(mocap / "humanoid3d_jog.txt", clips / "humanoid3d_hop.txt")
    shutil.copy(mocap / "character_humanoid3d.txt", clips / "character.txt")
    write_synthetic_dataset(tmp_path / "synthetic", trajectories=1, steps=80, seed=5)
    shutil.copy(tmp_path / "synthetic/motion_data_stride.pt", extra / "motion_data_mine.pt")
    params = yaml.safe_load(profile_text("smoke"))
    params["retarget"]["extra_clips"] = [{"name": "hop",
                                          "file": "data/raw/clips/humanoid3d_hop.txt",
                                          "character": "data/raw/clips/character.txt"}]
    params["prepare"]["retargeted"] = "train"
    params["prepare"]["extra_sources"] = [{"name": "mine",
                                           "path": "data/raw/extra/motion_data_mine.pt",
                                           "use": "train"}]
    (repo / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    _sh(repo, "git", "init", "-q")
    _sh(repo, "git", "add", "-A")
    _sh(repo, "git", "commit", "-qm", "own motions")
    _sh(repo, "dvc", "repro", "evaluate@scae")
    manifest = json.loads((repo / "artifacts/retarget/manifest.json").read_text())
    assert [m["name"] for m in manifest["motions"]] == ["mocap_hop"]
    table = pd.read_csv(repo / "artifacts/evaluate/scae/csv/per_motion.csv")
    assert {"mocap_hop", "mine"} <= set(table["motion"]) and len(table) == 15
    # editing one's own file reruns prepare and what follows it, not the retargeting
    motion = torch.load(extra / "motion_data_mine.pt", weights_only=True)
    torch.save(motion * 1.0001, extra / "motion_data_mine.pt")
    status = json.loads(_sh(repo, "dvc", "status", "--json").stdout)
    assert "prepare" in status and "retarget" not in status
