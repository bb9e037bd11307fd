"""summary.json of a policy-learning stage, from its per-iteration metrics."""

from __future__ import annotations

import math
import statistics
from typing import Any

SUMMARY_FRACTION = 0.05
"""first / last = mean over the first / last 5 % of iterations (at least one)."""


def summarize(history: list[dict[str, float]], variant: str, resumed_from: int) -> dict[str, Any]:
    """summary.json from the per-iteration metrics."""
    k = max(1, math.ceil(SUMMARY_FRACTION * len(history)))

    def mean(key: str, rows: list[dict[str, float]]) -> float | None:
        """None when no iteration in ``rows`` had a finished episode yet."""
        values = [r[key] for r in rows if math.isfinite(r.get(key, math.nan))]
        return sum(values) / len(values) if values else None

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
        "action_std_last": history[-1]["action_std"],
    }
