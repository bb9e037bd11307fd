"""An evaluation as files: one MCAP rollout per motion, the beside strips of
``evaluate.beside_motions`` and, optionally, one GIF per motion, the per-motion tables and
``metrics.json``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco
import pandas as pd

from bmi.config import EvaluateConfig
from bmi.eval.evaluation import MotionsEvaluation, finite_json
from bmi.eval.mcap_log import write_episode
from bmi.eval.rollout import Episode
from bmi.io import atomic_dir, sha256, write_json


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


def write_beside(folder: Path, cfg: EvaluateConfig, model: mujoco.MjModel,
                 motions: list[str], episodes: list[Episode]) -> bool:
    """The first ``evaluate.beside_seconds`` of the first episode of each of
    ``evaluate.beside_motions`` (those evaluated here) beside the reference it tracked:
    ``<motion>_beside.gif`` and its PNG strip (``bmi.eval.beside``'s stick figure). Where no
    headless GL is found, ``SKIPPED.txt`` says why and False is returned."""
    from bmi.eval.beside import body_skeleton
    from bmi.motion.replay import replay
    from bmi.view.show import headless

    for motion in (m for m in cfg.beside_motions if m in motions):
        first = next(e for e in episodes if e.motion == motion)
        steps = max(1, round(cfg.beside_seconds / first.arrays.dt))
        qpos = first.arrays.qpos[:steps]
        reference = replay(model, first.arrays.target[:steps], first.arrays.dt).qpos
        written, message = headless(qpos, 1.0 / first.arrays.dt,
                                    folder / f"{motion}_beside.gif", every=2,
                                    skeleton=body_skeleton(model, reference, qpos))
        print(message)
        if not written:
            (folder / "SKIPPED.txt").write_text(message + "\n")
            return False
    return True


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


def per_motion_table(per_motion: dict[str, dict[str, float]]) -> pd.DataFrame:
    """One row per motion (index ``motion``), one column per figure."""
    table = pd.DataFrame.from_dict(per_motion, orient="index")
    table.index.name = "motion"
    return table


def write_evaluation(out: Path, model: mujoco.MjModel, cfg: EvaluateConfig,
                     policy: str, policy_path: Path, trained: MotionsEvaluation,
                     unseen: MotionsEvaluation | None, result: dict[str, Any]) -> None:
    """An evaluation's outputs in ``out``, each folder written whole under a temporary
    name first: ``mcap/`` (``mcap/unseen/``), ``video/``, ``csv/`` (``per_motion.csv``,
    ``foot_heights.csv``, ``reference_foot_heights.csv``: each motion's first decoded
    reference, ``unseen.csv``), then ``metrics.json`` (``result``)."""
    with atomic_dir(out / "mcap") as folder:
        digest = sha256(policy_path)
        write_mcaps(folder, model, trained.motions, trained.nominal, policy, digest)
        if unseen is not None:
            write_mcaps(folder / "unseen", model, unseen.motions, unseen.nominal, policy,
                        digest)
    with atomic_dir(out / "video") as folder:
        if write_beside(folder, cfg, model, trained.motions, trained.nominal):
            write_videos(folder, cfg, trained.motions, trained.nominal)
    with atomic_dir(out / "csv") as folder:
        per_motion_table(trained.per_motion).to_csv(folder / "per_motion.csv",
                                                    float_format="%.6g")
        trained.foot_heights.to_csv(folder / "foot_heights.csv", index=False,
                                    float_format="%.5g")
        trained.reference_heights.to_csv(folder / "reference_foot_heights.csv", index=False,
                                         float_format="%.5g")
        per_motion_table(unseen.per_motion if unseen else {}).to_csv(
            folder / "unseen.csv", float_format="%.6g")
    write_json(out / "metrics.json", finite_json(result))
