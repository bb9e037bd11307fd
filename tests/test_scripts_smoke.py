"""Every script in benchmarks/ and tools/ runs, as a user types it, at tiny sizes.

Each smoke run is a subprocess of the documented command with its smoke flag (or its
smallest real inputs), and asserts what the script promises: its JSON keys with finite
values, the files it writes, its exit status. ``SMOKE_RUNS`` names the test that runs
each script; a script without one fails ``test_every_script_has_a_smoke_run``.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import ROOT
from tests.help_text import HELP_SECONDS, dangling_references, run_help
from tests.test_results_tables import _artifacts

_spec = importlib.util.spec_from_file_location("speed_tables", ROOT / "tools/speed_tables.py")
st = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(st)

SMOKE_RUNS = {
    "tools/reference_flight.py":
        "tests/eval/test_reference_flight.py::test_the_tool_writes_json_and_a_block_that_checks",
    "benchmarks/env.py": "tests/test_scripts_smoke.py::test_env_benchmark",
    "benchmarks/gpu.py": "tests/test_scripts_smoke.py::test_gpu_check_script",  # runs it twice
    "benchmarks/gpu_check.sh": "tests/test_scripts_smoke.py::test_gpu_check_script",
    "benchmarks/gpu_wheels.sh": "tests/test_scripts_smoke.py::test_gpu_wheels_dry_run",
    "benchmarks/latent.py": "tests/test_scripts_smoke.py::test_latent_benchmark",
    "benchmarks/step_profile.py": "tests/test_scripts_smoke.py::test_step_profile",
    "tools/batch_norm_drift.py":
        "tests/eval/test_batch_norm_drift.py::test_the_tool_prints_a_table_and_json",
    "tools/doc_figures.py":
        "tests/test_doc_figures.py::test_the_committed_docs_pass_and_a_hand_edit_fails",
    "tools/experiments.py":
        "tests/test_experiments.py::test_two_queued_smoke_seeds_are_two_experiments_with_their_own_metrics",
    "tools/learning_curves.py":
        "tests/test_learning_curves.py::test_block_rewrite_check_and_hand_edit",
    "tools/planted_bugs.py": "tests/test_scripts_smoke.py::test_planted_bugs_one_bug",
    "tools/profile_tables.py":
        "tests/test_profile_tables.py::test_block_rewrite_check_and_hand_edit",
    "tools/readme_pictures.py":
        "tests/test_doc_pictures.py::test_the_committed_pictures_are_the_committed_runs_and_the_readme_shows_them",
    "tools/report_blocks.py":
        "tests/test_report_blocks.py::test_block_splices_the_report_output_and_checks_it",
    "tools/results_tables.py": "tests/test_scripts_smoke.py::test_results_tables_command",
    "tools/retarget_check.py":
        "tests/retarget/test_retarget_check.py::test_a_shared_clip_checks_plausible",
    "tools/speed_tables.py": "tests/test_scripts_smoke.py::test_speed_tables",
    "tools/steps_to_skill.py":
        "tests/test_steps_to_skill.py::test_kept_checkpoints_give_a_table_a_curve_and_a_block",
    "tools/stand_through.py":
        "tests/eval/test_stand_through.py::test_the_tool_writes_json_and_a_block_that_checks",
    "tools/standing_check.py": "tests/test_scripts_smoke.py::test_standing_check",
    "tools/write_mjcf.py": "tests/test_scripts_smoke.py::test_write_mjcf_reproduces_the_model",
}
"""Script -> the test that runs it."""

ENV = {**os.environ, "PYTHONPATH": str(ROOT), "DVC_NO_ANALYTICS": "1"}
URDF = ROOT.parent / "shared/robots/mit_humanoid/urdf/humanoid_R_sf.urdf"


def _run(args: list[str], cwd: Path = ROOT, env: dict[str, str] | None = None,
         timeout: float = 300) -> subprocess.CompletedProcess:
    command = [sys.executable, *args] if args[0].endswith(".py") else args
    proc = subprocess.run(command, cwd=cwd, env=env or ENV, capture_output=True, text=True,
                          timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(args)}: exit {proc.returncode}\n{proc.stderr[-3000:]}"
    return proc


def _finite(obj: dict[str, Any], keys: tuple[str, ...]) -> None:
    for key in keys:
        value = obj[key]
        assert isinstance(value, int | float) and math.isfinite(value), (key, value)


def _json(stdout: str) -> dict[str, Any]:
    """The one JSON object a ``--json`` run prints on stdout (nothing else there)."""
    return json.loads(stdout)


def test_every_script_has_a_smoke_run() -> None:
    scripts = {str(p.relative_to(ROOT)) for folder in ("benchmarks", "tools")
               for p in (ROOT / folder).iterdir() if p.suffix in (".py", ".sh")}
    assert scripts == set(SMOKE_RUNS), scripts ^ set(SMOKE_RUNS)
    for node in SMOKE_RUNS.values():
        file, name = node.split("::")
        assert f"def {name}(" in (ROOT / file).read_text(), node


SCRIPTS = sorted(str(p.relative_to(ROOT)) for folder in ("benchmarks", "tools", "pipeline")
                 for p in (ROOT / folder).iterdir() if p.suffix in (".py", ".sh"))


def _description(help_text: str) -> str:
    """The first paragraph after argparse's usage lines."""
    paragraphs = help_text.split("\n\n")
    return " ".join(paragraphs[1].split()) if len(paragraphs) > 1 else ""


