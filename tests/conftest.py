"""Shared fixtures: configs from the smoke profile, the real dataset where present."""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import pytest

from bmi.profiles import DEFAULT_PARAMS, apply_text, profile_params

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATASET = ROOT.parent / "shared" / "datasets" / "fld_mit_humanoid"


def profile(name: str) -> dict[str, Any]:
    """The params a profile gives: bmi/default_params.yaml with profiles/NAME.yaml's overrides."""
    return profile_params(ROOT / "profiles" / f"{name}.yaml")


def profile_text(name: str) -> str:
    """The params.yaml that ``bmi profile apply NAME`` writes."""
    return apply_text(DEFAULT_PARAMS.read_text(), ROOT / "profiles" / f"{name}.yaml")


@pytest.fixture
def smoke_params() -> dict[str, Any]:
    """A fresh, mutable copy of the smoke profile."""
    return copy.deepcopy(profile("smoke"))


def shared_input(env: str, default: Path, probe: str, what: str) -> Path:
    """An input folder from ``$env`` or ``default``, checked by its file ``probe``: skipped
    where absent, but never in CI (a failure there)."""
    path = Path(os.environ.get(env) or default)
    if not (path / probe).is_file():
        if os.environ.get("CI"):
            pytest.fail(f"{what} missing at {path} in CI")
        pytest.skip(f"{what} not found at {path} (set {env})")
    return path


@pytest.fixture(scope="session")
def real_dataset() -> Path:
    """The real dataset: BMI_DATA_SOURCE, or ../shared. Never skipped in CI."""
    return shared_input("BMI_DATA_SOURCE", SHARED_DATASET, "motion_data_run.pt",
                        "the real dataset")
