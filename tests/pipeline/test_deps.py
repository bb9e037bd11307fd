"""Every DVC stage depends on every project file its script imports, and on nothing else.

The walk parses each stage's script, follows its ``bmi`` imports transitively (a module
imports its package's ``__init__`` too), and compares the files found with the stage's
``deps`` in dvc.yaml (a listed folder covers every file under it).
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]


def _module_file(name: str) -> Path | None:
    parts = name.split(".")
    path = ROOT.joinpath(*parts)
    if path.is_dir() and (path / "__init__.py").is_file():
        return path / "__init__.py"
    if path.with_suffix(".py").is_file():
        return path.with_suffix(".py")
    return None


def _imports(path: Path) -> set[str]:
    """Fully qualified names of the ``bmi`` modules a file imports."""
    tree = ast.parse(path.read_text())
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            out.add(base)
            out |= {f"{base}.{a.name}" for a in node.names}  # `from bmi.x import module`
    return {n for n in out if n == "bmi" or n.startswith("bmi.")}


def imported_files(script: Path) -> set[Path]:
    """Every project file ``script`` imports, directly or transitively, and itself."""
    seen: set[Path] = {script}
    todo = [script]
    while todo:
        for name in _imports(todo.pop()):
            parts = name.split(".")
            for k in range(1, len(parts) + 1):  # packages' __init__ run on import
                path = _module_file(".".join(parts[:k]))
                if path is not None and path not in seen:
                    seen.add(path)
                    todo.append(path)
    return seen


def _stages() -> dict[str, dict]:
    """Stage name -> its dvc.yaml definition, matrix and foreach expanded on the first item."""
    data = yaml.safe_load((ROOT / "dvc.yaml").read_text())
    out = {}
    for name, stage in data["stages"].items():
        if "matrix" in stage:
            first = {k: v[0] for k, v in stage["matrix"].items()}
            text = yaml.safe_dump(stage)
            for key, value in first.items():
                text = text.replace("${item." + key + "}", str(value))
            out[name] = yaml.safe_load(text)
        elif "foreach" in stage:
            key, item = next(iter(stage["foreach"].items()))
            text = yaml.safe_dump(stage["do"]).replace("${key}", key)
            for field, value in item.items():
                text = text.replace("${item." + field + "}", str(value))
            out[name] = yaml.safe_load(text)
        else:
            out[name] = stage
    return out


def _covered(path: Path, deps: list[str]) -> bool:
    rel = path.relative_to(ROOT)
    return any(rel == Path(d) or Path(d) in rel.parents for d in deps)


STAGES = _stages()


def _script(cmd: str) -> Path:
    """The stage script of ``python -m pipeline.<name> ...``: ``pipeline/<name>.py``."""
    words = cmd.split()
    assert words[:2] == ["python", "-m"] and words[2].startswith("pipeline."), cmd
    return Path(*words[2].split(".")).with_suffix(".py")


def test_a_stage_imports_the_bmi_of_the_checkout_it_runs_in(tmp_path: Path) -> None:
    """``python pipeline/x.py`` puts pipeline/ first on sys.path, so ``import bmi`` finds the
    editable install's bmi (the main workspace's), not the checkout's: a queued ``dvc exp``
    ran the workspace's code as it was being edited. ``python -m`` puts the checkout first,
    before PYTHONPATH and the editable install."""
    for stage in STAGES.values():
        assert (ROOT / _script(stage["cmd"])).is_file()
    shutil.copytree(ROOT / "bmi", tmp_path / "bmi", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "pipeline", tmp_path / "pipeline",
                    ignore=shutil.ignore_patterns("__pycache__"))
    with open(tmp_path / "bmi/__init__.py", "a") as f:
        f.write("\nprint('the checkout of this stage')\n")
    module = STAGES["fetch"]["cmd"].split()[:3]  # python -m pipeline.fetch
    proc = subprocess.run([sys.executable, *module[1:], "--help"], cwd=tmp_path,
                          capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("the checkout of this stage")


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_stage_lists_every_file_its_script_imports(stage: str) -> None:
    definition = STAGES[stage]
    script = ROOT / _script(definition["cmd"])
    deps = [d for d in definition["deps"] if (ROOT / d).exists() or d.startswith("bmi")]
    code_deps = [d for d in deps if d.startswith(("bmi", "pipeline"))]
    files = imported_files(script)
    missing = sorted(str(f.relative_to(ROOT)) for f in files if not _covered(f, code_deps))
    assert not missing, f"stage {stage} imports {missing} but its deps do not list them"
    if ROOT / "bmi/robot/kinematics.py" in files:  # it loads the robot's MJCF
        files.add(ROOT / "bmi/robot/mit_humanoid.xml")
        assert _covered(ROOT / "bmi/robot/mit_humanoid.xml", code_deps), \
            f"stage {stage} loads the robot model but does not list bmi/robot/mit_humanoid.xml"
    unused = [d for d in code_deps
              if not any(_covered(f, [d]) for f in files)]
    assert not unused, f"stage {stage} lists {unused} in its deps but imports nothing there"


def test_the_walk_follows_imports_transitively() -> None:
    files = {str(f.relative_to(ROOT)) for f in imported_files(ROOT / "pipeline/report.py")}
    # report -> bmi.latent.fidelity -> bmi.motion.replay -> bmi.motion.rotations
    assert {"bmi/latent/fidelity.py", "bmi/motion/replay.py", "bmi/motion/rotations.py",
            "bmi/motion/__init__.py", "bmi/__init__.py"} <= files
