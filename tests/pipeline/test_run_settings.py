"""Run settings (bmi.config.RUN_SETTINGS) are tracked by no stage; every other key is."""

from __future__ import annotations

import yaml

from bmi.config import RUN_SETTINGS
from tests.conftest import ROOT

STAGES_READING = {"pretrain": ("env", "pretrain"), "finetune": ("env", "pretrain"),
                  "evaluate": ("env", "pretrain")}


def _params_of(spec: dict) -> list[str]:
    return (spec.get("do") or spec)["params"]


def test_dvc_tracks_every_key_but_the_run_settings() -> None:
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    for stage, sections in STAGES_READING.items():
        listed = _params_of(stages[stage])
        for section in sections:
            skip = RUN_SETTINGS.get(section, ())
            expected = {f"{section}.{k}" for k in params[section] if k not in skip}
            got = {p for p in listed if p.split(".")[0] == section}
            assert got == expected, (stage, sorted(got ^ expected))
    for stage, spec in stages.items():  # nobody tracks a run setting or its whole section
        for entry in _params_of(spec):
            for section, keys in RUN_SETTINGS.items():
                assert entry != section, f"stage {stage} tracks all of {section!r}"
                assert entry not in {f"{section}.{k}" for k in keys}, (stage, entry)
