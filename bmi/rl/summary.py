"""summary.json of a policy-learning stage, from its per-iteration metrics (and, for
fine-tuning, its decoder's figures)."""

from __future__ import annotations

import math
import statistics
from typing import Any

import torch

from bmi.data.convert import LATENT_NAMES
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.rl.bilevel import BmiRun
from bmi.rl.bmi_decoder import (
    STATE_GROUPS,
    decoder_parameters,
    decoding_distance,
    parameters_equal,
)

SUMMARY_FRACTION = 0.05
"""first / last = mean over the first / last 5 % of iterations (at least one)."""
MILESTONES = (100, 300, 700, 1000, 2200)
"""Iterations at which ``episode_length_at`` records the mean episode length (of those
the run reached), each the mean over the ``MILESTONE_WINDOW`` iterations up to it."""
MILESTONE_WINDOW = 20


def summarize(history: list[dict[str, float]], variant: str, resumed_from: int,
              min_learning_rate: float) -> dict[str, Any]:
    """summary.json from the per-iteration metrics. ``min_learning_rate``: the adaptive
    schedules' floor; ``learning_rate_floor_share`` is the share of iterations that ended
    at it."""
    k = max(1, math.ceil(SUMMARY_FRACTION * len(history)))

    def mean(key: str, rows: list[dict[str, float]]) -> float | None:
        """None when no iteration in ``rows`` had a finished episode yet."""
        values = [r[key] for r in rows if math.isfinite(r.get(key, math.nan))]
        return sum(values) / len(values) if values else None

    def median(key: str) -> float | None:
        values = [r[key] for r in history if math.isfinite(r.get(key, math.nan))]
        return statistics.median(values) if values else None

    first, last = history[:k], history[-k:]
    return {
        "variant": variant, "iterations": len(history), "resumed_from": resumed_from,
        "mean_reward_first": mean("mean_reward", first),
        "mean_reward_last": mean("mean_reward", last),
        "mean_episode_length_first": mean("mean_episode_length", first),
        "mean_episode_length_last": mean("mean_episode_length", last),
        "mean_step_reward_first": mean("mean_step_reward", first),
        "mean_step_reward_last": mean("mean_step_reward", last),
        "env_steps_per_s": statistics.median(r["env_steps_per_s"] for r in history),
        "learning_rate_last": history[-1]["learning_rate"],
        "learning_rate_median": statistics.median(r["learning_rate"] for r in history),
        "learning_rate_step_median": median("ppo/learning_rate_mean"),
        "learning_rate_floor_share": sum(r["learning_rate"] <= min_learning_rate * (1 + 1e-6)
                                         for r in history) / len(history),
        "kl_update_median": median("ppo/kl_update"),
        "explained_variance_last": mean("ppo/explained_variance", last),
        "episode_length_at": {
            str(m): mean("mean_episode_length", history[max(0, m - MILESTONE_WINDOW):m])
            for m in MILESTONES if m <= len(history)},
        "action_std_last": history[-1]["action_std"],
        "action_std_median": median("action_std"),
    }


def finetune_summary(result: BmiRun, run: str, update_decoder: bool,
                     original: LatentCheckpoint, tuned: LatentCheckpoint,
                     samples: tuple[torch.Tensor, ...], min_learning_rate: float
                     ) -> dict[str, Any]:
    """summary.json of a fine-tuning run: ``summarize`` of its PPO iterations, then how far
    the decoder moved (parameters, decodings of ``samples``: buffer rows' latent parameters)
    and its motion loss on D, first and last, whole, by state group and by dimension."""
    distance = decoding_distance(original, tuned, samples)
    first, last = result.decoder[0], result.decoder[-1]
    return summarize(result.history, run, 0, min_learning_rate) | {
        "run": run, "update_decoder": update_decoder,
        "decoder_changed": not parameters_equal(decoder_parameters(tuned.model),
                                                decoder_parameters(original.model)),
        "encoder_changed": tuned.model.encoder_digest() != original.model.encoder_digest(),
        "latent_distance": distance["latent"], "motion_distance": distance["motion"],
        "decoder_motion_loss_first": first["decoder/motion"],
        "decoder_motion_loss_last": last["decoder/motion"],
        "decoder_latent_loss_first": first["decoder/latent"],
        "decoder_latent_loss_last": last["decoder/latent"],
        "decoder_motion_loss_last_frame_first": first["decoder/check/motion_last_frame"],
        "decoder_motion_loss_last_frame_last": last["decoder/check/motion_last_frame"],
        "decoder_motion_by_group_first": {g: first[f"decoder/by_group/{g}"] for g in STATE_GROUPS},
        "decoder_motion_by_group_last": {g: last[f"decoder/by_group/{g}"] for g in STATE_GROUPS},
        "decoder_motion_by_dimension_first": dict(zip(LATENT_NAMES, result.per_dimension_first,
                                                      strict=True)),
        "decoder_motion_by_dimension_last": dict(zip(LATENT_NAMES, result.per_dimension_last,
                                                     strict=True)),
        "decoder_stopped_at": result.stopped_at,
        "drift": result.drift,
        "drift_at": drift_at(result.drift),
    }


def drift_at(drift: list[dict[str, float]]) -> dict[str, dict[str, float]]:
    """The drift measurements keyed by outer iteration (``"10"``: ``{"motion_distance":
    ..., "kick_time_pct": ...}``), so that ``dvc exp show`` and its tables can read each
    one by name (a list of records is not a metric there)."""
    return {str(int(row["outer_iteration"])): {k.rsplit("/", 1)[-1]: v for k, v in row.items()
                                               if k != "outer_iteration"}
            for row in drift}
