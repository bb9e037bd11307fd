"""Tracking tolerances: the paper's fixed ones, or adaptive ones (KungfuBot/PBHC).

A tracking term is ``exp(-e / tolerance)`` with ``e`` its squared error (the paper writes
``exp(-sigma e)``: ``sigma = 1 / tolerance``; legged_gym's and mjlab's sigma or std divide,
as the tolerance does). With ``env.adaptive_tolerance.enabled`` each term's tolerance
follows the batch:

    ema <- (1 - alpha) ema + alpha mean(e)     (once per step, over the valid robots)
    tolerance <- min(tolerance, ema)           (it only ever tightens)

starting from the params' tolerance (``ema`` too). A policy that stands still then stops
earning most of the tracking reward once the batch as a whole tracks better. The
tolerances are saved with the policy and held fixed in evaluation (``freeze``).
"""

from __future__ import annotations

import torch

from bmi.config import AdaptiveToleranceConfig
from bmi.env.rewards import RewardTerm


class TrackingTolerances:
    """The current tolerance of every tracking term (``tolerance[name]``, squared-error units)."""

    def __init__(self, terms: list[RewardTerm], cfg: AdaptiveToleranceConfig) -> None:
        self.adaptive = cfg.enabled
        self.alpha = cfg.ema
        self.tolerance = {t.name: float(t.params["tolerance"]) for t in terms if t.tracking}
        self.ema = dict(self.tolerance)

    def update(self, errors: dict[str, torch.Tensor], valid: torch.Tensor) -> None:
        """One step's squared errors ``(N,)`` per term; ``valid`` ``(N,)`` bool."""
        if not self.adaptive or not bool(valid.any()):
            return
        for name, err in errors.items():
            mean = float(err[valid].mean())
            self.ema[name] += self.alpha * (mean - self.ema[name])
            self.tolerance[name] = min(self.tolerance[name], self.ema[name])

    def freeze(self) -> None:
        """Hold the current tolerances fixed (evaluation)."""
        self.adaptive = False

    def log(self) -> dict[str, float]:
        return {f"Tolerance/{name}": tol for name, tol in self.tolerance.items()}

    def state_dict(self) -> dict[str, dict[str, float]]:
        return {"tolerance": dict(self.tolerance), "ema": dict(self.ema)}

    def load_state_dict(self, state: dict[str, dict[str, float]]) -> None:
        for key in ("tolerance", "ema"):
            if set(state[key]) != set(self.tolerance):
                raise ValueError(f"tracking terms {sorted(state[key])} do not match this "
                                 f"environment's {sorted(self.tolerance)}")
        self.tolerance = {k: float(v) for k, v in state["tolerance"].items()}
        self.ema = {k: float(v) for k, v in state["ema"].items()}
