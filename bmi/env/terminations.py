"""Termination terms, each a small function of one step returning ``(N,)`` bool.

Falls end an episode whatever the reference: the torso touching anything
(``base_contact``), the base below a height (``base_too_low``), the base tilted past an
angle (``tilted``). Tracking terminations end it when the robot has stopped following
its reference (mjlab's tracking task, ASAP, MimicKit): the z part of the projected
gravity departs from the reference's by more than a threshold (``gravity_z_error``), the
heading from the reference's (``heading_error``, where enabled), or
the height of the base, a foot or a hand departs from the reference's by more than that
body's threshold (``body_height_error``), fixed from the start or, with the optional
curriculum, tightened to it from a looser start as episodes lengthen
(``HeightCurriculum``). The reference's body heights come from
``bmi.env.reference_bodies``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import torch

from bmi.config import BodyHeightConfig, TrackingTerminationConfig
from bmi.errors import BmiError
from bmi.motion.rotations import wrap_angle


class TerminationData(NamedTuple):
    """What the termination terms see after one policy step. Shapes ``(N, ...)``.

    ``body_heights`` and ``target_body_heights``: heights (m) of
    ``bmi.robot.kinematics.TRACKED_BODIES`` (base, feet, hands), the robot's and the
    reference's; gravity vectors are projected gravity in the base frame; headings the
    base's yaw since the episode's start (``bmi.env.rewards.StepData``).
    """

    base_contact: torch.Tensor  # (N,) bool
    gravity: torch.Tensor  # (N, 3)
    target_gravity: torch.Tensor  # (N, 3)
    body_heights: torch.Tensor  # (N, B)
    target_body_heights: torch.Tensor  # (N, B)
    heading: torch.Tensor  # (N,) rad
    target_heading: torch.Tensor  # (N,) rad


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


def heading_error(d: TerminationData, threshold: float) -> torch.Tensor:
    """``|wrap(psi - psi_ref)| > threshold`` rad: the robot stopped turning with its
    reference (or turned without it)."""
    return wrap_angle(d.heading - d.target_heading).abs() > threshold


def body_height_error(d: TerminationData, threshold: float | torch.Tensor) -> torch.Tensor:
    """Some tracked body's ``|z - z_ref| > threshold`` m (mjlab's body position, z only);
    ``threshold`` one for every body or ``(B,)``, one per column of ``body_heights``."""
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


BODY_COLUMNS: dict[str, tuple[int, ...]] = {"base": (0,), "feet": (1, 2), "hands": (3, 4)}
"""Columns of ``TRACKED_BODIES`` (base, left/right foot, left/right hand) per threshold."""


def body_thresholds(cfg: BodyHeightConfig) -> torch.Tensor:
    """``(B,)`` thresholds (m, float64) in ``TRACKED_BODIES`` order from the per-body
    params."""
    out = torch.empty(sum(len(c) for c in BODY_COLUMNS.values()), dtype=torch.float64)
    for name, cols in BODY_COLUMNS.items():
        out[list(cols)] = getattr(cfg, name)
    return out


class HeightCurriculum:
    """The ``body_height_error`` thresholds ``(B,)``: fixed, or tightened as episodes
    lengthen.

    Without the curriculum (``curriculum.enabled: false``) each body's threshold is its
    ``height_error`` from the start. With it, an exponential moving average of finished
    episodes' lengths (weight ``length_ema`` per episode, as a fraction of the longest
    episode) sets them: every body at ``start`` while it is below ``length_from``, each at
    its own ``height_error`` from ``length_to`` on, linear in between. The thresholds
    never loosen again: each is the smallest reached so far. They are kept in float64 and
    compared in float32 (``compared``), as a single Python float threshold was.
    """

    def __init__(self, cfg: TrackingTerminationConfig) -> None:
        self.cfg = cfg.curriculum
        self.final = body_thresholds(cfg.height_error)
        self.mean_length = 0.0
        self.threshold = self.target(0.0)
        self.frozen = False

    def target(self, length_fraction: float) -> torch.Tensor:
        """The schedule: thresholds ``(B,)`` for a mean episode length (fraction of the
        maximum); the fixed ones without the curriculum."""
        c = self.cfg
        if not c.enabled:
            return self.final.clone()
        span = max(c.length_to - c.length_from, 1e-9)
        x = min(max((length_fraction - c.length_from) / span, 0.0), 1.0)
        return c.start + x * (self.final - c.start)

    def update(self, lengths: torch.Tensor) -> None:
        """Finished episodes' lengths as fractions of the maximum, shape ``(k,)``."""
        if self.frozen:
            return
        for value in lengths.tolist():
            self.mean_length += self.cfg.length_ema * (value - self.mean_length)
        self.threshold = torch.minimum(self.threshold, self.target(self.mean_length))

    def compared(self, device: torch.device | str) -> torch.Tensor:
        """``(B,)`` float32 thresholds on ``device``, for ``body_height_error``."""
        return self.threshold.to(device, torch.float32)

    def freeze(self) -> None:
        """Hold the mean length and the thresholds fixed (evaluation)."""
        self.frozen = True

    def by_group(self) -> dict[str, float]:
        """The current thresholds (m) of the base, the feet and the hands."""
        return {name: float(self.threshold[cols[0]]) for name, cols in BODY_COLUMNS.items()}

    def log(self) -> dict[str, float]:
        """The thresholds per body group and the mean length, for the episode log."""
        out = {f"Curriculum/height_error_{name}": v for name, v in self.by_group().items()}
        return out | {"Curriculum/mean_length": self.mean_length}

    def state_dict(self) -> dict[str, float | list[float]]:
        return {"mean_length": self.mean_length, "threshold": self.threshold.tolist()}

    def load_state_dict(self, state: dict[str, float | list[float]]) -> None:
        """A saved state; a single threshold (checkpoints before per-body thresholds) is
        every body's."""
        self.mean_length = float(state["mean_length"])  # type: ignore[arg-type]
        saved = torch.as_tensor(state["threshold"], dtype=torch.float64)
        if saved.dim() == 0:
            saved = saved.expand_as(self.final)
        if saved.shape != self.final.shape:
            raise BmiError(f"the saved height thresholds have shape {tuple(saved.shape)}, "
                           f"this environment tracks {len(self.final)} bodies")
        self.threshold = saved.clone()
