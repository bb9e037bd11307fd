"""The ``prepare`` artifact: every frame of every motion in our conventions, labelled.

Folder layout (written by ``write_prepared``, read by ``PreparedDataset.load``):

- ``dataset.npz``: ``full`` (frames, 52) float32 full states in our conventions,
  ``latent`` (frames, 27) float32 latent states (v, w, g, q), ``mean`` and ``std``
  (27,) per-dimension normalisation over all frames (std + ``std_eps``), ``dt``.
- ``frames.csv``: one row per frame: ``frame, motion, motion_id, trajectory, step,
  time_s``; frames of one (motion, trajectory) are contiguous and in time order.
- ``motions.csv``: one row per motion: ``motion_id, motion, file, sha256,
  trajectories, steps``.
- ``columns.json``: names of the 52 full and 27 latent columns.

The stage writes two such folders: ``train`` (the motions that latent models and policies
learn from; ``mean`` and ``std`` are theirs) and ``unseen`` (motions only evaluated,
normalised with ``train``'s ``mean`` and ``std``; it may hold no motion at all).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from bmi.data.convert import FULL_NAMES, LATENT_NAMES
from bmi.errors import BmiError
from bmi.io import atomic_path

README = __doc__
FRAME_COLUMNS = ("frame", "motion", "motion_id", "trajectory", "step", "time_s")
MOTION_COLUMNS = ("motion_id", "motion", "file", "sha256", "trajectories", "steps")


@dataclass(frozen=True)
class PreparedDataset:
    """Frames and labels of the prepared motions (see the module docstring)."""

    full: np.ndarray
    latent: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    dt: float
    frames: pd.DataFrame
    motions: pd.DataFrame

    @property
    def motion_names(self) -> list[str]:
        return list(self.motions["motion"])

    def segments(self) -> list[tuple[int, int, int, int]]:
        """Contiguous trajectories as ``(motion_id, trajectory, first_frame, length)``."""
        grouped = self.frames.groupby(["motion_id", "trajectory"], sort=True)["frame"]
        return [(int(m), int(t), int(f.min()), int(f.size)) for (m, t), f in grouped]

    def normalized_latent(self) -> torch.Tensor:
        """Normalised latent states. Shape: ``(frames, 27)``."""
        return torch.from_numpy((self.latent - self.mean) / self.std).float()

    @staticmethod
    def load(folder: str | Path) -> PreparedDataset:
        folder = Path(folder)
        path = folder / "dataset.npz"
        if not path.is_file():
            raise BmiError(f"{path}: prepared dataset not found (run the prepare stage)")
        try:
            with np.load(path, allow_pickle=False) as npz:
                arrays = {k: npz[k] for k in ("full", "latent", "mean", "std", "dt")}
            frames = pd.read_csv(folder / "frames.csv")
            motions = pd.read_csv(folder / "motions.csv")
        except (OSError, ValueError, KeyError) as exc:
            raise BmiError(f"{folder}: unreadable prepared dataset: {exc}") from None
        n = len(frames)
        if arrays["full"].shape != (n, 52) or arrays["latent"].shape != (n, 27):
            raise BmiError(f"{path}: arrays do not match frames.csv ({n} frames)")
        return PreparedDataset(arrays["full"], arrays["latent"], arrays["mean"], arrays["std"],
                               float(arrays["dt"]), frames, motions)


def write_prepared(folder: Path, data: PreparedDataset) -> None:
    """Write the artifact files into ``folder`` (itself a temporary folder of the stage)."""
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(folder / "dataset.npz") as tmp, open(tmp, "wb") as f:
        np.savez(f, full=data.full, latent=data.latent, mean=data.mean, std=data.std,
                 dt=np.float64(data.dt))
    data.frames.to_csv(folder / "frames.csv", index=False)
    data.motions.to_csv(folder / "motions.csv", index=False)
    (folder / "columns.json").write_text(
        json.dumps({"full": list(FULL_NAMES), "latent": list(LATENT_NAMES)}, indent=1) + "\n"
    )
    (folder / "README.md").write_text("# prepare artifact\n" + README + "\n")
