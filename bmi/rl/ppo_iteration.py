"""One PPO iteration, readable top to bottom (rsl-rl's ``OnPolicyRunner.learn`` body).

Pretraining calls it ``iterations`` times; BMI's fine-tuning calls it between decoder
updates, with ``on_step`` collecting (latent sample, robot state) pairs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import torch
from tensordict import TensorDict

from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.rl.episodes import EpisodeTracker
from bmi.rl.monitored_ppo import MonitoredPPO

StepHook = Callable[[TrackingEnv], None]


def ppo_iteration(env: TrackingEnv, alg: MonitoredPPO, obs: TensorDict, num_steps: int,
                  tracker: EpisodeTracker, iteration: int,
                  on_step: StepHook | None = None) -> tuple[TensorDict, dict[str, float]]:
    """Collect ``num_steps`` steps of every env, then one PPO update.

    Returns the last observations and the iteration's metrics (``ppo/...``: the update's
    ``MonitoredPPO.diagnostics``; ``learning_rate``: the rate after it). Raises ``BmiError`` naming
    the iteration when the update produced non-finite losses or parameters.
    """
    device = alg.device
    start = time.perf_counter()
    # ------------------------------------------------------------ rollout
    with torch.inference_mode():
        for _ in range(num_steps):
            actions = alg.act(obs)
            obs, rewards, dones, extras = env.step(actions.to(env.device))
            obs, rewards, dones = obs.to(device), rewards.to(device), dones.to(device)
            alg.process_env_step(obs, rewards, dones, extras)
            tracker.step(rewards, dones, extras["log"])
            if on_step is not None:
                on_step(env)
        collected = time.perf_counter()
        alg.compute_returns(obs)
    # ------------------------------------------------------------ update
    losses = alg.update()
    done = time.perf_counter()
    check_finite(alg, losses, iteration)
    # ------------------------------------------------------------ metrics
    logs, step_reward = tracker.pop_logs()
    metrics = {
        "iteration": float(iteration),
        "mean_reward": tracker.mean_return(),
        "mean_episode_length": tracker.mean_length(),
        "mean_step_reward": step_reward,
        "learning_rate": float(alg.learning_rate),
        "action_std": float(alg.get_policy().output_std.detach().mean()),
        "env_steps_per_s": env.num_envs * num_steps / (done - start),
        "collect_s": collected - start,
        "update_s": done - collected,
        **{f"loss/{k}": float(v) for k, v in losses.items()},
        **{f"ppo/{k}": v for k, v in alg.diagnostics.items()},
        **logs,
    }
    return obs, metrics


def check_finite(alg: MonitoredPPO, losses: dict[str, float], iteration: int) -> None:
    """Stop with the iteration's number when training produced NaN or infinity."""
    bad = [k for k, v in losses.items() if not math.isfinite(v)]
    bad += [f"parameter {name}" for module, prefix in ((alg.actor, "actor"),
                                                       (alg.critic, "critic"))
            for name, p in ((f"{prefix}.{n}", p) for n, p in module.named_parameters())
            if not torch.isfinite(p).all()]
    if bad:
        raise BmiError(f"training diverged at iteration {iteration}: non-finite "
                       f"{', '.join(bad[:4])}{' ...' if len(bad) > 4 else ''}; lower "
                       "the learning rate or check the rewards")
