"""The run's results block (``bmi.eval.results``, written by the report stage) from
hand-made artifacts, and ``tools/results_tables.py`` splicing it into a doc."""

from __future__ import annotations

import importlib.util
import json
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from bmi.errors import BmiError
from bmi.eval import results as res
from bmi.eval.tables import table_data
from tests.conftest import ROOT

_spec = importlib.util.spec_from_file_location("results_tables",
                                               ROOT / "tools/results_tables.py")
rt = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(rt)


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def _artifacts(root: Path) -> Path:
    a = root / "artifacts"
    for i, v in enumerate(("fld", "scae")):
        _write(a / f"train_latent/{v}/metrics.json", json.dumps({
            "beta": float(i), "iterations": 3, "motion_error": 1.0 + i, "latent_error": 0.5,
            "decoded_kick_time_ratio": 1.234, "decoded_kick_height_ratio": 0.9,
            "decoded_jump_time_ratio": 0.25}))
        for name in ("motion_error", "latent_error"):
            _write(a / f"train_latent/{v}/live/plots/metrics/eval/{name}.tsv",
                   f"step\t{name}\n0\t12.0\n1\t5.0\n2\t2.004\n")
    summary = {"iterations": 600, "mean_reward_first": 0.5, "mean_reward_last": 15.216,
               "mean_episode_length_first": 20.0, "mean_episode_length_last": 347.94,
               "mean_step_reward_first": 0.03, "mean_step_reward_last": 0.04478,
               "env_steps_per_s": 5222.5}
    for folder in ("pretrain/fld", "pretrain/scae", "finetune/bmi", "finetune/control"):
        plots = a / folder / "live/plots/metrics"
        # 12 iterations: reward = iteration number, NaN before the first finished episode
        _write(plots / "mean_reward.tsv", "step\tmean_reward\n" + "".join(
            f"{i}\t{'nan' if i == 0 else i}\n" for i in range(12)))
        _write(plots / "mean_episode_length.tsv", "step\tmean_episode_length\n" + "".join(
            f"{i}\t{10 * i}\n" for i in range(12)))
        for name, seconds in (("collect_s", 45.0), ("update_s", 15.0)):  # 12 min in all
            _write(plots / f"{name}.tsv", f"step\t{name}\n" + "".join(
                f"{i}\t{seconds}\n" for i in range(12)))
        _write(a / folder / "config.yaml",
               "env:\n  num_envs: 256\npretrain:\n  iterations: 600\n  num_steps_per_env: 24\n")
    for v in ("fld", "scae"):
        _write(a / f"pretrain/{v}/summary.json", json.dumps(summary))
    groups = {"lin_vel": 1.0, "ang_vel": 2.0, "gravity": 0.1, "leg_joints": 5.0,
              "arm_joints": 0.8}
    _write(a / "finetune/bmi/summary.json", json.dumps(summary | {
        "iterations": 100, "decoder_motion_loss_first": 8.9, "decoder_motion_loss_last": 4.9,
        "decoder_latent_loss_first": 0.25, "decoder_latent_loss_last": 0.12,
        "decoder_stopped_at": 42, "decoder_changed": True, "encoder_changed": False,
        "motion_distance": 1.5, "latent_distance": 0.02,
        "decoder_motion_loss_last_frame_first": 9.25, "decoder_motion_loss_last_frame_last": 6.5,
        "decoder_motion_by_group_first": groups,
        "decoder_motion_by_group_last": {k: v / 2 for k, v in groups.items()},
        "drift": [{"outer_iteration": 0, "drift/kick/kick_time_pct": 50.0,
                   "drift/kick/kick_foot_peak": 0.3, "drift/jump/jump_time_pct": 1.0},
                  {"outer_iteration": 50, "drift/kick/kick_time_pct": 45.25,
                   "drift/kick/kick_foot_peak": 0.25, "drift/jump/jump_time_pct": 0.5}]}))
    _write(a / "finetune/control/summary.json", json.dumps(summary | {"iterations": 100}))
    mean = {"survival_rate": 0.538, "robust_survival_rate": 0.1, "mean_time_alive_s": 13.19,
            "tracking_failure_rate": 0.25, "ref_state_mse": 0.3331, "data_state_mse": 0.5,
            "data_joint_rmse": 0.45}
    for p in res.POLICIES:
        _write(a / f"evaluate/{p}/metrics.json",
               json.dumps({"mean": mean, "tracking_height_threshold": {
                   "base": 0.4364, "feet": 0.25, "hands": 0.3}}))
    _write(a / "report/table1.csv",
           "policy,kick_time_pct,kick_height_m,jump_time_pct,kick_time_episode_pct,"
           "jump_time_episode_pct,kick_survival,jump_survival,paper_kick_time_pct,"
           "paper_kick_height_m,paper_jump_time_pct\nreference,35.08,0.3257,32.5,35.08,32.5,,,"
           ",,\nbmi,0.51,,17.16,0.25,12.5,0.375,0.625,71.3,0.164,35.2\n")
    table1 = pd.read_csv(a / "report/table1.csv")
    _write(a / "report/table1.json", json.dumps(table_data(table1, "Table 1", "The note.")))
    _write(a / "report/motions.csv", "motion," + ",".join(
        f"{p}_survival,{p}_tracking_failure" for p in res.POLICIES)
        + "\nkick,0.375,0.625,0.875,0.375,1,0,0.5,0.5,0.25,0.75\n")
    _write(a / "report/fidelity.csv",
           "motion,source,leg_amplitude,leg_amplitude_ratio,kick_foot_peak_m,kick_time_pct,"
           "jump_time_pct\nkick,dataset,0.3,1,0.393,35.1,3.75\n"
           "kick,decoded_scae,0.3,0.996,0.392,51.9,0\nrun,dataset,0.2,1,0.2,20,10\n")
    _write(a / "report/unseen.csv",
           "policy,motion,survival_rate,mean_time_alive_s,robust_survival_rate,"
           "tracking_failure_rate,state_mse,reference_state_mse,tracking_state_mse,"
           "kick_time_pct,kick_height,jump_time_pct,decoded_kick_time_pct,decoded_kick_height,"
           "decoded_jump_time_pct,clip_kick_time_pct,clip_kick_height,clip_jump_time_pct\n"
           "scae,mocap_kick,0.25,7.34,0,1,2.5,1.25,0.8,12.34,0.2,0,40,0.3,,30.9,0.74,0\n"
           "fld,mocap_kick,1,20,1,0,3,2,1,5,0.1,0,10,0.2,0,30.9,0.74,0\n")
    _write(a / "report/results.md", res.results_block(a, a / "report"))  # as the stage does
    return a


