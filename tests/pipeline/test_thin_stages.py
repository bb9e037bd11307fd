"""Stages stay thin: each pipeline script's ``main`` parses, builds, calls ``bmi`` and
writes, in at most ``MAX_MAIN_LINES`` lines; the work lives in ``bmi``."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MAX_MAIN_LINES = 50
SCRIPTS = sorted((ROOT / "pipeline").glob("*.py"))


def main_lines(source: str) -> int:
    """Lines of the module-level ``main`` function, from ``def`` to its last line."""
    for node in ast.parse(source).body:
        if isinstance(node, ast.FunctionDef) and node.name == "main":
            assert node.end_lineno is not None
            return node.end_lineno - node.lineno + 1
    raise AssertionError("no main function")


def test_main_lines_by_hand() -> None:
    assert main_lines("import x\n\n\ndef main() -> None:\n    a = 1\n    print(a)\n") == 3
    with pytest.raises(AssertionError, match="no main"):
        main_lines("def other() -> None:\n    pass\n")


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.name for s in SCRIPTS])
def test_stage_main_is_short(script: Path) -> None:
    assert main_lines(script.read_text()) <= MAX_MAIN_LINES


def test_every_stage_of_the_dag_has_a_script_here() -> None:
    text = (ROOT / "dvc.yaml").read_text()
    assert len(SCRIPTS) >= 10 and all(f"pipeline/{s.name}" in text for s in SCRIPTS)
