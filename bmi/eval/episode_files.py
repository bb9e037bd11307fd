"""An evaluation's episodes as files: one MCAP rollout and, optionally, one GIF per motion."""

from __future__ import annotations

from pathlib import Path

import mujoco

from bmi.config import EvaluateConfig
from bmi.eval.mcap_log import write_episode
from bmi.eval.rollout import Episode


def write_mcaps(folder: Path, model: mujoco.MjModel, motions: list[str],
                episodes: list[Episode], policy: str, policy_sha256: str) -> None:
    """Each motion's first episode as ``<motion>.mcap`` in ``folder`` (made if missing)."""
    folder.mkdir(parents=True, exist_ok=True)
    for motion in motions:
        first = next(e for e in episodes if e.motion == motion)
        write_episode(folder / f"{motion}.mcap", model, first.arrays, {
            "policy": policy, "motion": motion, "buffer_row": str(first.row),
            "steps": str(len(first.arrays.qpos)), "fell": str(first.fell),
            "policy_sha256": policy_sha256})


def write_videos(folder: Path, cfg: EvaluateConfig, motions: list[str],
                 episodes: list[Episode]) -> None:
    """With ``evaluate.video``, each motion's first episode as ``<motion>.gif``; otherwise,
    or where no headless GL is found, ``SKIPPED.txt`` says why."""
    if not cfg.video:
        (folder / "SKIPPED.txt").write_text("videos are off (params key evaluate.video)\n")
        return
    from bmi.view.show import headless

    for motion in motions:
        first = next(e for e in episodes if e.motion == motion)
        written, message = headless(first.arrays.qpos, 1.0 / first.arrays.dt,
                                    folder / f"{motion}.gif", every=2)
        print(message)
        if not written:
            (folder / "SKIPPED.txt").write_text(message + "\n")
            return
