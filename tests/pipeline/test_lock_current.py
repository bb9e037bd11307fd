"""The committed dvc.lock describes this tree: no stage's code or params changed since."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from typing import Any

from tests.conftest import ROOT


def stale_inputs(status: dict[str, Any], tracked: set[str]) -> dict[str, list[str]]:
    """Per stage, the git-tracked deps and the params that ``dvc status --json`` reports
    changed. Other stages' outputs and fetched data (not in git) are left out: a fresh
    clone has none of them."""
    stale: dict[str, list[str]] = {}
    for stage, changes in status.items():
        for change in changes:
            if not isinstance(change, dict):
                continue
            for path, how in change.get("changed deps", {}).items():
                if isinstance(how, dict):  # a params file: {key: "modified"}
                    stale.setdefault(stage, []).extend(f"{path}:{k}" for k in sorted(how))
                elif path in tracked or any(t.startswith(path.rstrip("/") + "/")
                                            for t in tracked):
                    stale.setdefault(stage, []).append(f"{path} ({how})")
    return stale


def test_stale_inputs_by_hand() -> None:
    status = {
        "prepare": [{"changed deps": {"data/raw/fld_mit_humanoid": "deleted"}},
                    {"changed outs": {"artifacts/prepare": "not in cache"}}],
        "pretrain@fld": [{"changed deps": {"bmi/env": "modified",
                                           "artifacts/prepare": "deleted",
                                           "params.yaml": {"pretrain.iterations": "modified"}}}],
        "report": ["always changed"],
    }
    tracked = {"bmi/env/tracking_env.py", "params.yaml", "data/raw/README.md"}
    assert stale_inputs(status, tracked) == {
        "pretrain@fld": ["bmi/env (modified)", "params.yaml:pretrain.iterations"]}


def test_committed_lock_matches_the_code_and_params() -> None:
    env = os.environ | {"DVC_NO_ANALYTICS": "1"}
    run = subprocess.run([sys.executable, "-m", "dvc", "status", "--json"], cwd=ROOT,
                         env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    tracked = set(subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True,
                                 text=True, check=True).stdout.split())
    stale = stale_inputs(json.loads(run.stdout or "{}"), tracked)
    assert not stale, (f"dvc.lock is older than these inputs (rerun `dvc repro` and commit "
                       f"dvc.lock): {stale}")
