"""How dynamic the decoded references are, measured like the robot and the dataset.

``decoded_metrics`` decodes, for every motion, exactly the references that evaluation
episodes track (``pick_rows``: that motion's windows evenly spaced, each from its own
encoded phase, for the episode's length; ``bmi.latent.sequence``), replays them
kinematically (``bmi.motion.replay``) and measures them with the policies' metrics and
thresholds; ``bmi.eval.dataset_metrics`` gives the dataset's own figures, from its recorded
base positions.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
import torch

from bmi.latent.buffer import LatentBuffer, pick_rows
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.model import LatentParams
from bmi.latent.sequence import decode_sequences
from bmi.motion.metrics import leg_amplitude, motion_metrics, tracking_errors
from bmi.motion.replay import replay

FIDELITY_KEYS = ("kick_time_pct", "kick_height", "kick_foot_peak", "jump_time_pct",
                 "leg_amplitude")
"""The per-motion figures of a decoded reference, the dataset and a policy alike."""


def _mean(values: list[float]) -> float:
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def sequence_fidelity(model: mujoco.MjModel, states: np.ndarray, foot: int, dt: float,
                      kick_height: float, jump_height: float,
                      heights: np.ndarray | None = None) -> dict[str, float]:
    """``FIDELITY_KEYS`` of latent-state sequences ``(E, T, 27)``, averaged over E.
    ``heights``: their replayed sole heights ``(E, T, 2)`` where already known."""
    if heights is None:
        heights = replay(model, states, dt).sole_heights
    rows = [motion_metrics(h, foot, kick_height, jump_height)
            | {"leg_amplitude": leg_amplitude(s)} for h, s in zip(heights, states,
                                                                   strict=True)]
    return {k: _mean([r[k] for r in rows]) for k in FIDELITY_KEYS}


def decoded_metrics(model: mujoco.MjModel, checkpoint: LatentCheckpoint, buffer: LatentBuffer,
                    feet: dict[str, int], episodes_per_motion: int, steps: int, dt: float,
                    kick_height: float, jump_height: float,
                    data_targets: Callable[[int], np.ndarray] | None = None,
                    sole_heights: dict[str, np.ndarray] | None = None
                    ) -> dict[str, dict[str, float]]:
    """Per motion of the buffer: ``FIDELITY_KEYS`` of its evaluation references.

    With ``sole_heights`` (a dict), its entry per motion is set to those references'
    replayed sole heights ``(E, T, 2)`` (left, right), in ``pick_rows`` order: the k-th is
    the reference of that motion's k-th evaluation episode.

    With ``data_targets`` (buffer row -> the motion's own frames ``(<= steps, 27)`` from
    that reference's start, ``bmi.eval.rollout.dataset_targets``), also ``data_state_mse``:
    the 27-d state MSE of each decoded reference against those frames, averaged over the
    references (how much of the motion the latent space carries).
    """
    out = {}
    for motion in buffer.motion_names:
        if motion not in feet:
            continue
        picked = pick_rows(buffer, motion, episodes_per_motion)
        rows = torch.tensor(picked)
        start = LatentParams(*(p[rows] for p in buffer.params))
        states = decode_sequences(checkpoint, start, steps, dt).cpu().numpy()
        heights = replay(model, states, dt).sole_heights
        out[motion] = sequence_fidelity(model, states, feet[motion], dt, kick_height,
                                        jump_height, heights)
        if sole_heights is not None:
            sole_heights[motion] = heights
        if data_targets is not None:
            errors = []
            for row, decoded in zip(picked, states, strict=True):
                target = data_targets(row)
                errors.append(tracking_errors(decoded[:len(target)], target)["state_mse"]
                              if len(target) else float("nan"))
            out[motion]["data_state_mse"] = _mean(errors)
    return out


def ratios(decoded: dict[str, dict[str, float]], reference: dict[str, dict[str, float]]
           ) -> dict[str, float | None]:
    """Table 1's figures of the decoded references as fractions of the dataset's (None
    where undefined: a motion missing, or a dataset figure of 0 or NaN)."""
    def ratio(motion: str, key: str) -> float | None:
        if motion not in decoded or motion not in reference:
            return None
        value = decoded[motion][key] / reference[motion][key] if reference[motion][key] else None
        return value if value is not None and np.isfinite(value) else None

    return {"decoded_kick_time_ratio": ratio("kick", "kick_time_pct"),
            "decoded_kick_height_ratio": ratio("kick", "kick_height"),
            "decoded_jump_time_ratio": ratio("jump", "jump_time_pct")}