@pytest.mark.parametrize("script", SCRIPTS)
def test_help_shows_help_and_does_nothing_else(script: str, tmp_path: Path) -> None:
    """``--help`` prints usage and a description whose first paragraph is whole sentences,
    exits 0 (within 10 s, but for the stage scripts, which import what they run first),
    names only files and sections that exist, and neither runs the script nor writes a file."""
    runner = "bash" if script.endswith(".sh") else sys.executable
    limit = None if script.startswith("pipeline/") else HELP_SECONDS
    first = _description(run_help([runner, str(ROOT / script)], tmp_path, limit))
    assert first and first[-1] in ".:)", f"{script}: description ends mid-sentence: {first!r}"


def test_help_check_finds_a_missing_file_and_a_missing_section() -> None:
    text = 'see docs/results.md,\n"Steps to skill" and tools/steps_to_skill.py'
    assert dangling_references(text) == []
    assert dangling_references("the table (docs/resluts.md)") == ["docs/resluts.md"]
    typo = 'docs/results.md "Steps to skil"'
    assert dangling_references(typo) == [typo]
    assert dangling_references("writes artifacts/x.md and foo/docs/a.md") == []


def test_env_benchmark() -> None:
    out = _json(_run(["benchmarks/env.py", "--smoke", "--json"]).stdout)
    assert out["num_envs"] == 4 and out["pretrain_iterations"] == 1
    _finite(out, ("physics_steps_per_s", "env_steps_per_s", "ratio", "pretrain_steps_per_s",
                  "pretrain_ratio"))
    assert out["ratio"] == pytest.approx(out["env_steps_per_s"] / out["physics_steps_per_s"],
                                         abs=1e-3)


def test_step_profile() -> None:
    out = _json(_run(["benchmarks/step_profile.py", "--smoke", "--json"]).stdout)
    (row,) = out["sizes"]
    assert row["num_envs"] == 4
    _finite(row, ("physics_steps_per_s", "env_steps_per_s", "pretrain_steps_per_s",
                  "env_ratio", "pretrain_ratio"))
    for table in ("step_ms", "ppo_step_ms", "ppo_iteration_s"):
        _finite(row[table], tuple(row[table]))
    step = row["step_ms"]
    assert step["physics"] > 0 and step["decode"] > 0 and step["total"] > step["physics"]
    named = sum(v for k, v in step.items() if k != "total")  # the phases and "other"
    assert named == pytest.approx(step["total"], abs=0.01)
    ppo = row["ppo_iteration_s"]
    assert ppo["update"] > 0 and ppo["env step"] > 0
    assert sum(v for k, v in ppo.items() if k != "total") == pytest.approx(ppo["total"],
                                                                           abs=1e-3)


def test_latent_benchmark() -> None:
    out = _json(_run(["benchmarks/latent.py", "--smoke", "--json"]).stdout)
    assert (out["batch"], out["horizon"], out["samples"]) == (16, 5, 3)
    _finite(out, ("train_windows_per_s", "train_windows_per_s_reference", "decode_per_s",
                  "decode_per_s_reference", "train_speedup", "decode_speedup", "max_rel_diff"))
    assert out["max_rel_diff"] <= 1e-4  # the same function, whatever the speed