def test_cells_rounded_from_the_artifacts(tmp_path: Path) -> None:
    a = _artifacts(tmp_path)
    block = res.results_block(a, a / "report")
    assert (a / "report/results.md").read_text() == block
    assert "| `scae` | 1 | 3 | 2.000 | 0.500 | 1.23 | 0.90 | 0.25 |" in block
    # iterations 1, 10, ...: the curve has 3 entries, the rest are dashes
    assert "| fld motion | 12.00 | - | - | - | - |" in block
    assert "| `pretrain@fld` | 600 | 0.50 -> 15.22 | 20.0 -> 347.9 | 0.0300 -> 0.0448 | " \
           "5,222 |" in block
    assert "frozen after outer iteration 42" in block
    assert "leg_joints 5.00 -> 2.50" in block and "give 9.25 -> 6.50" in block
    assert "decoded kick time went 50.0 -> 45.2 %" in block
    assert "| `finetune@control` | 100 |" in block
    # 6 points of 12 iterations: ends 2, 4, ..., 12; windows of up to 20 iterations
    # (1: NaN skipped -> mean of 1 = 1.0; 4: mean(1..3) = 2.0; 12: mean(1..11) = 6.0)
    assert "| finetune@bmi reward | 1.0 | 2.0 | 3.0 | 4.0 | 5.0 | 6.0 |" in block
    assert "| pretrain@fld episode length | 5.0 | 15.0 | 25.0 | 35.0 | 45.0 | 55.0 |" in block
    assert ("| `bmi` | 0.54 | 0.10 | 13.2 | 0.25 | 0.436 / 0.250 / 0.300 | 0.333 | 0.500 | 0.450 |"
            in block)
    # Table 1: the report's own rendering (no kick: a blank cell), its note above it
    assert "The note.\n\n| policy | kick_time_pct | kick_height_m |" in block
    assert ("| bmi | 0.510 |  | 17.160 | 0.250 | 12.500 | 0.375 | 0.625 | 71.300 | 0.164 | "
            "35.200 |" in block)
    assert ("| reference | 35.080 | 0.326 | 32.500 | 35.080 | 32.500 |  |  |  |  |  |"
            in block)
    # survival of fld, scae, control, bmi, bmi_scae_refs, then their tracking failures
    assert ("| kick | 0.38 | 0.88 | 1.00 | 0.50 | 0.25 | 0.62 | 0.38 | 0.00 | 0.50 | 0.75 |"
            in block)
    assert "| kick | decoded_scae | 1.00 | 0.392 | 51.9 | 0.0 |" in block
    assert "| run |" not in block  # fidelity: the kick and jump motions only
    # unseen: policies in their order within a motion; a missing value is a dash
    fld = block.index("| mocap_kick | fld | 1.00 | 20.0 | 3.000 | 2.000 | 1.000 | "
                      "5.0 / 10.0 / 30.9 | 0.0 / 0.0 / 0.0 |")
    assert block.index("| mocap_kick | scae | 0.25 | 7.3 | 2.500 | 1.250 | 0.800 | "
                       "12.3 / 40.0 / 30.9 | 0.0 / - / 0.0 |") > fld


