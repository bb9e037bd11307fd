"""tools/steps_to_skill.py on a smoke pretraining that kept every checkpoint; the rows, the
half-way sentence by hand."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from bmi.data.prepared_dataset import PreparedDataset
from bmi.errors import BmiError
from bmi.eval.skill_curve import ROW_KEYS, SKILLS, first_reaching, select_motions, skill_row
from bmi.latent.buffer import LatentBuffer
from tests.conftest import ROOT, profile
from tests.env.conftest import write_latent_files, write_prepared_files

_spec = importlib.util.spec_from_file_location("steps_to_skill",
                                               ROOT / "tools/steps_to_skill.py")
skill_tool = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(skill_tool)


def _row(it: int, kick: float, decoded: float) -> dict[str, float]:
    return {"iteration": it, "env_steps": it * 6144.0, "kick_episode_pct": kick,
            "decoded_kick_pct": decoded}


def test_first_reaching_and_the_row_by_hand() -> None:
    rows = [_row(100, 1.0, 50.0), _row(200, 24.9, 50.0), _row(300, 25.0, 50.0)]
    assert first_reaching(rows, "kick_episode_pct", "decoded_kick_pct", 0.5) is rows[2]
    assert first_reaching(rows[:2], "kick_episode_pct", "decoded_kick_pct", 0.5) is None
    per_motion = {"kick": {"kick_time_episode_pct": 3.0, "survival_rate": 0.5,
                           "mean_time_alive_s": 10.0},
                  "jump": {"jump_time_episode_pct": 1.0, "survival_rate": 1.0,
                           "mean_time_alive_s": 20.0},
                  "spinkick": {"kick_time_episode_pct": 2.0, "jump_time_episode_pct": 9.0,
                               "survival_rate": 0.25, "mean_time_alive_s": 6.0}}
    row = skill_row(7, 43008, per_motion, {"kick": {"kick_time_pct": 52.0},
                                          "jump": {"jump_time_pct": 14.0},
                                          "spinkick": {"kick_time_pct": 30.0}})
    assert row["survival"] == pytest.approx(1.75 / 3) and row["mean_time_alive_s"] == 12.0
    assert (row["kick_episode_pct"], row["decoded_kick_pct"]) == (3.0, 52.0)
    assert (row["jump_episode_pct"], row["decoded_jump_pct"]) == (1.0, 14.0)
    # the spin kick is timed by its kicking foot, not by its flight
    assert (row["spinkick_episode_pct"], row["decoded_spinkick_pct"]) == (2.0, 30.0)
    assert (row["kick_survival"], row["jump_survival"], row["spinkick_survival"]) == (
        0.5, 1.0, 0.25)
    assert set(row) == set(ROW_KEYS)
    alone = skill_row(7, 43008, {"kick": per_motion["kick"]}, {"kick": {"kick_time_pct": 52.0}})
    assert math.isnan(alone["jump_episode_pct"]) and math.isnan(alone["decoded_spinkick_pct"])


def test_select_motions_keeps_the_frames_and_names_a_missing_motion(tmp_path: Path) -> None:
    data = PreparedDataset.load(write_prepared_files(tmp_path))
    kick = select_motions(data, ["kick"])
    assert kick.motion_names == ["kick"] and kick.frames is data.frames
    with pytest.raises(BmiError, match=r"no motion flip in the prepared dataset \(it has "):
        select_motions(data, ["kick", "flip"])
    # the tool's own table of each skill's motion (kept torch-free for --help) is the library's
    assert {s: m for s, (m, _) in SKILLS.items()} == skill_tool.SKILL_MOTIONS


def test_each_skill_gets_its_half_way_sentence(tmp_path: Path) -> None:
    rows = [_row(100, 10.0, 50.0) | {"jump_episode_pct": 1.0, "decoded_jump_pct": 14.0,
                                     "spinkick_episode_pct": 16.0, "decoded_spinkick_pct": 30.0},
            _row(200, 30.0, 50.0) | {"jump_episode_pct": 6.9, "decoded_jump_pct": 14.0,
                                     "spinkick_episode_pct": float("nan"),
                                     "decoded_spinkick_pct": 30.0}]
    for r in rows:
        r |= {"survival": 0.5, "mean_time_alive_s": 9.0, "kick_survival": 0.9}
    (tmp_path / "rows.json").write_text(json.dumps({"rows": rows}))
    proc = subprocess.run([sys.executable, str(ROOT / "tools/steps_to_skill.py"), "--rows",
                           "rows.json", "--out", "out"], cwd=tmp_path, capture_output=True,
                          text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    said = proc.stdout.strip().splitlines()[-1]
    assert said == (
        "The kick first reached 50% of its decoded reference's whole-episode kick time at "
        "1.2M environment steps (iteration 200). The jump had not reached 50% of its "
        "decoded reference's whole-episode jump time by the end of the run (1.2M steps: "
        "6.9 % against 14.0 %). The spin kick first reached 50% of its decoded reference's "
        "whole-episode kick time at 0.6M environment steps (iteration 100).")
    assert "| 1.2 | 200 | 0.50 | 9.0 | 30.0 / 50.0 | 6.9 / 14.0 | - | 0.90 | - | - |" in (
        proc.stdout)


@pytest.mark.slow
def test_kept_checkpoints_give_a_table_a_curve_and_a_block(tmp_path: Path) -> None:
    files = write_latent_files(tmp_path)
    buffer = LatentBuffer.load(files["buffer"])
    dataclasses.replace(buffer, motion_names=["kick", "jump"]).save(files["buffer"])
    prepared = write_prepared_files(tmp_path)
    data = profile("smoke")
    data["pretrain"].update(iterations=3, checkpoint_interval=1)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(data))
    env = {**os.environ, "PYTHONPATH": str(ROOT), "DVC_NO_ANALYTICS": "1"}
    common = ["--params", "params.yaml", "--model", "model.pt", "--buffer", "buffer.pt"]
    subprocess.run([sys.executable, str(ROOT / "pipeline/pretrain.py"), *common, "--variant",
                    "scae", "--out", "pre", "--checkpoints", "ckpt", "--keep-every", "2"],
                   cwd=tmp_path, env=env, check=True, capture_output=True)
    assert sorted(p.name for p in (tmp_path / "ckpt").iterdir()) == ["iter_2.pt", "iter_3.pt"]
    doc = tmp_path / "doc.md"
    doc.write_text("intro\n<!-- steps to skill: begin (generated by tools/steps_to_skill.py) "
                   "-->\nold\n<!-- steps to skill: end -->\nafter\n")
    proc = subprocess.run([sys.executable, str(ROOT / "tools/steps_to_skill.py"), *common,
                           "--checkpoints", "ckpt", "--prepared", str(prepared), "--out",
                           "skill", "--markdown", str(doc), "--motions", "kick,jump"],
                          cwd=tmp_path, env=env,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = json.loads((tmp_path / "skill/steps_to_skill.json").read_text())["rows"]
    assert [r["iteration"] for r in rows] == [2.0, 3.0]
    assert rows[1]["env_steps"] == 3 * 8 * 8  # smoke: 8 envs x 8 steps per iteration
    assert (tmp_path / "skill/steps_to_skill.png").read_bytes()[:4] == b"\x89PNG"
    text = doc.read_text()
    assert "old" not in text and text.startswith("intro\n") and text.endswith("after\n")
    assert "| 0.0 | 3 |" in text and "decoded reference's whole-episode kick" in text
    assert "survival, 2 motions" in text and "spin kick" not in text  # kick and jump only
    saved = json.loads((tmp_path / "skill/steps_to_skill.json").read_text())
    assert (saved["motions"], saved["skills"]) == (["jump", "kick"], ["kick", "jump"])  # data order
    again = subprocess.run([sys.executable, str(ROOT / "tools/steps_to_skill.py"), "--rows",
                            "skill/steps_to_skill.json", "--out", "again"], cwd=tmp_path,
                           env=env, capture_output=True, text=True)
    assert again.returncode == 0 and again.stdout.strip() in text
    missing = subprocess.run([sys.executable, str(ROOT / "tools/steps_to_skill.py"), "--out",
                              "x"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert missing.returncode == 1 and "--checkpoints is needed (or --rows)" in missing.stderr
    check = [sys.executable, str(ROOT / "tools/steps_to_skill.py"), "--check", "--rows",
             "skill/steps_to_skill.json", "--markdown", str(doc)]
    assert subprocess.run(check, cwd=tmp_path, env=env).returncode == 0
    doc.write_text(text.replace("| 0.0 | 3 |", "| 0.0 | 4 |"))  # a figure edited by hand
    proc = subprocess.run(check, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert proc.returncode == 1 and "the steps to skill block differs from" in proc.stderr


def test_the_committed_block_renders_its_rows() -> None:
    assert subprocess.run([sys.executable, str(ROOT / "tools/steps_to_skill.py"), "--check",
                           "--rows", str(ROOT / "docs/data/steps_to_skill.json"), "--markdown",
                           str(ROOT / "docs/results.md")],
                          env={**os.environ, "PYTHONPATH": str(ROOT)}).returncode == 0


def test_a_one_motion_run_names_its_block_and_skills(tmp_path: Path) -> None:
    rows = [_row(163, 2.0, 14.0) | {"jump_episode_pct": 2.0, "decoded_jump_pct": 14.0,
                                    "survival": 0.1, "mean_time_alive_s": 3.0,
                                    "jump_survival": 0.5, "kick_survival": 0.0},
            _row(326, 0.0, 52.0) | {"jump_episode_pct": 7.0, "decoded_jump_pct": 14.0,
                                    "survival": 0.2, "mean_time_alive_s": 4.0,
                                    "jump_survival": 0.875, "kick_survival": 0.0}]
    (tmp_path / "rows.json").write_text(json.dumps({"rows": rows}))
    doc = tmp_path / "doc.md"
    block = "steps to skill: jump alone"
    doc.write_text(f"<!-- {block}: begin (generated by tools/steps_to_skill.py) -->\nold\n"
                   f"<!-- {block}: end -->\n<!-- steps to skill: begin (generated by "
                   "tools/steps_to_skill.py) -->\nother\n<!-- steps to skill: end -->\n")
    tool = [sys.executable, str(ROOT / "tools/steps_to_skill.py")]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([*tool, "--rows", "rows.json", "--out", "out", "--skills", "jump",
                           "--block", block, "--markdown", str(doc)], cwd=tmp_path,
                          capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr
    text = doc.read_text()
    assert "| 2.0 | 326 | 0.20 | 4.0 | 7.0 / 14.0 | 0.88 |" in text  # the jump's columns only
    assert "kick" not in text.split(f"<!-- {block}: end -->")[0]
    assert text.endswith("-->\nother\n<!-- steps to skill: end -->\n")  # the other block kept
    assert ("The jump first reached 50% of its decoded reference's whole-episode jump time "
            "at 2.0M environment steps (iteration 326).") in text
    saved = json.loads((tmp_path / "out/steps_to_skill.json").read_text())
    assert saved["skills"] == ["jump"]
    check = [*tool, "--check", "--rows", "out/steps_to_skill.json", "--markdown", str(doc),
             "--block", block]
    assert subprocess.run(check, cwd=tmp_path, env=env).returncode == 0  # skills from JSON
    bad = subprocess.run([*tool, "--rows", "rows.json", "--out", "x", "--skills", "jump,flip"],
                         cwd=tmp_path, capture_output=True, text=True, env=env)
    assert bad.returncode == 1 and (
        "unknown skill flip (valid: kick, jump, spinkick)") in bad.stderr


@pytest.mark.parametrize(("block", "rows"), [
    ("steps to skill", "docs/data/steps_to_skill.json"),
    ("steps to skill: 13 motions", "docs/data/steps_to_skill_13/steps_to_skill.json"),
    ("steps to skill: jump alone", "docs/data/steps_to_skill_jump/steps_to_skill.json")])
def test_the_committed_blocks_render_their_data(block: str, rows: str) -> None:
    proc = subprocess.run([sys.executable, str(ROOT / "tools/steps_to_skill.py"), "--check",
                           "--rows", str(ROOT / rows), "--markdown",
                           str(ROOT / "docs/results.md"), "--block", block],
                          capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
