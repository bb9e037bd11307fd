"""The paper's latent figures: phase circles per motion (Fig. 4), latent manifold (Fig. 5)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from bmi.io import atomic_path
from bmi.latent.buffer import LatentBuffer


def _pca2(x: np.ndarray) -> np.ndarray:
    x = x - x.mean(0)
    _, _, vt = np.linalg.svd(x, full_matrices=False)
    return x @ vt[:2].T


def phase_circles(buffer: LatentBuffer, motions: list[str], path: Path, title: str) -> None:
    """One row per motion, one circle per channel: radius = amplitude, bar = phase.

    Drawn for the first window of the motion's first trajectory, as in FLD's plots;
    radii are scaled by the largest amplitude in the figure.
    """
    names = [m for m in motions if m in buffer.motion_names] or buffer.motion_names[:4]
    channels = buffer.params.phase.shape[1]
    rows = []
    for name in names:
        idx = int(np.flatnonzero(buffer.motion_id.numpy() == buffer.motion_names.index(name))[0])
        rows.append((name, buffer.params.phase[idx].numpy(), buffer.params.amplitude[idx].numpy()))
    scale = max(float(r[2].max()) for r in rows) or 1.0
    fig, axes = plt.subplots(len(rows), channels, figsize=(1.1 * channels, 1.2 * len(rows)),
                             squeeze=False)
    for r, (name, phase, amp) in enumerate(rows):
        for c in range(channels):
            ax = axes[r, c]
            radius = amp[c] / scale
            ax.add_patch(plt.Circle((0, 0), radius, fill=False, lw=1.2, color="tab:blue"))
            angle = 2 * math.pi * phase[c]
            ax.plot([0, radius * math.cos(angle)], [0, radius * math.sin(angle)], "k-", lw=2)
            ax.set_xlim(-1.05, 1.05)
            ax.set_ylim(-1.05, 1.05)
            ax.set_aspect("equal")
            ax.axis("off")
            if r == 0:
                ax.set_title(f"ch {c}", fontsize=8)
        axes[r, 0].text(-1.3, 0, name, ha="right", va="center", fontsize=8)
    fig.suptitle(title, fontsize=10)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)


def latent_manifold(buffer: LatentBuffer, windows: np.ndarray, path: Path, title: str) -> None:
    """PCA of the raw windows (left) and of the phase manifold (a sin 2 pi phi,
    a cos 2 pi phi) (right), one colour per motion; each motion's first trajectory is
    drawn as a path with an arrow in the direction of time.
    """
    phase = buffer.params.phase.numpy()
    amp = buffer.params.amplitude.numpy()
    manifold = np.concatenate([amp * np.sin(2 * np.pi * phase),
                               amp * np.cos(2 * np.pi * phase)], axis=1)
    panels = [("original (PCA of windows)", _pca2(windows)),
              ("latent manifold (PCA)", _pca2(manifold))]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    cmap = plt.get_cmap("tab20")
    motion_id, trajectory = buffer.motion_id.numpy(), buffer.trajectory.numpy()
    for ax, (name, xy) in zip(axes, panels, strict=True):
        for m, motion in enumerate(buffer.motion_names):
            sel = np.flatnonzero((motion_id == m) & (trajectory == trajectory[motion_id == m][0]))
            pts = xy[sel]
            ax.plot(pts[:, 0], pts[:, 1], ".-", ms=2, lw=0.6, color=cmap(m % 20), label=motion)
            if len(pts) > 2:
                ax.annotate("", xy=pts[-1], xytext=pts[-2],
                            arrowprops={"arrowstyle": "->", "color": cmap(m % 20)})
        ax.set_title(name, fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
    axes[1].legend(fontsize=6, ncol=2, loc="best")
    fig.suptitle(title, fontsize=11)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
