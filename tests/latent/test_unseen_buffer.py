"""Unseen motions through the trained encoder: their windows, normalised with the training
motions' statistics, give the latent parameters the model computes on them by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from bmi.config import PrepareConfig, from_dict
from bmi.data.prepare import prepare
from bmi.data.synthetic import write_synthetic_dataset
from bmi.io import save_tensors, write_json
from bmi.latent.buffer import LatentBuffer, build_buffer
from bmi.latent.model import PeriodicAutoencoder
from tests.conftest import profile


@pytest.fixture(scope="module")
def splits(tmp_path_factory):
    raw = tmp_path_factory.mktemp("raw")
    write_synthetic_dataset(raw, trajectories=2, steps=70, seed=0)
    rt = tmp_path_factory.mktemp("rt")
    (rt / "motions").mkdir()
    clip = torch.load(raw / "motion_data_jump.pt", weights_only=True)[:1, 5:]  # 65 frames
    save_tensors(rt / "motions" / "motion_data_mocap_hop.pt", clip)
    write_json(rt / "manifest.json", {"motions": [{"name": "mocap_hop",
                                                   "file": "motions/motion_data_mocap_hop.pt"}]})
    cfg = from_dict(PrepareConfig, profile("smoke")["prepare"], "prepare")
    return prepare(cfg, raw, rt)


def _model() -> PeriodicAutoencoder:
    torch.manual_seed(3)
    return PeriodicAutoencoder(27, 11, 3, (6,), (6,), 0.02)


def test_unseen_windows_encode_by_hand(splits) -> None:
    train, unseen = splits
    model = _model()
    buffer = build_buffer(model, unseen, stride=4, batch_size=5, model_sha256="d" * 64)
    # by hand: the clip's 65 frames, windows of 11 starting every 4th frame: 0, 4, ..., 52
    starts = np.arange(0, 65 - 11 + 1, 4)
    assert buffer.start_frame.tolist() == starts.tolist()
    assert buffer.motion_names == ["mocap_hop"] and set(buffer.motion_id.tolist()) == {0}
    z = torch.from_numpy((unseen.latent - train.mean) / train.std).float()  # training stats
    windows = torch.stack([z[s:s + 11] for s in starts]).transpose(1, 2)
    model.eval()
    with torch.no_grad():
        expected = model.latent_params(model.encode(windows))
    for got, want in zip(buffer.params, expected, strict=True):
        torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)
    assert buffer.encoder_digest == model.encoder_digest()
    # the training buffer labels only the training motions
    trained = build_buffer(model, train, stride=4, batch_size=64, model_sha256="d" * 64)
    assert trained.motion_names == train.motion_names and "mocap_hop" not in trained.motion_names


def test_no_unseen_motion_gives_an_empty_buffer_that_round_trips(tmp_path: Path) -> None:
    raw = tmp_path / "raw"
    write_synthetic_dataset(raw, trajectories=2, steps=40, seed=0)
    cfg = from_dict(PrepareConfig, profile("smoke")["prepare"], "prepare")
    unseen = prepare(cfg, raw).unseen
    buffer = build_buffer(_model(), unseen, stride=1, batch_size=8, model_sha256="e" * 64)
    assert buffer.params.phase.shape == (0, 3) and buffer.motion_names == []
    buffer.save(tmp_path / "unseen.pt")
    again = LatentBuffer.load(tmp_path / "unseen.pt")
    assert again.params.frequency.shape == (0, 3) and len(again.motion_id) == 0
    assert torch.isnan(again.stats()["mean"]).all()
