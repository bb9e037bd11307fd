from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch
import yaml

from bmi.cli import build_parser
from bmi.data.synthetic import write_synthetic_dataset
from bmi.profiles import DEFAULT_PARAMS, description
from tests.conftest import ROOT, profile_text
from tests.help_text import run_help


def _bmi(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bmi.cli", *args], cwd=cwd,
                          capture_output=True, text=True)


def test_profile_apply_writes_the_default_with_the_overrides(tmp_path: Path) -> None:
    shutil.copytree(ROOT / "profiles", tmp_path / "profiles")
    proc = _bmi(tmp_path, "profile", "apply", "smoke")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ("params.yaml <- default_params.yaml with profiles/smoke.yaml's "
                           "overrides\n")
    text = (tmp_path / "params.yaml").read_text()
    assert text == profile_text("smoke")
    params = yaml.safe_load(text)
    assert params["env"]["num_envs"] == 8 and params["retarget"]["validate"] == {}
    assert params["env"]["rewards"] == yaml.safe_load(DEFAULT_PARAMS.read_text())["env"]["rewards"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["params.yaml", "profiles"]
    assert _bmi(tmp_path, "profile", "apply", "cpu").returncode == 0
    assert (tmp_path / "params.yaml").read_bytes() == DEFAULT_PARAMS.read_bytes()
    listing = _bmi(tmp_path, "profile", "list").stdout
    names = {line.split()[0] for line in listing.splitlines() if not line.startswith(" ")}
    assert names == {"cpu", "long", "paper", "smoke"}


def test_profile_describe_lists_every_key_with_bounds_and_description(tmp_path: Path) -> None:
    proc = _bmi(tmp_path, "profile", "describe")
    assert proc.returncode == 0, proc.stderr
    lines = {line.split()[0]: line for line in proc.stdout.splitlines()}
    assert lines["train_latent.variants.<name>.beta"].endswith(
        "weight of the state-consistency loss (0: FLD) [>= 0]")
    assert "env.rewards.<name>.weight" in lines and "fetch.dataset" in lines


def test_profile_apply_rejects_unknown_and_invalid_profiles(tmp_path: Path) -> None:
    shutil.copytree(ROOT / "profiles", tmp_path / "profiles")
    proc = _bmi(tmp_path, "profile", "apply", "gpu")
    assert proc.returncode == 2
    assert "profiles/gpu.yaml: no such profile (available: cpu, long, paper, smoke)" in proc.stderr
    text = (tmp_path / "profiles/smoke.yaml").read_text().replace("horizon: 4", "horizon: -4")
    (tmp_path / "profiles/broken.yaml").write_text(text)
    proc = _bmi(tmp_path, "profile", "apply", "broken")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "params key 'train_latent.horizon' must be >= 0" in proc.stderr
    (tmp_path / "profiles/typo.yaml").write_text("env:\n  termination:\n    max_tilts: 1.2\n")
    proc = _bmi(tmp_path, "profile", "apply", "typo")
    assert proc.returncode == 2
    assert proc.stderr == ("error: profiles/typo.yaml: unknown params key "
                           "'env.termination.max_tilts' (not in default_params.yaml)\n")
    assert not (tmp_path / "params.yaml").exists()
    assert not list(tmp_path.glob("*.partial"))


def test_prepare_stage_on_a_bad_file_leaves_nothing(tmp_path: Path) -> None:
    raw = tmp_path / "raw"
    write_synthetic_dataset(raw, trajectories=1, steps=60, seed=0)
    motion = torch.load(raw / "motion_data_back.pt", weights_only=True)
    motion[0, 4, 3:7] = 0.0
    torch.save(motion, raw / "motion_data_back.pt")
    (tmp_path / "params.yaml").write_text(profile_text("smoke"))
    proc = subprocess.run(
        [sys.executable, str(ROOT / "pipeline/prepare.py"), "--dataset", "raw", "--out", "out",
         "--unseen-out", "unseen"],
        cwd=tmp_path, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 2
    assert proc.stderr == ("error: raw/motion_data_back.pt: base quaternion (columns 3:7) is "
                           "not unit length at trajectory 0, step 4: norm 0\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["params.yaml", "raw"]


def test_data_check_outside_a_checkout_uses_the_packaged_default(tmp_path: Path) -> None:
    assert DEFAULT_PARAMS.read_bytes() == (ROOT / "params.yaml").read_bytes()
    raw = tmp_path / "mine"
    write_synthetic_dataset(raw, trajectories=1, steps=60, seed=0)
    bad = torch.load(raw / "motion_data_back.pt", weights_only=True)
    bad[0, 4, 3:7] = 0.0
    torch.save(bad, raw / "motion_data_bad.pt")
    proc = _bmi(tmp_path, "data", "check", "mine/motion_data_run.pt", "mine/motion_data_bad.pt")
    assert proc.returncode == 1, proc.stderr
    assert proc.stdout.splitlines() == [
        f"no params.yaml here: using the default profile's thresholds ({DEFAULT_PARAMS})",
        "bad: mine/motion_data_bad.pt: base quaternion (columns 3:7) is not unit length at "
        "trajectory 0, step 4: norm 0",
        "1 of 2 motion files passed"]
    # a params.yaml in the folder (or --params) is used instead, without the note
    (tmp_path / "params.yaml").write_text(profile_text("smoke"))
    proc = _bmi(tmp_path, "data", "check", "mine/motion_data_run.pt")
    assert proc.returncode == 0 and proc.stdout == "1 of 1 motion files passed\n"


def _subcommands(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()
                 ) -> list[tuple[str, ...]]:
    """Every command path of ``parser``: (), ("profile",), ("view", "policy"), ..."""
    paths = [prefix]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                paths += _subcommands(sub, (*prefix, name))
    return paths


BMI_COMMANDS = _subcommands(build_parser())


def test_the_command_list_is_every_subcommand() -> None:
    assert {("view", "policy"), ("data", "check"), ("profile",), ("play",)} <= set(BMI_COMMANDS)
    assert len(BMI_COMMANDS) == 14  # bmi, 5 commands, data check, view and its 6 kinds


@pytest.mark.parametrize("command", BMI_COMMANDS, ids=lambda c: " ".join(("bmi", *c)))
def test_every_bmi_command_answers_help(command: tuple[str, ...], tmp_path: Path) -> None:
    """Usage within 10 s, nothing written, no file or section named that is not there."""
    text = run_help([sys.executable, "-m", "bmi.cli", *command], tmp_path)
    assert text.startswith(f"usage: bmi {' '.join(command)}".rstrip())


def test_profile_list_prints_whole_descriptions(tmp_path: Path) -> None:
    shutil.copytree(ROOT / "profiles", tmp_path / "profiles")
    (tmp_path / "profiles/mine.yaml").write_text(
        "# Profile \"mine\": first line,\n# second line.\n#\n# Not this.\ntrain_latent:\n"
        "  iterations: 3\n")
    listing = _bmi(tmp_path, "profile", "list").stdout
    assert "mine     Profile \"mine\": first line, second line.\n" in listing
    assert "Not this" not in listing
    long = listing[listing.index("long "):listing.index("mine ")]
    assert " ".join(long.split()).endswith("2x the evaluation episodes.")
    assert description(ROOT / "profiles/paper.yaml") == (
        'Profile "paper": the paper\'s appendix tables verbatim (SCAE training table). '
        "Needs a GPU.")
