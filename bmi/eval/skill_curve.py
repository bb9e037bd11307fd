"""Steps to skill: what a pretraining's policy checkpoints do, against their step counts.

Each checkpoint (``iter_<k>.pt`` of a pretraining kept with ``--keep-every``) is
evaluated as the evaluate stage evaluates a policy (``evaluate_motions``: every trained
motion, the evaluation's episodes, falls end episodes); its row holds the environment
steps it had taken, the survival over the motions, and the kick and jump over whole
episodes beside their decoded references' (which do not fall: their whole-episode time is
their time). ``first_reaching`` says at which row a figure first reached a share of its
reference's.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig
from bmi.data.prepared_dataset import PreparedDataset
from bmi.errors import BmiError
from bmi.eval.evaluation import evaluate_motions, overall
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.rl import checkpoint as ckpt_io

ROW_KEYS = ("iteration", "env_steps", "survival", "kick_episode_pct", "decoded_kick_pct",
            "jump_episode_pct", "decoded_jump_pct", "kick_survival", "jump_survival",
            "mean_time_alive_s")


def checkpoints(folder: Path) -> list[tuple[int, Path]]:
    """``(iteration, path)`` of every ``iter_<k>.pt`` in ``folder``, by iteration."""
    found = []
    for path in Path(folder).glob("iter_*.pt"):
        match = re.fullmatch(r"iter_(\d+)\.pt", path.name)
        if match:
            found.append((int(match.group(1)), path))
    if not found:
        raise BmiError(f"{folder}: no iter_<k>.pt checkpoints (pretrain with --keep-every)")
    return sorted(found)


def skill_row(iteration: int, env_steps: int, per_motion: dict[str, dict[str, float]],
              decoded: dict[str, dict[str, float]]) -> dict[str, float]:
    """One checkpoint's row (``ROW_KEYS``) from its evaluation's per-motion figures."""
    kick, jump = per_motion.get("kick", {}), per_motion.get("jump", {})
    return {"iteration": float(iteration), "env_steps": float(env_steps),
            "survival": overall(per_motion)["survival_rate"],
            "kick_episode_pct": kick.get("kick_time_episode_pct", float("nan")),
            "decoded_kick_pct": decoded.get("kick", {}).get("kick_time_pct", float("nan")),
            "jump_episode_pct": jump.get("jump_time_episode_pct", float("nan")),
            "decoded_jump_pct": decoded.get("jump", {}).get("jump_time_pct", float("nan")),
            "kick_survival": kick.get("survival_rate", float("nan")),
            "jump_survival": jump.get("survival_rate", float("nan")),
            "mean_time_alive_s": overall(per_motion)["mean_time_alive_s"]}


def evaluate_checkpoints(folder: Path, env_cfg: EnvConfig, cfg: EvaluateConfig,
                         pre: PretrainConfig, latent: LatentCheckpoint, buffer: LatentBuffer,
                         data: PreparedDataset) -> list[dict[str, float]]:
    """``skill_row`` of every checkpoint in ``folder`` (see the module docstring)."""
    rows = []
    steps_per_iteration = env_cfg.num_envs * pre.num_steps_per_env
    for iteration, path in checkpoints(folder):
        result = evaluate_motions(env_cfg, cfg, pre, latent, buffer, data,
                                  ckpt_io.load_policy(path), path)
        rows.append(skill_row(iteration, iteration * steps_per_iteration, result.per_motion,
                              result.decoded))
        print(f"[steps to skill] iteration {iteration}: survival {rows[-1]['survival']:.2f}, "
              f"kick {rows[-1]['kick_episode_pct']:.1f} % of the episode (decoded "
              f"{rows[-1]['decoded_kick_pct']:.1f} %)", flush=True)
    return rows


def first_reaching(rows: list[dict[str, Any]], key: str, reference: str,
                   share: float) -> dict[str, Any] | None:
    """The first row whose ``key`` is at least ``share`` of its ``reference``; None when
    no row reaches it."""
    for row in rows:
        if row[key] >= share * row[reference]:
            return row
    return None
