from __future__ import annotations

from pathlib import Path

import pytest
import torch

from bmi.config import PrepareConfig, TrainLatentConfig, from_dict
from bmi.data.prepare import prepare
from bmi.data.prepared_dataset import PreparedDataset
from bmi.data.synthetic import write_synthetic_dataset
from bmi.errors import BmiError
from bmi.latent import trainer
from bmi.latent.buffer import LatentBuffer, build_buffer
from bmi.latent.checkpoint import load_latent_model, save_latent_model
from bmi.latent.losses import LossTerms


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> PreparedDataset:
    from tests.conftest import profile

    raw = tmp_path_factory.mktemp("raw")
    write_synthetic_dataset(raw, trajectories=2, steps=70, seed=0)
    return prepare(from_dict(PrepareConfig, profile("smoke")["prepare"], "prepare"), raw).train


def cfg(params: dict) -> TrainLatentConfig:
    return from_dict(TrainLatentConfig, params["train_latent"], "train_latent")


def test_same_seed_same_metrics(data: PreparedDataset, smoke_params: dict) -> None:
    _, first = trainer.train_latent(data, cfg(smoke_params), beta=1.0)
    _, second = trainer.train_latent(data, cfg(smoke_params), beta=1.0)
    assert len(first) == 2
    for a, b in zip(first, second, strict=True):
        assert a.keys() == b.keys()
        for key in a:
            assert abs(a[key] - b[key]) <= 1e-6, key


def test_fld_measures_latent_error_without_optimising_it(data: PreparedDataset,
                                                         smoke_params: dict) -> None:
    _, history = trainer.train_latent(data, cfg(smoke_params), beta=0.0)
    assert history[-1]["train/latent_error"] == 0.0
    assert history[-1]["eval/latent_error"] > 0.0


def test_nan_loss_stops_with_the_iteration(data: PreparedDataset, smoke_params: dict,
                                           monkeypatch) -> None:
    real = trainer.multi_step_loss
    calls = {"n": 0}

    def poisoned(*args, **kwargs):
        terms = real(*args, **kwargs)
        calls["n"] += 1
        if calls["n"] > 2 and kwargs.get("measure_latent") is not True:
            return LossTerms(terms.total * float("nan"), terms.motion, terms.latent)
        return terms

    monkeypatch.setattr(trainer, "multi_step_loss", poisoned)
    with pytest.raises(BmiError, match=r"loss became nan at iteration 1"):
        trainer.train_latent(data, cfg(smoke_params), beta=1.0)


def test_too_short_trajectories(data: PreparedDataset, smoke_params: dict) -> None:
    smoke_params["train_latent"]["horizon"] = 100
    with pytest.raises(BmiError, match="no trajectory holds 151 frames"):
        trainer.train_latent(data, cfg(smoke_params), beta=1.0)


def test_checkpoint_and_buffer_round_trip(tmp_path: Path, data: PreparedDataset,
                                          smoke_params: dict) -> None:
    model, _ = trainer.train_latent(data, cfg(smoke_params), beta=1.0)
    mean, std = torch.from_numpy(data.mean), torch.from_numpy(data.std)
    save_latent_model(tmp_path / "model.pt", model, mean, std, "scae", 1.0, {"x": 1})
    ckpt = load_latent_model(tmp_path / "model.pt")
    assert ckpt.variant == "scae" and not ckpt.model.training
    x = torch.randn(3, 27, 51)
    with torch.no_grad():
        assert torch.allclose(ckpt.model(x).prediction, model.eval()(x).prediction)
    buffer = build_buffer(ckpt.model, data, stride=5, batch_size=64, model_sha256="abc")
    buffer.save(tmp_path / "buffer.pt")
    again = LatentBuffer.load(tmp_path / "buffer.pt")
    assert again.model_sha256 == "abc" and again.motion_names == data.motion_names
    assert again.theta().shape == (len(again.motion_id), 24)
    assert torch.equal(again.params.frequency, buffer.params.frequency)
    stats = again.stats()
    assert torch.all(stats["min"] <= stats["mean"]) and torch.all(stats["mean"] <= stats["max"])


def test_bad_checkpoints(tmp_path: Path) -> None:
    (tmp_path / "trunc.pt").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(BmiError, match="trunc.pt: not a readable torch file"):
        load_latent_model(tmp_path / "trunc.pt")
    torch.save({"format": "something else"}, tmp_path / "other.pt")
    with pytest.raises(BmiError, match="other.pt: not a latent model checkpoint"):
        load_latent_model(tmp_path / "other.pt")
    with pytest.raises(BmiError, match="other.pt: not a latent buffer"):
        LatentBuffer.load(tmp_path / "other.pt")


def test_each_iteration_draws_its_groups_and_makes_epochs_x_minibatches_updates(
        data: PreparedDataset, smoke_params: dict, monkeypatch) -> None:
    real = trainer.multi_step_loss
    batches: list[tuple[int, ...]] = []

    def recording(model, groups, horizon, *args, **kwargs):
        if kwargs.get("measure_latent") is not True:  # training, not the evaluation
            batches.append(tuple(groups.shape))
        return real(model, groups, horizon, *args, **kwargs)

    monkeypatch.setattr(trainer, "multi_step_loss", recording)
    smoke_params["train_latent"] |= {"iterations": 2, "epochs": 2, "minibatches": 3,
                                     "samples_per_iteration": 12}
    c = cfg(smoke_params)
    trainer.train_latent(data, c, beta=1.0)
    length = c.model.window + c.horizon
    # 2 iterations x 2 epochs x 3 minibatches of 12 / 3 groups, each window + N frames
    assert batches == [(4, length, 27)] * 12


def test_groups_stay_within_one_trajectory_by_hand() -> None:
    from types import SimpleNamespace

    from bmi.latent.windows import gather_groups, group_starts

    # three trajectories of 5, 3 and 6 frames, one after the other
    fake = SimpleNamespace(segments=lambda: [(0, 0, 0, 5), (0, 1, 5, 3), (1, 0, 8, 6)])
    assert group_starts(fake, 4).tolist() == [0, 1, 8, 9, 10]
    assert group_starts(fake, 4, stride=2).tolist() == [0, 8, 10]
    states = torch.arange(14.0)[:, None].repeat(1, 2)
    got = gather_groups(states, torch.tensor([1, 9]), 4)
    assert got.shape == (2, 4, 2) and got[1, :, 0].tolist() == [9, 10, 11, 12]
