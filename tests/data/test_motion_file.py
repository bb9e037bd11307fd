"""Bad motion files: each gives one clear message naming the file, and runs no code."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from bmi.data.motion_file import MotionChecks, load_motion
from bmi.data.synthetic import synthetic_motion
from bmi.errors import BmiError
from tests.conftest import ROOT

CHECKS = MotionChecks(min_base_height=0.2, max_base_height=1.5, quat_norm_tol=1e-3)


def good_motion() -> torch.Tensor:
    return synthetic_motion(0, 2, 60, 0.02, torch.Generator().manual_seed(0))


class _Exploit:
    """Unpickling this would create the marker file."""

    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _bad_files(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """name -> (file, expected message fragment)."""
    files: dict[str, tuple[Path, str]] = {}
    good = tmp_path / "good.pt"
    torch.save(good_motion(), good)
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    files["truncated"] = (truncated, "not a readable torch file")
    empty = tmp_path / "empty.pt"
    empty.write_bytes(b"")
    files["empty"] = (empty, "is empty")
    text = tmp_path / "text.pt"
    text.write_text("hello, not a tensor file\n")
    files["not torch"] = (text, "not a readable torch file")
    non_tensor = tmp_path / "dict.pt"
    torch.save({"motion": [1, 2, 3]}, non_tensor)
    files["non-tensor"] = (non_tensor, "expected a tensor, found dict")
    exploit = tmp_path / "exploit.pt"
    with open(exploit, "wb") as f:
        pickle.dump(_Exploit(str(tmp_path / "PWNED")), f)
    files["exploit (raw pickle)"] = (exploit, "")
    exploit_zip = tmp_path / "exploit_zip.pt"
    torch.save(_Exploit(str(tmp_path / "PWNED")), exploit_zip)
    files["exploit (torch.save)"] = (exploit_zip, "refused to load: the motion file holds "
                                     "objects other than tensors (a pickle that could run code "
                                     "is never loaded): Trying to load unsupported GLOBAL "
                                     "posix.system")
    shape = tmp_path / "shape.pt"
    torch.save(good_motion()[..., :40], shape)
    files["wrong shape"] = (shape, "expected shape [trajectories, steps, 52], found [2, 60, 40]")
    nan = good_motion()
    nan[1, 7, 20] = float("nan")
    torch.save(nan, tmp_path / "nan.pt")
    files["NaN frame"] = (tmp_path / "nan.pt", "non-finite value (NaN or inf) at trajectory 1, "
                                                "step 7, column 20")
    zero_q = good_motion()
    zero_q[0, 3, 3:7] = 0.0
    torch.save(zero_q, tmp_path / "zero_quat.pt")
    files["zero quaternion"] = (tmp_path / "zero_quat.pt", "not unit length at trajectory 0, "
                                                           "step 3: norm 0")
    low = good_motion()
    low[0, 5, 2] = -0.3
    torch.save(low, tmp_path / "low.pt")
    files["height"] = (tmp_path / "low.pt", "implausible base height -0.300 m")
    ints = tmp_path / "ints.pt"
    torch.save(torch.zeros(2, 5, 52, dtype=torch.int64), ints)
    files["int dtype"] = (ints, "expected a float tensor")
    files["missing"] = (tmp_path / "missing.pt", "motion file not found")
    return files


def test_good_file_loads(tmp_path: Path) -> None:
    torch.save(good_motion(), tmp_path / "m.pt")
    assert load_motion(tmp_path / "m.pt", CHECKS).shape == (2, 60, 52)


def test_each_bad_file_gets_a_clear_error(tmp_path: Path) -> None:
    for name, (path, fragment) in _bad_files(tmp_path).items():
        with pytest.raises(BmiError) as info:
            load_motion(path, CHECKS)
        message = str(info.value)
        assert message.startswith(str(path)), name
        assert fragment in message, (name, message)
        assert "weights_only` set to `False`" not in message, name  # never that advice
        assert "\n" not in message, name
    assert not (tmp_path / "PWNED").exists(), "a pickle ran code while loading"


def test_cli_names_every_bad_file_and_exits_nonzero(tmp_path: Path) -> None:
    files = _bad_files(tmp_path)
    good = tmp_path / "good.pt"
    paths = [str(good)] + [str(p) for p, _ in files.values()]
    proc = subprocess.run([sys.executable, "-m", "bmi.cli", "data", "check", *paths,
                           "--params", str(ROOT / "params.yaml")],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stdout + proc.stderr
    bad_lines = [line for line in proc.stdout.splitlines() if line.startswith("bad: ")]
    assert len(bad_lines) == len(files)
    for path, _ in files.values():
        assert any(str(path) in line for line in bad_lines), path
    assert f"1 of {len(paths)} motion files passed" in proc.stdout
    assert not (tmp_path / "PWNED").exists()


def test_cli_accepts_the_real_dataset(real_dataset: Path) -> None:
    paths = sorted(str(p) for p in real_dataset.glob("motion_data_*.pt"))
    assert len(paths) == 13
    proc = subprocess.run([sys.executable, "-m", "bmi.cli", "data", "check", *paths,
                           "--params", str(ROOT / "params.yaml")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "13 of 13 motion files passed" in proc.stdout
