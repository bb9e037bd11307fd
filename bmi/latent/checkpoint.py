"""Latent-model checkpoints: weights, architecture, normalisation and resolved config.

A checkpoint is a plain dict of tensors and primitive values, so it loads with
``weights_only=True``; ``load_latent_model`` checks every field and names the file when
one is missing or malformed.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from bmi.io import load_format, malformed, save_tensors
from bmi.latent.model import PeriodicAutoencoder

FORMAT = "bmi.latent_model/2"
_ARCH_KEYS = ("state_dim", "window", "latent_channels", "encoder_channels",
              "decoder_channels", "dt", "target_frame")


@dataclass(frozen=True)
class LatentCheckpoint:
    """A loaded latent model with what is needed to use it."""

    model: PeriodicAutoencoder
    mean: torch.Tensor  # (d,) normalisation of the latent state
    std: torch.Tensor  # (d,)
    variant: str
    beta: float
    config: dict[str, Any]

    def denormalize(self, states: torch.Tensor) -> torch.Tensor:
        return states * self.std + self.mean

    @property
    def device(self) -> torch.device:
        return self.mean.device

    def to(self, device: torch.device | str) -> LatentCheckpoint:
        """This checkpoint on ``device`` (the model is moved in place, as ``Module.to``)."""
        return dataclasses.replace(self, model=self.model.to(device),
                                   mean=self.mean.to(device), std=self.std.to(device))


def architecture(model: PeriodicAutoencoder) -> dict[str, Any]:
    return {
        "state_dim": model.state_dim, "window": model.window,
        "latent_channels": model.latent_channels,
        "encoder_channels": [c.out_channels for c in model.encoder_convs][:-1],
        "decoder_channels": [c.out_channels for c in model.decoder_convs][:-1],
        "dt": model.dt, "target_frame": model.target_frame,
    }


def save_latent_model(path: Path, model: PeriodicAutoencoder, mean: torch.Tensor,
                      std: torch.Tensor, variant: str, beta: float,
                      config: dict[str, Any]) -> None:
    save_tensors(path, {
        "format": FORMAT, "architecture": architecture(model),
        "state_dict": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "mean": mean.detach().cpu().float(), "std": std.detach().cpu().float(),
        "variant": variant, "beta": float(beta), "config": config,
    })


def load_latent_model(path: str | Path) -> LatentCheckpoint:
    """Load a checkpoint written by ``save_latent_model``; the model is in eval mode."""
    path = Path(path)
    data = load_format(path, "latent model checkpoint", FORMAT)
    try:
        arch = {k: data["architecture"][k] for k in _ARCH_KEYS}
        model = PeriodicAutoencoder(**arch)
        model.load_state_dict(data["state_dict"], strict=True)
        mean, std = data["mean"], data["std"]
        if mean.shape != (arch["state_dim"],) or std.shape != (arch["state_dim"],):
            raise ValueError("normalisation does not match the state size")
        ckpt = LatentCheckpoint(model.eval(), mean, std, str(data["variant"]),
                                float(data["beta"]), dict(data["config"]))
    except (KeyError, TypeError, ValueError, RuntimeError, AttributeError) as exc:
        raise malformed(path, "latent model checkpoint", exc) from None
    return ckpt