def _has_warp() -> bool:
    try:
        import mujoco_warp  # noqa: F401
    except ImportError:
        return False
    return True


warp_only = pytest.mark.skipif(not _has_warp(), reason="the gpu extra (MuJoCo Warp)")
GPU_KEYS = ("physics_steps_per_s", "env_steps_per_s", "ratio", "ppo_iteration_s",
            "ppo_env_steps_per_s")


@warp_only
@pytest.mark.slow
def test_gpu_check_script(tmp_path: Path) -> None:
    """gpu_check.sh in smoke mode, which runs ``benchmarks/gpu.py --smoke --json`` twice."""
    env = {**ENV, "SMOKE": "1", "OUT": str(tmp_path), "PYTHON": sys.executable}
    _run(["bash", "benchmarks/gpu_check.sh"], env=env, timeout=600)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["versions"][-1].startswith("mujoco ")
    for key in ("gpu_4", "pretrain"):
        out = summary[key]
        assert (out["backend"], out["device"], out["num_envs"]) == ("warp", "cpu", 4)
        _finite(out, GPU_KEYS)
    assert _json((tmp_path / "gpu_4.json").read_text()) == summary["gpu_4"]  # JSON only


def test_gpu_wheels_dry_run() -> None:
    out = _json(_run(["bash", "benchmarks/gpu_wheels.sh"], env={**ENV, "DRY_RUN": "1"}).stdout)
    lock = {line.split()[0] for line in (ROOT / "requirements-gpu.lock").read_text()
            .splitlines() if "==" in line}
    assert len(out["pins"]) == 14 and all(pin in lock for pin in out["pins"])
    assert any(pin.startswith("mujoco-warp==") for pin in out["pins"])
    assert not (ROOT / ".whl").exists() or any((ROOT / ".whl").iterdir())  # nothing made


@pytest.mark.slow
def test_planted_bugs_one_bug() -> None:
    proc = _run(["tools/planted_bugs.py", "--only", "env-action-scale"], timeout=600)
    out = _json(proc.stdout)
    assert (out["planted"], out["caught"], out["survivors"]) == (1, 1, [])
    assert out["results"][0]["by"].startswith("tests/env/")


def test_results_tables_command(tmp_path: Path) -> None:
    artifacts = _artifacts(tmp_path)
    readme = tmp_path / "results.md"
    readme.write_text((ROOT / "docs/results.md").read_text())
    args = ["tools/results_tables.py", "--artifacts", str(artifacts), "--readme", str(readme)]
    assert "result tables rewritten" in _run(args).stdout
    assert "| `pretrain@fld` | 600 |" in readme.read_text()
    _run([*args, "--check"])  # now up to date: exit 0


@pytest.mark.slow
def test_speed_tables(tmp_path: Path) -> None:
    """--run renders the benchmarks' JSON into the block (and keeps it there), --check
    accepts that block and refuses a hand-edited figure."""
    readme = tmp_path / "README.md"
    readme.write_text(f"# t\n\nbefore\n\n{st.BEGIN}\nold\n{st.END}\n\nafter\n")
    args = ["tools/speed_tables.py", "--readme", str(readme)]
    assert "speed tables rewritten" in _run([*args, "--run", "--smoke"]).stdout
    text = readme.read_text()
    assert text.startswith(f"# t\n\nbefore\n\n{st.BEGIN}\n") and text.endswith(
        f"{st.END}\n\nafter\n") and "old" not in text
    data = st.embedded(text, readme)  # kept beside it, named in the block
    assert "<!-- speed data: docs/data/readme-speed.json -->" in text
    assert json.loads((tmp_path / "docs/data/readme-speed.json").read_text()) == data
    assert set(data) >= {"latent", "env", "profile", "commit", "date"} and data["smoke"]
    _finite(data["env"], ("physics_steps_per_s", "env_steps_per_s", "pretrain_steps_per_s"))
    assert f"| 4 robots | {data['env']['physics_steps_per_s']:,.0f} |" in text
    _run([*args, "--check"])
    figure = f"{data['latent']['decode_per_s']:,.0f}"
    readme.write_text(text.replace(f"| {figure} |", "| 1 |", 1))
    proc = subprocess.run([sys.executable, *args, "--check"], cwd=ROOT, env=ENV,
                          capture_output=True, text=True)
    assert proc.returncode == 1 and "differ from their data" in proc.stderr
    _run([*args, "--render"])  # rendered anew from the block's own data
    assert readme.read_text() == text
    # before/after: this tree against itself, in turns; a block after the speed block
    out = _run([*args, "--compare", str(ROOT), "--smoke", "--repeats", "2"]).stdout
    assert "before/after table rewritten" in out
    text = readme.read_text()
    assert text.index(st.END) < text.index(st.CMP_BEGIN) < text.index(st.CMP_END)
    cmp = st.embedded(text, readme, "before/after")
    assert cmp["repeats"] == 2 and [len(cmp["runs"][k]) for k in ("before", "after")] == [2, 2]
    for run in cmp["runs"]["before"] + cmp["runs"]["after"]:
        _finite(run, ("physics_steps_per_s", "env_steps_per_s", "pretrain_steps_per_s",
                      "ratio", "pretrain_ratio"))
    median = st._median([r["env_steps_per_s"] for r in cmp["runs"]["after"]])
    assert "| environment (steps/s) | " in text and f"{median:,.0f}" in text
    _run([*args, "--check"])
    at = text.index(st.CMP_BEGIN)  # a figure of the before/after block edited by hand
    edited = text[at:].replace("| env / physics |", "| env / physics | 9 |", 1)
    readme.write_text(text[:at] + edited)
    proc = subprocess.run([sys.executable, *args, "--check"], cwd=ROOT, env=ENV,
                          capture_output=True, text=True)
    assert proc.returncode == 1 and "before/after tables differ" in proc.stderr
    _run([*args, "--render"])
    assert readme.read_text() == text


