"""The batch norms' share of the decoder's drift (bmi/eval/batch_norm_drift.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from bmi.errors import BmiError
from bmi.eval.batch_norm_drift import batch_norm_drift, motion_rows
from tests.conftest import ROOT
from tests.env.conftest import tiny_buffer, tiny_checkpoint, write_latent_files


def test_rows_by_motion_and_every_row() -> None:
    buffer = tiny_buffer(tiny_checkpoint())  # 64 rows, run on even rows, jog on odd ones
    assert torch.equal(motion_rows(buffer, ["jog"]), torch.arange(1, 64, 2))
    assert torch.equal(motion_rows(buffer, ["all"]), torch.arange(64))
    assert torch.equal(motion_rows(buffer, ["run", "jog"]), torch.arange(64))
    with pytest.raises(BmiError, match="motion\\(s\\) kick not in the buffer \\(it has run, "
                                       "jog\\)"):
        motion_rows(buffer, ["kick"])


def test_passes_only_move_the_statistics_and_the_drift_grows_with_them() -> None:
    ckpt = tiny_checkpoint()
    buffer = tiny_buffer(ckpt)
    weights = {k: v.clone() for k, v in ckpt.model.state_dict().items()}
    rows = batch_norm_drift(ckpt, buffer, ["run"], [1, 5, 50], batch=16)
    assert [r["passes"] for r in rows] == [1, 5, 50] and rows[0]["source"] == "run"
    assert set(rows[0]) == {"source", "passes", "all/motion", "all/latent", "run/motion",
                            "jog/motion"}
    drift = [r["all/motion"] for r in rows]
    assert 0 < drift[0] < drift[2]
    for key, value in ckpt.model.state_dict().items():  # the original is never touched
        assert torch.equal(value, weights[key]), key
    with pytest.raises(BmiError, match="ascending counts >= 1, got \\[5, 1\\]"):
        batch_norm_drift(ckpt, buffer, ["run"], [5, 1], batch=16)


def test_the_tool_prints_a_table_and_json(tmp_path: Path) -> None:
    files = write_latent_files(tmp_path)
    run = [sys.executable, str(ROOT / "tools/batch_norm_drift.py"), "--model",
           str(files["model"]), "--buffer", str(files["buffer"]), "--source", "jog",
           "--source", "all", "--passes", "1,3", "--batch", "8"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([*run, "--json"], capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)
    assert [(r["source"], r["passes"]) for r in rows] == [("jog", 1), ("jog", 3), ("all", 1),
                                                          ("all", 3)]
    proc = subprocess.run(run, capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == ("| minibatches from | passes | all motions: motion | all motions: "
                        "latent | run: motion |") and len(lines) == 6
    bad = subprocess.run([*run[:-6], "--source", "kick"], capture_output=True, text=True,
                         env=env)
    assert bad.returncode == 2 and bad.stderr.startswith("error: motion(s) kick not in")
