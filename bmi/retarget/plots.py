"""Validation figure of one clip: our joint trajectories beside FLD's, phase-aligned."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from bmi.io import atomic_path
from bmi.robot import JOINT_NAMES


def best_lag(ours: np.ndarray, theirs: np.ndarray, max_lag: int) -> int:
    """The shift of ``ours (T, k)`` that best matches ``theirs (T, k)`` (least mean squared
    difference over the overlap), in ``[0, max_lag]``."""
    n = min(len(ours), len(theirs)) - max_lag
    errs = [float(np.mean((ours[lag:lag + n] - theirs[:n]) ** 2)) for lag in range(max_lag + 1)]
    return int(np.argmin(errs))


def joint_figure(ours: np.ndarray, theirs: np.ndarray | None, dt: float, period_frames: int,
                 path: Path, title: str) -> int:
    """18 panels of joint angle over time, ours (``(T, 18)``, model order) and, if given,
    FLD's first trajectory, ours shifted by the best lag within one cycle. Returns the lag."""
    lag = best_lag(ours, theirs, min(period_frames, len(ours) // 2)) if theirs is not None else 0
    n = len(ours) - lag if theirs is None else min(len(ours) - lag, len(theirs))
    t = np.arange(n) * dt
    fig, axes = plt.subplots(6, 3, figsize=(12, 13), sharex=True)
    for k, ax in enumerate(axes.T.ravel()):
        ax.plot(t, ours[lag:lag + n, k], label="retargeted (ours)", lw=1.2)
        if theirs is not None:
            ax.plot(t, theirs[:n, k], label="FLD", lw=1.2, alpha=0.8)
        ax.set_title(JOINT_NAMES[k], fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("s", fontsize=8)
    fig.suptitle(f"{title} (rad; ours shifted by {lag} frames)" if theirs is not None
                 else f"{title} (rad)")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=80)
    plt.close(fig)
    return lag
