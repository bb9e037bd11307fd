"""The latent buffer: (phase, f, a, b) of every dataset window, with motion labels.

The tracking environment samples (f, a, b) from it at reset, and normalises them with
its statistics. It records the SHA-256 of the latent-model checkpoint that produced it
and the digest of that model's encoder (``PeriodicAutoencoder.encoder_digest``), which the
environment checks, so a buffer is never paired with another model by mistake (a model
whose decoder alone was fine-tuned keeps its encoder and stays compatible).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from bmi.data.prepared_dataset import PreparedDataset
from bmi.io import load_format, malformed, save_tensors
from bmi.latent.model import LatentParams, PeriodicAutoencoder
from bmi.latent.windows import gather_groups, group_starts

FORMAT = "bmi.latent_buffer/2"


@dataclass(frozen=True)
class LatentBuffer:
    """Latent parameters of W windows. Param shapes: ``(W, c)``; labels: ``(W,)``."""

    params: LatentParams
    motion_id: torch.Tensor
    trajectory: torch.Tensor
    start_frame: torch.Tensor
    motion_names: list[str]
    model_sha256: str
    encoder_digest: str

    def theta(self) -> torch.Tensor:
        """(f, a, b) concatenated. Shape: ``(W, 3c)``."""
        return torch.cat([self.params.frequency, self.params.amplitude, self.params.offset], 1)

    def stats(self) -> dict[str, torch.Tensor]:
        """min, max, mean, std of (f, a, b) over the buffer. Each shape: ``(3c,)``."""
        theta = self.theta()
        if len(theta) == 0:  # a buffer of no motion (an empty unseen split)
            nan = torch.full(theta.shape[1:], float("nan"))
            return {"min": nan, "max": nan, "mean": nan, "std": nan}
        return {"min": theta.min(0).values, "max": theta.max(0).values,
                "mean": theta.mean(0), "std": theta.std(0)}

    def save(self, path: Path) -> None:
        save_tensors(path, {
            "format": FORMAT, **self.params._asdict(),
            "motion_id": self.motion_id, "trajectory": self.trajectory,
            "start_frame": self.start_frame, "motion_names": list(self.motion_names),
            "model_sha256": self.model_sha256, "encoder_digest": self.encoder_digest,
            "stats": self.stats(),
        })

    @staticmethod
    def load(path: str | Path) -> LatentBuffer:
        path = Path(path)
        data = load_format(path, "latent buffer", FORMAT)
        try:
            params = LatentParams(*(data[k] for k in LatentParams._fields))
            n = params.phase.shape[0]
            if any(p.shape != params.phase.shape for p in params) or data["motion_id"].shape \
                    != (n,):
                raise ValueError("arrays of different lengths")
            return LatentBuffer(params, data["motion_id"], data["trajectory"],
                                data["start_frame"], list(data["motion_names"]),
                                str(data["model_sha256"]), str(data["encoder_digest"]))
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise malformed(path, "latent buffer", exc) from None


@torch.no_grad()
def build_buffer(model: PeriodicAutoencoder, data: PreparedDataset, stride: int,
                 batch_size: int, model_sha256: str) -> LatentBuffer:
    """Encode every ``stride``-th window of every trajectory (eval mode), normalised with
    ``data``'s statistics (for unseen motions, the training motions'). A dataset of no
    motion gives a buffer of no row."""
    model.eval()
    states = data.normalized_latent()
    c = model.latent_channels
    starts = (torch.from_numpy(group_starts(data, model.window, stride)) if len(data.frames)
              else torch.zeros(0, dtype=torch.int64))
    chunks = [LatentParams(*(torch.zeros(0, c) for _ in LatentParams._fields))]
    for chunk in torch.split(starts, batch_size) if len(starts) else ():
        windows = gather_groups(states, chunk, model.window).transpose(1, 2)  # (B, d, H)
        chunks.append(model.latent_params(model.encode(windows)))
    params = LatentParams(*(torch.cat(p) for p in zip(*chunks, strict=True)))
    frames = data.frames.iloc[starts.numpy()]
    return LatentBuffer(params, torch.from_numpy(frames["motion_id"].to_numpy(np.int64).copy()),
                        torch.from_numpy(frames["trajectory"].to_numpy(np.int64).copy()),
                        starts.to(torch.int64), data.motion_names, model_sha256,
                        model.encoder_digest())


def pick_rows(buffer: LatentBuffer, motion: str, count: int) -> list[int]:
    """``count`` buffer rows of ``motion``, evenly spaced over its windows."""
    rows = (buffer.motion_id == buffer.motion_names.index(motion)).nonzero().flatten()
    picks = np.linspace(0, len(rows) - 1, count).round().astype(int)
    return [int(rows[i]) for i in picks]
