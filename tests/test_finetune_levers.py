"""benchmarks/finetune_levers.py: its levers apply to the cpu profile, its bookkeeping by
hand, and a smoke run of the whole harness on a tiny model."""

from __future__ import annotations

import dataclasses
import importlib.util
import itertools
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from bmi.latent.buffer import LatentBuffer
from tests.conftest import ROOT, profile
from tests.env.conftest import write_latent_files, write_prepared_files

_spec = importlib.util.spec_from_file_location("finetune_levers",
                                               ROOT / "benchmarks/finetune_levers.py")
fl = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fl)


def test_levers_add_one_official_mechanism_each_and_end_at_the_profile() -> None:
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    assert fl.apply_overrides(params, fl.LEVERS["official"]) == params
    names = list(fl.LEVERS)
    for a, b in itertools.pairwise(names):
        pa = fl.apply_overrides(params, fl.LEVERS[a])["finetune"]
        pb = fl.apply_overrides(params, fl.LEVERS[b])["finetune"]
        assert sum(pa[k] != pb[k] for k in pa) == 1, (a, b)  # one lever at a time
    before = fl.apply_overrides(params, fl.LEVERS["before"])["finetune"]
    assert before["decoder_batch_norm"] == "frozen" and before["iterations"] == 100


def test_aggregate_means_and_ranges_over_seeds() -> None:
    rows = [{"lever": "a", "seed": 0, "bmi/kick_time_episode_pct": 10.0, "x": None},
            {"lever": "a", "seed": 1, "bmi/kick_time_episode_pct": 20.0, "x": None},
            {"lever": "b", "seed": 0, "bmi/kick_time_episode_pct": math.nan, "x": 1.0}]
    out = fl.aggregate(rows, {"scae/kick_time_episode_pct": 5.0})
    assert out[0]["lever"] == "a" and out[0]["seeds"] == 2
    assert out[0]["bmi/kick_time_episode_pct"] == (15.0, 10.0, 20.0)
    assert "x" not in out[0] and "bmi/kick_time_episode_pct" not in out[1]  # NaN: no figure
    assert out[1]["x"] == (1.0, 1.0, 1.0) and out[1]["scae/kick_time_episode_pct"] == 5.0
    text = fl.markdown(out)
    assert "| a | 2 | 15 [10, 20] |" in text and "| scae (start) | - | 5 |" in text


@pytest.mark.slow
def test_smoke_run_writes_every_figure(tmp_path: Path) -> None:
    files = write_latent_files(tmp_path)
    buffer = LatentBuffer.load(files["buffer"])
    dataclasses.replace(buffer, motion_names=["kick", "jump"]).save(files["buffer"])
    prepared = write_prepared_files(tmp_path)
    data = profile("smoke")
    data["finetune"]["iterations"] = 1
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(data))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    common = ["--params", "params.yaml", "--model", "model.pt", "--buffer", "buffer.pt"]
    subprocess.run([sys.executable, str(ROOT / "pipeline/pretrain.py"), *common, "--variant",
                    "scae", "--out", "pre", "--checkpoints", "ckpt"], cwd=tmp_path, env=env,
                   check=True, capture_output=True)
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks/finetune_levers.py"),
                           *common, "--policy", "pre/policy.pt", "--prepared", str(prepared),
                           "--out", "levers", "--seeds", "0,1", "--levers", "official"],
                          cwd=tmp_path, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = [json.loads(line) for line in (tmp_path / "levers/results.jsonl").read_text()
            .splitlines()]
    assert [(r["lever"], r["seed"]) for r in rows] == [("official", 0), ("official", 1)]
    for r in rows:
        for policy in ("bmi", "bmi_scae_refs", "control"):
            for key in ("kick_time_episode_pct", "kick_survival", "jump_time_pct"):
                assert math.isfinite(r[f"{policy}/{key}"]), (policy, key)
        assert math.isfinite(r["bmi/decoded_kick_time_pct"])
    summary = json.loads((tmp_path / "levers/summary.json").read_text())
    assert summary[0]["seeds"] == 2 and "scae/kick_survival" in summary[0]
    assert "| official | 2 |" in proc.stdout
    # the drift table: the fixed references before the first update and after the last
    assert "| official | 2 | 0 | " in proc.stdout and "| official | 2 | 1 | " in proc.stdout
    again = subprocess.run([sys.executable, str(ROOT / "benchmarks/finetune_levers.py"),
                            "--out", "levers", "--tables", "--levers", "official",
                            "--seeds", "0,1"], cwd=tmp_path, env=env, capture_output=True,
                           text=True)
    assert again.returncode == 0, again.stderr[-2000:]

    def rows(text: str) -> list[str]:
        return [line for line in text.splitlines() if line.startswith("| official |")]
    assert rows(again.stdout) == rows(proc.stdout) and len(rows(proc.stdout)) == 3


def test_tables_take_the_newest_row_of_each_lever_and_seed(tmp_path: Path) -> None:
    rows = [{"lever": "official", "seed": 0, "x": 1.0}, {"lever": "before", "seed": 1, "x": 2.0},
            {"lever": "official", "seed": 0, "x": 3.0}, {"lever": "before", "seed": 0, "x": 4.0}]
    (tmp_path / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    got = fl.collected(tmp_path, ["before", "official"])
    assert [(r["lever"], r["seed"], r["x"]) for r in got] == [
        ("before", 0, 4.0), ("before", 1, 2.0), ("official", 0, 3.0)]
    with pytest.raises(SystemExit, match="no results of levers iterations"):
        (tmp_path / "baseline.json").write_text("{}")
        fl.tables(tmp_path, ["iterations"], [0])


def test_an_unknown_lever_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                      ) -> None:
    with pytest.raises(SystemExit) as exit_code:
        fl.main(["--policy", "p.pt", "--model", "m.pt", "--buffer", "b.pt",
                 "--out", str(tmp_path / "out"), "--levers", "official,nope"])
    assert exit_code.value.code == 2
    assert "unknown lever 'nope'; choose from before, iterations" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
