"""What a command's ``--help`` must be: usage first, fast, side-effect free, and naming only
files and sections that exist (shared by the scripts' and the ``bmi`` CLI's help tests)."""

from __future__ import annotations

import os
import re
import subprocess
import time
from pathlib import Path

from tests.conftest import ROOT

HELP_SECONDS = 10.0
"""The most a ``--help`` may take (issue 40: it imports, parses and prints, nothing else)."""

_PATH = re.compile(r"(?<![\w/.-])((?:README|(?:docs|tools|benchmarks|pipeline|bmi|profiles|"
                   r"sweeps|tests)/[\w./-]+)\.(?:md|py|sh|yaml))\b")
_PLACEHOLDER = re.compile(r"\b(?!README\b)[A-Z][A-Z_]+\b")  # profiles/NAME.yaml
_SECTION = re.compile(r"((?:README|docs/[\w-]+)\.md)\W{0,3}\"([^\"]+)\"")


def dangling_references(text: str) -> list[str]:
    """The repository files ``text`` names that do not exist, and the ``"Section"`` titles it
    names after a Markdown file that has no such heading (``docs/results.md, "Steps to
    skill"`` must find ``## Steps to skill`` there). Line breaks count as spaces; a path with
    a capitalised placeholder (``profiles/NAME.yaml``) is not a file.
    """
    flat = " ".join(text.split())
    missing = [path for path in _PATH.findall(flat) if not (ROOT / path).exists()
               and not _PLACEHOLDER.search(path)]
    for path, title in _SECTION.findall(flat):
        doc = ROOT / path
        headings = {line.lstrip("#").strip() for line in doc.read_text().splitlines()
                    if line.startswith("#")} if doc.is_file() else set()
        if title not in headings:
            missing.append(f'{path} "{title}"')
    return missing


def run_help(command: list[str], cwd: Path, limit_s: float | None = HELP_SECONDS) -> str:
    """``command --help`` in ``cwd`` (an empty folder): its stdout, after asserting that it
    exits 0 within ``limit_s`` (None: no limit), starts with its usage, writes nothing and
    names no file or section that is not there."""
    start = time.perf_counter()
    proc = subprocess.run([*command, "--help"], cwd=cwd, capture_output=True, text=True,
                          timeout=120, env={**os.environ, "PYTHONPATH": str(ROOT)})
    seconds = time.perf_counter() - start
    name = " ".join(command)
    assert proc.returncode == 0, f"{name} --help: exit {proc.returncode}\n{proc.stderr[-2000:]}"
    assert limit_s is None or seconds < limit_s, f"{name} --help took {seconds:.1f} s"
    assert proc.stdout.startswith("usage: "), f"{name}: {proc.stdout[:200]!r}"
    assert not any(cwd.iterdir()), f"{name} --help wrote {sorted(cwd.iterdir())}"
    assert not dangling_references(proc.stdout), (name, dangling_references(proc.stdout))
    return proc.stdout
