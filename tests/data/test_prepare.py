from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from bmi.config import PrepareConfig, SourceConfig, from_dict
from bmi.data.convert import raw_to_full
from bmi.data.prepare import prepare
from bmi.data.prepared_dataset import PreparedDataset, write_prepared
from bmi.data.synthetic import synthetic_motion, write_synthetic_dataset
from bmi.errors import BmiError


@pytest.fixture
def synthetic_dir(tmp_path: Path) -> Path:
    write_synthetic_dataset(tmp_path / "raw", trajectories=2, steps=80, seed=1)
    return tmp_path / "raw"


def test_prepare_labels_converts_and_normalises(tmp_path: Path, synthetic_dir: Path,
                                                smoke_params: dict) -> None:
    cfg = from_dict(PrepareConfig, smoke_params["prepare"], "prepare")
    data = prepare(cfg, synthetic_dir).train
    assert data.full.shape == (13 * 2 * 80, 52) and data.latent.shape == (13 * 2 * 80, 27)
    assert data.motion_names == list(cfg.motions)
    kick = data.frames[data.frames.motion == "kick"]
    assert len(kick) == 160 and set(kick.trajectory) == {0, 1}
    assert kick.step.max() == 79 and kick.time_s.max() == pytest.approx(79 * 0.02)
    raw = torch.load(synthetic_dir / "motion_data_kick.pt", weights_only=True)
    first = int(kick.frame.iloc[0])
    assert np.allclose(data.full[first:first + 80], raw_to_full(raw[0]).numpy())
    z = data.normalized_latent()
    assert torch.allclose(z.mean(0), torch.zeros(27), atol=1e-4)
    varying = torch.from_numpy(data.latent.std(0) > 1e-3)
    assert varying.sum() >= 20
    assert torch.allclose(z.std(0)[varying], torch.ones(int(varying.sum())), atol=1e-3)
    write_prepared(tmp_path / "art", data)
    again = PreparedDataset.load(tmp_path / "art")
    assert np.array_equal(again.full, data.full) and again.segments() == data.segments()
    assert len(again.segments()) == 26


def test_extra_sources_are_checked_and_added(tmp_path: Path, synthetic_dir: Path,
                                             smoke_params: dict,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # the stage runs in the repository: paths are relative
    extra = Path("data/raw/extra/mine.pt")
    extra.parent.mkdir(parents=True)
    torch.save(synthetic_motion(3, 1, 70, 0.02, torch.Generator().manual_seed(2)), extra)
    cfg = from_dict(PrepareConfig, smoke_params["prepare"], "prepare")
    cfg = dataclasses.replace(cfg, extra_sources=(SourceConfig("my_walk", str(extra),
                                                               "train"),))
    data = prepare(cfg, synthetic_dir).train
    assert data.motion_names[-1] == "my_walk"
    assert (data.frames.motion == "my_walk").sum() == 70
    unseen = dataclasses.replace(cfg, extra_sources=(SourceConfig("my_walk", str(extra),
                                                                  "unseen"),))
    splits = prepare(unseen, synthetic_dir)
    assert "my_walk" not in splits.train.motion_names
    assert splits.unseen.motion_names == ["my_walk"]
    bad = synthetic_motion(3, 1, 70, 0.02, torch.Generator().manual_seed(2))
    bad[0, 10, 30] = float("inf")
    torch.save(bad, extra)
    with pytest.raises(BmiError, match=rf"{extra}: non-finite value"):
        prepare(cfg, synthetic_dir)


def test_an_extra_source_outside_its_folder_is_one_line() -> None:
    with pytest.raises(ValueError, match="'path' '/tmp/mine.pt' must lie under "
                                         "data/raw/extra/"):
        SourceConfig("mine", "/tmp/mine.pt", "train")
    with pytest.raises(ValueError, match="must lie under data/raw/extra/"):
        SourceConfig("mine", "data/raw/extra/../mine.pt", "train")
    SourceConfig("mine", "data/raw/extra/sub/mine.pt", "unseen")


def test_missing_motion_file(synthetic_dir: Path, smoke_params: dict) -> None:
    (synthetic_dir / "motion_data_stride.pt").unlink()
    cfg = from_dict(PrepareConfig, smoke_params["prepare"], "prepare")
    with pytest.raises(BmiError, match=r"motion_data_stride.pt: motion file not found"):
        prepare(cfg, synthetic_dir)


def test_real_dataset_prepares(real_dataset: Path, smoke_params: dict) -> None:
    cfg = from_dict(PrepareConfig, smoke_params["prepare"], "prepare")
    data = prepare(cfg, real_dataset).train
    assert data.full.shape == (31200, 52)
    assert np.allclose(np.linalg.norm(data.full[:, 3:7], axis=1), 1.0, atol=1e-3)
