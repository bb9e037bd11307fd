"""The ``prepare`` stage's work: check, convert, label and normalise the motions."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from bmi.config import PrepareConfig
from bmi.data.convert import full_to_latent, raw_to_full
from bmi.data.fetch import motion_filename
from bmi.data.motion_file import MotionChecks, load_motion
from bmi.data.prepared import PreparedDataset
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


def motion_sources(cfg: PrepareConfig, dataset_dir: Path,
                   retargeted_dir: Path | None = None) -> list[tuple[str, Path]]:
    """``(name, file)`` of every motion: the dataset's, the user's extra sources, then the
    retarget stage's (if ``retargeted_dir``). Names must be unique."""
    sources = [
        *((m, dataset_dir / motion_filename(m)) for m in cfg.motions),
        *((s.name, Path(s.path)) for s in cfg.extra_sources),
        *(retargeted_sources(retargeted_dir) if retargeted_dir is not None else []),
    ]
    names = [n for n, _ in sources]
    for n in names:
        if names.count(n) > 1:
            raise BmiError(f"motion name {n!r} is used twice (prepare.motions, "
                           "prepare.extra_sources and the retargeted motions must not share "
                           "names: see retarget.motion_prefix)")
    return sources


def prepare(cfg: PrepareConfig, dataset_dir: Path,
            retargeted_dir: Path | None = None) -> PreparedDataset:
    """Load and check every motion, convert to our conventions, normalise."""
    checks = checks_from(cfg)
    full_blocks, frame_rows, motion_rows = [], [], []
    offset = 0
    for motion_id, (name, path) in enumerate(motion_sources(cfg, dataset_dir,
                                                            retargeted_dir)):
        raw = load_motion(path, checks)  # raises BmiError naming the file
        trajectories, steps, _ = raw.shape
        full_blocks.append(raw_to_full(raw).reshape(-1, 52).numpy())
        traj = np.repeat(np.arange(trajectories), steps)
        step = np.tile(np.arange(steps), trajectories)
        frame_rows.append(pd.DataFrame({
            "frame": np.arange(offset, offset + trajectories * steps),
            "motion": name, "motion_id": motion_id, "trajectory": traj, "step": step,
            "time_s": step * cfg.dt,
        }))
        motion_rows.append({"motion_id": motion_id, "motion": name, "file": path.name,
                            "sha256": sha256(path), "trajectories": trajectories,
                            "steps": steps})
        offset += trajectories * steps
    full = np.concatenate(full_blocks).astype(np.float32)
    latent = full_to_latent(full)
    mean = latent.astype(np.float64).mean(axis=0)
    std = latent.astype(np.float64).std(axis=0, ddof=1) + cfg.std_eps
    return PreparedDataset(full, np.ascontiguousarray(latent), mean.astype(np.float32),
                           std.astype(np.float32), cfg.dt, pd.concat(frame_rows,
                                                                       ignore_index=True),
                           pd.DataFrame(motion_rows))
