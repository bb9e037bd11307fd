"""The ``prepare`` stage's work: check, convert, label and normalise the motions."""

from __future__ import annotations

import json
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from bmi.config import PrepareConfig, to_dict
from bmi.data.convert import full_to_latent, raw_to_full
from bmi.data.fetch import motion_filename
from bmi.data.motion_file import MotionChecks, load_motion
from bmi.data.prepared_dataset import FRAME_COLUMNS, MOTION_COLUMNS, PreparedDataset
from bmi.errors import BmiError
from bmi.io import sha256


def checks_from(cfg: PrepareConfig) -> MotionChecks:
    return MotionChecks(cfg.min_base_height, cfg.max_base_height, cfg.quat_norm_tol)


def retargeted_sources(retargeted_dir: Path) -> list[tuple[str, Path]]:
    """``(name, file)`` of the retarget stage's motions, in its manifest's order."""
    manifest = retargeted_dir / "manifest.json"
    try:
        motions = json.loads(manifest.read_text())["motions"]
        return [(entry["name"], retargeted_dir / entry["file"]) for entry in motions]
    except FileNotFoundError:
        raise BmiError(f"{manifest}: not found (run the retarget stage)") from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise BmiError(f"{manifest}: not a retarget manifest ({exc!r})") from None


def split_sources(cfg: PrepareConfig, dataset_dir: Path, retargeted_dir: Path | None = None
                  ) -> tuple[list[tuple[str, Path]], list[tuple[str, Path]]]:
    """``(train, unseen)`` motions as ``(name, file)``: the dataset's, the user's extra
    sources (each where its ``use`` puts it), then the retarget stage's (if
    ``retargeted_dir``), which join the training motions (``cfg.retargeted``: ``train``),
    are only evaluated (``unseen``) or are left out (``none``). Names must be unique: a
    clash is an error naming both files."""
    own = [*((m, dataset_dir / motion_filename(m)) for m in cfg.motions),
           *((s.name, Path(s.path)) for s in cfg.extra_sources if s.use == "train")]
    own_unseen = [(s.name, Path(s.path)) for s in cfg.extra_sources if s.use == "unseen"]
    clips = (retargeted_sources(retargeted_dir)
             if retargeted_dir is not None and cfg.retargeted != "none" else [])
    seen: dict[str, Path] = {}
    for name, path in own + own_unseen + clips:
        if name in seen:
            raise BmiError(f"motion name {name!r} is used twice, by {seen[name]} and {path} "
                           "(prepare.motions, prepare.extra_sources and the retargeted "
                           "motions must not share names: see retarget.motion_prefix)")
        seen[name] = path
    if cfg.retargeted == "train":
        return own + clips, own_unseen
    return own, own_unseen + clips


class PreparedSplits(NamedTuple):
    """The ``prepare`` stage's two datasets: ``train``, the motions the latent models and
    the policies learn from (their normalisation is theirs alone), and ``unseen``, the
    motions only evaluated, normalised with ``train``'s statistics (``prepare.retargeted``).
    """

    train: PreparedDataset
    unseen: PreparedDataset


def _load(sources: list[tuple[str, Path]], checks: MotionChecks, dt: float
          ) -> tuple[np.ndarray, pd.DataFrame, pd.DataFrame]:
    """Full states ``(F, 52)`` float32, frame labels and motion rows of ``sources``."""
    full_blocks, frame_rows, motion_rows = [np.zeros((0, 52), np.float32)], [], []
    offset = 0
    for motion_id, (name, path) in enumerate(sources):
        raw = load_motion(path, checks)  # raises BmiError naming the file
        trajectories, steps, _ = raw.shape
        full_blocks.append(raw_to_full(raw).reshape(-1, 52).numpy())
        traj = np.repeat(np.arange(trajectories), steps)
        step = np.tile(np.arange(steps), trajectories)
        frame_rows.append(pd.DataFrame({
            "frame": np.arange(offset, offset + trajectories * steps),
            "motion": name, "motion_id": motion_id, "trajectory": traj, "step": step,
            "time_s": step * dt,
        }))
        motion_rows.append({"motion_id": motion_id, "motion": name, "file": path.name,
                            "sha256": sha256(path), "trajectories": trajectories,
                            "steps": steps})
        offset += trajectories * steps
    frames = (pd.concat(frame_rows, ignore_index=True) if frame_rows
              else pd.DataFrame(columns=FRAME_COLUMNS))
    motions = pd.DataFrame(motion_rows, columns=MOTION_COLUMNS)
    return np.concatenate(full_blocks).astype(np.float32), frames, motions


def prepare(cfg: PrepareConfig, dataset_dir: Path,
            retargeted_dir: Path | None = None) -> PreparedSplits:
    """Load and check every motion, convert to our conventions, normalise with the training
    motions' statistics; split per ``cfg.retargeted`` (``split_sources``)."""
    checks = checks_from(cfg)
    train_sources, unseen_sources = split_sources(cfg, dataset_dir, retargeted_dir)
    full, frames, motions = _load(train_sources, checks, cfg.dt)
    latent = full_to_latent(full)
    mean = latent.astype(np.float64).mean(axis=0).astype(np.float32)
    std = (latent.astype(np.float64).std(axis=0, ddof=1) + cfg.std_eps).astype(np.float32)
    train = PreparedDataset(full, np.ascontiguousarray(latent), mean, std, cfg.dt, frames,
                            motions)
    full, frames, motions = _load(unseen_sources, checks, cfg.dt)
    unseen = PreparedDataset(full, np.ascontiguousarray(full_to_latent(full)), mean, std,
                             cfg.dt, frames, motions)
    return PreparedSplits(train, unseen)


def split_params(cfg: PrepareConfig, split: PreparedDataset) -> dict:
    """What one written split came from: the ``prepare`` params but ``retargeted`` (which
    decides only where clips go) and the split's motions. Written beside the split, it
    changes exactly when the split does: a switch between ``unseen`` and ``none`` leaves
    the training split's record, and so its DVC hash, as it was."""
    params = {k: v for k, v in to_dict(cfg).items() if k != "retargeted"}
    return {"prepare": params, "motions": list(split.motion_names)}
