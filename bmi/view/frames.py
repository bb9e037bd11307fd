"""Robot poses (MuJoCo ``qpos``) to replay: from a dataset motion or a latent sample."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import torch

from bmi.data.convert import raw_to_full
from bmi.data.fetch import motion_filename
from bmi.data.motion_file import MotionChecks, load_motion
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.model import LatentParams
from bmi.latent.sequence import decode_sequences
from bmi.motion.replay import replay


def motion_qpos(dataset: Path, motion: str, trajectory: int,
                checks: MotionChecks) -> np.ndarray:
    """Every frame of one trajectory of a dataset motion file. Shape ``(T, 25)``."""
    path = dataset / motion_filename(motion)
    raw = load_motion(path, checks)
    if not 0 <= trajectory < raw.shape[0]:
        raise BmiError(f"{path}: no trajectory {trajectory} (it has {raw.shape[0]})")
    full = raw_to_full(raw[trajectory].double()).numpy()
    return np.concatenate([full[:, :7], full[:, 16:34]], axis=1)


def states_to_qpos(model: mujoco.MjModel, states: torch.Tensor, dt: float) -> np.ndarray:
    """Poses from 27-d latent states ``(T, 27)`` -> ``(T, 25)``: ``bmi.motion.replay``.

    Joints are the states' own; roll and pitch come from the projected gravity; yaw and
    the horizontal position integrate the base velocities; the height is in contact or
    in ballistic flight.
    """
    return replay(model, states, dt).qpos


def latent_states(checkpoint: LatentCheckpoint, buffer: LatentBuffer, row: int,
                  seconds: float, dt: float) -> torch.Tensor:
    """Decoded reference states of buffer row ``row``, from its own phase. ``(T, 27)``."""
    if not 0 <= row < len(buffer.motion_id):
        raise BmiError(f"the latent buffer has no row {row} (it has {len(buffer.motion_id)})")
    start = LatentParams(*(p[row:row + 1] for p in buffer.params))
    return decode_sequences(checkpoint, start, max(1, round(seconds / dt)), dt)[0]


def motion_rows(buffer: LatentBuffer, motion: str) -> torch.Tensor:
    """Buffer rows of one motion."""
    if motion not in buffer.motion_names:
        raise BmiError(f"the latent buffer has no motion {motion!r} "
                       f"(it has {', '.join(buffer.motion_names)})")
    return (buffer.motion_id == buffer.motion_names.index(motion)).nonzero().flatten()


def motion_listing(buffers: dict[str, LatentBuffer]) -> str:
    """One line per group of motions, e.g. ``trained (13): run, jog, ...``; ``buffers``:
    group name (``trained``, ``unseen``) -> its latent buffer."""
    return "\n".join(f"{group} ({len(b.motion_names)}): {', '.join(b.motion_names) or '-'}"
                     for group, b in buffers.items())


def find_motion(buffers: dict[str, LatentBuffer], motion: str
                ) -> tuple[str, LatentBuffer, torch.Tensor]:
    """The group, buffer and rows of ``motion`` among ``buffers`` (``motion_listing``'s);
    an unknown motion is an error listing every group's motions."""
    for group, buffer in buffers.items():
        if motion in buffer.motion_names:
            return group, buffer, motion_rows(buffer, motion)
    listing = "; ".join(motion_listing(buffers).splitlines())
    raise BmiError(f"no motion {motion!r} in the latent buffers ({listing})")
