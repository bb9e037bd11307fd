"""Termination terms, each a small function of one step returning ``(N,)`` bool.

Falls end an episode whatever the reference: the torso touching anything
(``base_contact``), the base below a height (``base_too_low``), the base tilted past an
angle (``tilted``). Tracking terminations end it when the robot has stopped following
its reference (mjlab's tracking task, ASAP, MimicKit): the z part of the projected
gravity departs from the reference's by more than a threshold (``gravity_z_error``), or
the height of the base, a foot or a hand departs from the reference's by more than a
distance (``body_height_error``) that a curriculum tightens as episodes lengthen
(``HeightCurriculum``). The reference's body heights come from
``bmi.env.reference_bodies``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from bmi.config import TrackingTerminationConfig


@dataclass(frozen=True)
class TerminationData:
    """What the termination terms see after one policy step. Shapes ``(N, ...)``.

    ``body_heights`` and ``target_body_heights``: heights (m) of
    ``bmi.robot.kinematics.TRACKED_BODIES`` (base, feet, hands), the robot's and the
    reference's; gravity vectors are projected gravity in the base frame.
    """

    base_contact: torch.Tensor  # (N,) bool
    gravity: torch.Tensor  # (N, 3)
    target_gravity: torch.Tensor  # (N, 3)
    body_heights: torch.Tensor  # (N, B)
    target_body_heights: torch.Tensor  # (N, B)


# ---------------------------------------------------------------- falls
def base_contact(d: TerminationData) -> torch.Tensor:
    """The torso touches anything."""
    return d.base_contact


def base_too_low(d: TerminationData, min_height: float) -> torch.Tensor:
    """The base is below ``min_height`` m (column 0 of ``body_heights`` is the base)."""
    return d.body_heights[:, 0] < min_height


def tilted(d: TerminationData, max_tilt: float) -> torch.Tensor:
    """The base's z axis is more than ``max_tilt`` rad from the vertical."""
    return d.gravity[:, 2] > -math.cos(max_tilt)


# ---------------------------------------------------------------- tracking
def gravity_z_error(d: TerminationData, threshold: float) -> torch.Tensor:
    """``|g_z - g_z_ref| > threshold`` (mjlab's bad orientation)."""
    return (d.gravity[:, 2] - d.target_gravity[:, 2]).abs() > threshold


def body_height_error(d: TerminationData, threshold: float) -> torch.Tensor:
    """Some tracked body's ``|z - z_ref| > threshold`` m (mjlab's body position, z only)."""
    return ((d.body_heights - d.target_body_heights).abs() > threshold).any(dim=1)


# ---------------------------------------------------------------- bookkeeping
def termination_counts(fell: torch.Tensor, terminated: torch.Tensor, time_outs: torch.Tensor,
                       diverged: torch.Tensor) -> dict[str, int]:
    """How many episodes ended by each cause, each counted once: a diverged simulation
    first (its state is meaningless), then a fall, then a tracking failure (terminated,
    neither diverged nor fallen); time-outs are the episodes that ended by none of them.
    All inputs ``(N,)`` bool."""
    return {"diverged": int(diverged.sum()),
            "fall": int((fell & ~diverged).sum()),
            "tracking": int((terminated & ~fell & ~diverged).sum()),
            "time_out": int(time_outs.sum())}


class HeightCurriculum:
    """The ``body_height_error`` threshold, tightened as episodes lengthen.

    An exponential moving average of finished episodes' lengths (weight ``length_ema``
    per episode, as a fraction of the longest episode) sets the threshold: ``start``
    while it is below ``curriculum_from``, ``end`` from ``curriculum_to`` on, linear in
    between. The threshold never loosens again: it is the smallest reached so far.
    """

    def __init__(self, cfg: TrackingTerminationConfig) -> None:
        self.cfg = cfg
        self.mean_length = 0.0
        self.threshold = cfg.height_error_start
        self.frozen = False

    def target(self, length_fraction: float) -> float:
        """The schedule: threshold for a mean episode length (fraction of the maximum)."""
        c = self.cfg
        span = max(c.curriculum_to - c.curriculum_from, 1e-9)
        x = min(max((length_fraction - c.curriculum_from) / span, 0.0), 1.0)
        return c.height_error_start + x * (c.height_error_end - c.height_error_start)

    def update(self, lengths: torch.Tensor) -> None:
        """Finished episodes' lengths as fractions of the maximum, shape ``(k,)``."""
        if self.frozen:
            return
        for value in lengths.tolist():
            self.mean_length += self.cfg.length_ema * (value - self.mean_length)
        self.threshold = min(self.threshold, self.target(self.mean_length))

    def freeze(self) -> None:
        """Hold the mean length and the threshold fixed (evaluation)."""
        self.frozen = True

    def state_dict(self) -> dict[str, float]:
        return {"mean_length": self.mean_length, "threshold": self.threshold}

    def load_state_dict(self, state: dict[str, float]) -> None:
        self.mean_length = float(state["mean_length"])
        self.threshold = float(state["threshold"])
