"""Imports run one way: each part of ``bmi`` imports only the parts below it.

``LAYERS`` lists the parts from the bottom up; a module may import its own part and any
part of a lower layer, never one of its own layer or above (every import counts, those
inside functions too). So ``bmi.motion`` (names, the state layout, rotations, replay, the
kick and jump metrics) is the leaf that params, data, the env, retargeting, training and
evaluation all build on, and editing an evaluation metric touches nothing below ``bmi.eval``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "markdown", "robot"),
    ("io", "motion", "stage", "writer", "perf", "doc_figures"),
    ("config", "doc_block", "doc_pictures"),
    ("data", "sim", "profiles", "experiments"),
    ("latent",),
    ("env", "retarget", "view"),
    ("rl",),
    ("eval",),
    ("export",),
    ("cli",),
)
RANK = {part: rank for rank, parts in enumerate(LAYERS) for part in parts}


def part_of(module: str) -> str:
    """``bmi.eval.tables`` -> ``eval``; ``bmi`` itself -> ``""``."""
    return module.split(".")[1] if module.count(".") else ""


def module_imports(path: Path) -> set[str]:
    """The ``bmi`` modules a file imports (absolute imports; the project uses no others)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module)
    return {n for n in names if n == "bmi" or n.startswith("bmi.")}


def violations(modules: dict[str, set[str]]) -> list[str]:
    """``"a -> b"`` for every import of module a that reaches its own layer or above."""
    out = []
    for module, imported in sorted(modules.items()):
        here = part_of(module)
        for name in sorted(imported):
            there = part_of(name)
            if there in ("", here):
                continue
            if RANK[there] >= RANK[here]:
                out.append(f"{module} -> {name}")
    return out


def _package_modules() -> dict[str, set[str]]:
    out = {}
    for path in sorted((ROOT / "bmi").rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[module] = module_imports(path)
    return out


MODULES = _package_modules()


def test_every_part_of_bmi_has_a_layer() -> None:
    parts = {part_of(m) for m in MODULES} - {""}
    assert parts <= set(RANK), f"parts of bmi with no layer in LAYERS: {parts - set(RANK)}"


def test_imports_run_downward() -> None:
    assert violations(MODULES) == []


@pytest.mark.parametrize(("importer", "forbidden"), [
    ("rl", "eval"), ("view", "eval"), ("retarget", "eval"), ("retarget", "env"),
    ("config", "data"), ("motion", "env"), ("motion", "eval")])
def test_named_directions_are_absent(importer: str, forbidden: str) -> None:
    found = [f"{m} -> {n}" for m, names in MODULES.items() if part_of(m) == importer
             for n in names if part_of(n) == forbidden]
    assert found == []


def test_motion_imports_only_the_robot() -> None:
    reached = {part_of(n) for m, names in MODULES.items() if part_of(m) == "motion"
               for n in names} - {"motion"}
    assert reached == {"robot"}


def test_a_backward_import_is_reported() -> None:
    modules = {"bmi.rl.decoder_drift": {"bmi.eval.fidelity", "bmi.latent.buffer"},
               "bmi.eval.tables": {"bmi", "bmi.eval.metrics", "bmi.rl.ppo"},
               "bmi.view.frames": {"bmi.eval.replay"}, "bmi.env.rewards": {"bmi.env"}}
    assert violations(modules) == ["bmi.rl.decoder_drift -> bmi.eval.fidelity",
                                   "bmi.view.frames -> bmi.eval.replay"]
    # same layer counts as upward: env and retarget may not import each other
    assert violations({"bmi.retarget.validation": {"bmi.env.rotations"}}) == [
        "bmi.retarget.validation -> bmi.env.rotations"]
