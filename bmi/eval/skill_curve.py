"""Steps to skill: what a pretraining's policy checkpoints do, against their step counts.

Each checkpoint (``iter_<k>.pt`` of a pretraining kept with ``--keep-every``) is
evaluated as the evaluate stage evaluates a policy (``evaluate_motions``: every trained
motion, the evaluation's episodes, falls end episodes); its row holds the environment
steps it had taken, the survival over the motions, and the kick, the jump and the spin
kick (``SKILLS``) over whole episodes beside their decoded references' (which do not fall:
their whole-episode time is their time). ``first_reaching`` says at which row a figure
first reached a share of its reference's.
"""

from __future__ import annotations

import dataclasses
import math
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

SKILLS: dict[str, tuple[str, str]] = {"kick": ("kick", "kick_time"),
                                      "jump": ("jump", "jump_time"),
                                      "spinkick": ("spinkick", "kick_time")}
"""Skill -> (the motion it is measured on, the time metric: ``kick_time`` its kicking foot
above ``evaluate.kick_height``, ``jump_time`` both feet above ``evaluate.jump_height``)."""

ROW_KEYS = ("iteration", "env_steps", "survival", "mean_time_alive_s",
            *(f"{k}{skill}{v}" for skill in SKILLS
              for k, v in (("", "_episode_pct"), ("decoded_", "_pct"), ("", "_survival"))))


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
    """One checkpoint's row (``ROW_KEYS``) from its evaluation's per-motion figures; a
    skill whose motion was not evaluated is NaN."""
    nan = float("nan")
    row = {"iteration": float(iteration), "env_steps": float(env_steps),
           "survival": overall(per_motion)["survival_rate"],
           "mean_time_alive_s": overall(per_motion)["mean_time_alive_s"]}
    for skill, (motion, metric) in SKILLS.items():
        mine = per_motion.get(motion, {})
        row[f"{skill}_episode_pct"] = mine.get(f"{metric}_episode_pct", nan)
        row[f"decoded_{skill}_pct"] = decoded.get(motion, {}).get(f"{metric}_pct", nan)
        row[f"{skill}_survival"] = mine.get("survival_rate", nan)
    return row


def select_motions(data: PreparedDataset, motions: list[str]) -> PreparedDataset:
    """``data`` with only ``motions`` evaluated (its frames kept, so the buffer's windows
    still index them); a motion ``data`` lacks is an error naming the ones it has."""
    missing = [m for m in motions if m not in data.motion_names]
    if missing:
        raise BmiError(f"no motion {', '.join(missing)} in the prepared dataset (it has "
                       f"{', '.join(data.motion_names)})")
    return dataclasses.replace(data, motions=data.motions[data.motions["motion"].isin(motions)])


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
        measured = ", ".join(
            f"{skill} {rows[-1][f'{skill}_episode_pct']:.1f} % of the episode (decoded "
            f"{rows[-1][f'decoded_{skill}_pct']:.1f} %)" for skill in SKILLS
            if math.isfinite(rows[-1][f"{skill}_episode_pct"]))
        print(f"[steps to skill] iteration {iteration}: survival {rows[-1]['survival']:.2f}"
              + (f", {measured}" if measured else ""), flush=True)
    return rows


def first_reaching(rows: list[dict[str, Any]], key: str, reference: str,
                   share: float) -> dict[str, Any] | None:
    """The first row whose ``key`` is at least ``share`` of its ``reference``; None when
    no row reaches it."""
    for row in rows:
        if row[key] >= share * row[reference]:
            return row
    return None
