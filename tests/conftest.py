"""Shared fixtures: configs from the smoke profile, the real dataset where present."""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATASET = ROOT.parent / "shared" / "datasets" / "fld_mit_humanoid"


def profile(name: str) -> dict[str, Any]:
    return yaml.safe_load((ROOT / "profiles" / f"{name}.yaml").read_text())


@pytest.fixture
def smoke_params() -> dict[str, Any]:
    """A fresh, mutable copy of the smoke profile."""
    return copy.deepcopy(profile("smoke"))


@pytest.fixture(scope="session")
def real_dataset() -> Path:
    """The real dataset: BMI_DATA_SOURCE, or ../shared. Never skipped in CI."""
    path = Path(os.environ.get("BMI_DATA_SOURCE") or SHARED_DATASET)
    if not (path / "motion_data_run.pt").is_file():
        if os.environ.get("CI"):
            pytest.fail(f"the real dataset is missing at {path} in CI")
        pytest.skip(f"real dataset not found at {path} (set BMI_DATA_SOURCE)")
    return path
