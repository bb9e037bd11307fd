"""Fixtures of the retarget tests: a two-joint character, the shared DeepMimic clips."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import ROOT, shared_input

SHARED_MOCAP = ROOT.parent / "shared" / "mocap" / "deepmimic"


def two_joint_doc() -> dict:
    """root -> hip (spherical, 0.5 m under the root) -> knee (revolute, 0.4 m under the
    hip) -> ankle (fixed, 0.1 m under the knee); y up, as DeepMimic's files."""
    def joint(i: int, name: str, kind: str, parent: int, y: float) -> dict:
        return {"ID": i, "Name": name, "Type": kind, "Parent": parent,
                "AttachX": 0.0, "AttachY": y, "AttachZ": 0.0}
    return {"Skeleton": {"Joints": [joint(0, "root", "none", -1, 0.0),
                                    joint(1, "hip", "spherical", 0, -0.5),
                                    joint(2, "knee", "revolute", 1, -0.4),
                                    joint(3, "ankle", "fixed", 2, -0.1)]}}


@pytest.fixture
def two_joint_character(tmp_path: Path) -> Path:
    path = tmp_path / "character.txt"
    path.write_text(json.dumps(two_joint_doc()))
    return path


@pytest.fixture(scope="session")
def shared_mocap() -> Path:
    """The DeepMimic clips: BMI_MOCAP_SOURCE, or ../shared. Never skipped in CI."""
    return shared_input("BMI_MOCAP_SOURCE", SHARED_MOCAP, "humanoid3d_run.txt",
                        "the DeepMimic clips")
