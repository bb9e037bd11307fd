"""tools/retarget_check.py: its table, its JSON and its exit codes (a smoke test)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from tests.conftest import ROOT


def _tool(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "tools/retarget_check.py"), *args,
                           "--params", str(ROOT / "bmi/default_params.yaml")], capture_output=True,
                          text=True, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)})


def test_a_shared_clip_checks_plausible(tmp_path: Path, shared_mocap: Path) -> None:
    proc = _tool(tmp_path, str(shared_mocap / "humanoid3d_jump.txt"), "--json")
    assert proc.returncode == 0, proc.stderr
    jump = json.loads(proc.stdout)["jump"]
    assert jump["ok"] is True and jump["stance_slide_max_m"] < 0.01
    assert 0.0 < jump["max_abs_hip_yaw_rad"] <= 1.5 + 1e-6  # the IK's human-like range
    proc = _tool(tmp_path, str(shared_mocap / "humanoid3d_jump.txt"))
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("| clip | stance slide max (cm/frame) |")
    assert lines[2].startswith("| jump |") and lines[2].endswith("| yes |")


def test_a_broken_clip_is_one_line(tmp_path: Path, shared_mocap: Path) -> None:
    shutil.copy(shared_mocap / "character_humanoid3d.txt", tmp_path)
    (tmp_path / "humanoid3d_bad.txt").write_text("{not json")
    proc = _tool(tmp_path, str(tmp_path / "humanoid3d_bad.txt"))
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "humanoid3d_bad.txt" in proc.stderr