def test_splice_replaces_only_the_block_and_check_detects_stale(tmp_path: Path) -> None:
    artifacts = _artifacts(tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\nbefore\n\n{rt.BEGIN}\nold table\n{rt.END}\n\nafter\n")
    args = ["--artifacts", str(artifacts), "--readme", str(readme)]
    assert rt.main([*args, "--check"]) == 1
    assert rt.main(args) == 0
    text = readme.read_text()
    assert text.startswith("# title\n\nbefore\n\n" + rt.BEGIN) and text.endswith(
        rt.END + "\n\nafter\n")
    assert "old table" not in text
    (line,) = [x for x in text.splitlines() if x.startswith(rt.PROVENANCE)]
    commits = rt.run_commits(ROOT)
    assert line == (f"Ran by `dvc repro` at commit `{commits['run']}` (its `dvc.lock` "
                    f"committed at `{commits['lock']}`); spliced here at commit "
                    f"`{commits['head']}`.")
    assert rt.main([*args, "--check"]) == 0
    readme.write_text(text.replace(line, line.replace(commits["head"], "0000000")))
    assert rt.main([*args, "--check"]) == 0  # a later splice of the same figures: current
    # an artifact changes and the report stage reruns: the block is stale again
    (artifacts / "report/table1.json").write_text(
        (artifacts / "report/table1.json").read_text().replace("35.08", "36.0"))
    assert rt.main([*args, "--check"]) == 0  # the splice reads the report's results.md
    _write(artifacts / "report/results.md", res.results_block(artifacts, artifacts / "report"))
    assert rt.main([*args, "--check"]) == 1


def test_missing_block_or_artifact_is_one_clear_error(tmp_path: Path) -> None:
    artifacts = _artifacts(tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text("# no block\n")
    with pytest.raises(SystemExit, match="README.md: no"):
        rt.main(["--artifacts", str(artifacts), "--readme", str(readme)])
    (artifacts / "report/results.md").unlink()
    readme.write_text(f"{rt.BEGIN}\n{rt.END}\n")
    with pytest.raises(SystemExit, match="report/results.md: cannot read the report's results"):
        rt.main(["--artifacts", str(artifacts), "--readme", str(readme)])
    assert readme.read_text() == f"{rt.BEGIN}\n{rt.END}\n"  # nothing lost
    (artifacts / "finetune/bmi/summary.json").unlink()  # the report stage's error
    with pytest.raises(BmiError, match="finetune/bmi/summary.json: cannot read"):
        res.results_block(artifacts, artifacts / "report")


def test_the_run_commit_is_the_parent_of_the_lock_commit(tmp_path: Path) -> None:
    def git(*args: str) -> str:
        return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args],
                              cwd=tmp_path, capture_output=True, text=True,
                              check=True).stdout.strip()

    git("init", "-q")
    (tmp_path / "code.py").write_text("x = 1\n")
    git("add", "-A")
    git("commit", "-qm", "the code the DAG ran on")
    code = git("rev-parse", "--short", "HEAD")
    (tmp_path / "dvc.lock").write_text("schema: '2.0'\n")
    git("add", "-A")
    git("commit", "-qm", "its lock")
    lock = git("rev-parse", "--short", "HEAD")
    (tmp_path / "notes.md").write_text("later\n")
    git("add", "-A")
    git("commit", "-qm", "docs")
    assert rt.run_commits(tmp_path) == {"run": code, "lock": lock,
                                        "head": git("rev-parse", "--short", "HEAD")}
