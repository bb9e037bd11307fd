"""fetch: local source with pinned sums, mismatches, missing files, offline, synthetic."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from bmi.data import fetch as fetch_mod
from bmi.data.fetch import MOTIONS, fetch_dataset, motion_filename
from bmi.errors import BmiError
from tests.conftest import ROOT, profile


def _run_stage(tmp_path: Path, params: dict, env: dict[str, str]) -> subprocess.CompletedProcess:
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    return subprocess.run(
        [sys.executable, str(ROOT / "pipeline" / "fetch.py"), "--out", "out"],
        capture_output=True, text=True, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(ROOT), **env},
    )


def test_local_source_is_verified_and_copied(tmp_path: Path, real_dataset: Path) -> None:
    sums = fetch_dataset(tmp_path / "out", "main", 5.0, source=str(real_dataset))
    assert sorted(p.name for p in (tmp_path / "out").glob("*.pt")) == sorted(
        motion_filename(m) for m in MOTIONS)
    pinned = dict(line.split()[::-1] for line in
                  (real_dataset / "SHA256SUMS").read_text().splitlines())
    for motion, digest in sums.items():
        assert pinned[motion_filename(motion)] == digest


def test_checksum_mismatch_names_the_file_and_writes_nothing(tmp_path: Path,
                                                            real_dataset: Path) -> None:
    src = tmp_path / "src"
    shutil.copytree(real_dataset, src)
    with open(src / "motion_data_kick.pt", "r+b") as f:
        f.seek(2000)
        f.write(b"\x00\x01\x02")
    proc = _run_stage(tmp_path, profile("cpu"), {"BMI_DATA_SOURCE": str(src)})
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1
    assert "motion_data_kick.pt: checksum mismatch: expected sha256 2557" in proc.stderr
    assert not (tmp_path / "out").exists()
    assert not list(tmp_path.glob(".out*"))


def test_missing_file_in_source(tmp_path: Path, real_dataset: Path) -> None:
    src = tmp_path / "src"
    shutil.copytree(real_dataset, src)
    (src / "motion_data_jump.pt").unlink()
    with pytest.raises(BmiError, match=r"BMI_DATA_SOURCE=.*: motion_data_jump.pt not found"):
        fetch_dataset(tmp_path / "out", "main", 5.0, source=str(src))
    assert not (tmp_path / "out").exists()


def test_offline_without_source_is_one_line(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(fetch_mod, "UPSTREAM", "http://127.0.0.1:9/{ref}/{group}/{motion}")
    monkeypatch.delenv("BMI_DATA_SOURCE", raising=False)
    with pytest.raises(BmiError) as info:
        fetch_dataset(tmp_path / "out", "main", 2.0)
    message = str(info.value)
    assert "cannot download" in message and "set BMI_DATA_SOURCE=<dir>" in message
    assert "\n" not in message
    assert not (tmp_path / "out").exists()


def test_synthetic_dataset_is_deterministic_and_checks(tmp_path: Path) -> None:
    params = profile("smoke")
    first = _run_stage(tmp_path, params, {})
    assert first.returncode == 0, first.stderr
    sums = {p.name: p.read_bytes() for p in (tmp_path / "out").glob("*.pt")}
    assert len(sums) == 13
    second = _run_stage(tmp_path, params, {})
    assert second.returncode == 0
    assert sums == {p.name: p.read_bytes() for p in (tmp_path / "out").glob("*.pt")}
    check = subprocess.run([sys.executable, "-m", "bmi.cli", "data", "check",
                            *map(str, sorted((tmp_path / "out").glob("*.pt"))),
                            "--params", str(tmp_path / "params.yaml")],
                           capture_output=True, text=True)
    assert check.returncode == 0, check.stdout
