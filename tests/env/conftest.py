"""A small latent model and buffer for environment tests (no pipeline run needed)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import torch

from bmi.config import EnvConfig, from_dict
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.model import LatentParams, PeriodicAutoencoder
from bmi.motion import layout
from bmi.robot.kinematics import default_joint_pos
from tests.conftest import profile


def tiny_checkpoint(seed: int = 0) -> LatentCheckpoint:
    """Random decoder; de-normalisation centred on the default pose, small spread."""
    torch.manual_seed(seed)
    model = PeriodicAutoencoder(layout.STATE_DIM, 51, 8, (8,), (8,), 0.02).eval()
    mean = torch.zeros(layout.STATE_DIM)
    mean[layout.GRAVITY] = torch.tensor([0.0, 0.0, -1.0])
    mean[layout.JOINT_POS] = torch.from_numpy(default_joint_pos()).float()
    std = torch.full((layout.STATE_DIM,), 0.05)
    return LatentCheckpoint(model, mean, std, "scae", 1.0, {})


def tiny_buffer(ckpt: LatentCheckpoint, rows: int = 64, seed: int = 0) -> LatentBuffer:
    g = torch.Generator().manual_seed(seed)
    c = ckpt.model.latent_channels
    params = LatentParams(torch.rand(rows, c, generator=g) - 0.5,
                          0.5 + 1.5 * torch.rand(rows, c, generator=g),
                          0.5 * torch.rand(rows, c, generator=g),
                          0.2 * torch.randn(rows, c, generator=g))
    ids = torch.arange(rows)
    return LatentBuffer(params, ids % 2, ids % 3, ids, ["run", "jog"], "0" * 64,
                        ckpt.model.encoder_digest())


def write_latent_files(folder: Path, target_frame: int | None = None) -> dict[str, Path]:
    """``model.pt`` and ``buffer.pt`` of the tiny model, as the pipeline writes them (its
    target frame the window's last, or ``target_frame``)."""
    from bmi.latent.checkpoint import save_latent_model

    ckpt = tiny_checkpoint()
    if target_frame is not None:
        ckpt.model.target_frame = target_frame
    save_latent_model(folder / "model.pt", ckpt.model, ckpt.mean, ckpt.std, "scae", 1.0, {})
    tiny_buffer(ckpt).save(folder / "buffer.pt")
    return {"model": folder / "model.pt", "buffer": folder / "buffer.pt"}


def write_prepared_files(folder: Path) -> Path:
    """A prepared training folder (``folder / "prepared"``) of the synthetic dataset's 13
    motions, one 80-frame trajectory each, as the prepare stage writes it."""
    from bmi.config import PrepareConfig
    from bmi.data.prepare import prepare
    from bmi.data.prepared_dataset import write_prepared
    from bmi.data.synthetic import write_synthetic_dataset

    write_synthetic_dataset(folder / "raw", trajectories=1, steps=80, seed=1)
    cfg = from_dict(PrepareConfig, profile("smoke")["prepare"], "prepare")
    write_prepared(folder / "prepared", prepare(cfg, folder / "raw").train)
    return folder / "prepared"


def env_params(**overrides: Any) -> dict[str, Any]:
    """The smoke profile's env section with top-level overrides."""
    data = copy.deepcopy(profile("smoke")["env"])
    data.update(overrides)
    return data


def env_config(**overrides: Any) -> EnvConfig:
    return from_dict(EnvConfig, env_params(**overrides), "env")


@pytest.fixture(scope="module")
def ckpt() -> LatentCheckpoint:
    return tiny_checkpoint()


@pytest.fixture(scope="module")
def buffer(ckpt: LatentCheckpoint) -> LatentBuffer:
    return tiny_buffer(ckpt)