def test_speed_tables_median_and_bad_baseline(tmp_path: Path) -> None:
    assert st._median([3.0, 1.0, 2.0]) == 2.0 and st._median([4.0, 1.0, 2.0, 3.0]) == 2.5
    with pytest.raises(SystemExit, match="no benchmarks/env.py: not a checkout"):
        st.compare(tmp_path, 4, None, None, 1, True)


def test_speed_tables_check_of_the_readme_and_bad_blocks(tmp_path: Path) -> None:
    assert st.main(["--check"]) == 0  # the committed docs/speed.md: both blocks = their data
    assert st._kinds_in((ROOT / "docs/speed.md").read_text(), ROOT / "docs/speed.md") == [
        "speed", "before/after"]
    readme = tmp_path / "README.md"
    readme.write_text("# no block\n")
    with pytest.raises(SystemExit, match="README.md: no '<!-- speed: begin.* or '<!-- speed "
                                         "before/after: begin"):
        st.main(["--readme", str(readme), "--check"])
    readme.write_text(f"{st.CMP_BEGIN}\nold\n{st.CMP_END}\n")  # only a before/after block
    with pytest.raises(SystemExit, match="README.md: no '<!-- speed: begin"):
        st.main(["--readme", str(readme), "--run", "--smoke"])
    readme.write_text(f"{st.BEGIN}\n| a |\n{st.END}\n")
    st.SPEED.data_path(readme).parent.mkdir(parents=True)
    st.SPEED.data_path(readme).write_text("{not json")
    with pytest.raises(SystemExit, match="speed block's data is not JSON"):
        st.main(["--readme", str(readme), "--check"])
    st.SPEED.data_path(readme).unlink()
    with pytest.raises(SystemExit, match="readme-speed.json: the speed block's data is missing "
                                         "\\(the block is in .*README.md\\)"):
        st.main(["--readme", str(readme), "--check"])


def test_standing_check() -> None:
    out = _json(_run(["tools/standing_check.py"]).stdout)
    assert set(out) >= {"free", "welded", "static_torque"}
    for kp, row in out["free"].items():
        fall = row["falls_below_0.60_at_s"]  # None: it stood the whole run
        assert float(kp) > 0 and (fall is None or 0 < fall <= out["seconds"])
        _finite(row, ("final_height",))
    for kp, row in out["welded"].items():
        assert float(kp) > 0
        _finite(row, tuple(k for k in row if isinstance(row[k], int | float)))


@pytest.mark.skipif(not URDF.is_file(), reason="FLD's URDF in ../shared/robots")
def test_write_mjcf_reproduces_the_model(tmp_path: Path) -> None:
    out = tmp_path / "mit_humanoid.xml"
    _run(["tools/write_mjcf.py", str(URDF), str(out)])
    assert out.read_text() == (ROOT / "bmi/robot/mit_humanoid.xml").read_text()
