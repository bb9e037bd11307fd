"""PPO from rsl-rl-lib 5.5.1, configured from the ``pretrain`` params section.

This is the only module that knows rsl-rl's configuration dict; it changed a lot across
versions (5.x: ``actor``/``critic`` model entries with a distribution config, ``obs_groups``
mapping model inputs to observation groups).
"""

from __future__ import annotations

import copy
from typing import Any

import torch
from rsl_rl.env import VecEnv

from bmi.config import PolicyConfig, PretrainConfig
from bmi.rl.distributed import Distributed
from bmi.rl.monitored_ppo import MonitoredPPO


def train_config(cfg: PretrainConfig) -> dict[str, Any]:
    """rsl-rl's train config for PPO on the tracking env (``policy`` / ``critic`` groups)."""
    pol, ppo = cfg.policy, cfg.ppo
    return {
        "num_steps_per_env": cfg.num_steps_per_env,
        "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "actor": {"class_name": "MLPModel", "hidden_dims": list(pol.actor_hidden_dims),
                  "activation": pol.activation, "obs_normalization": pol.obs_normalization,
                  "distribution_cfg": {"class_name": "GaussianDistribution",
                                       "init_std": pol.init_noise_std,
                                       "learn_std": pol.noise == "learned"}},
        "critic": {"class_name": "MLPModel", "hidden_dims": list(pol.critic_hidden_dims),
                   "activation": pol.activation, "obs_normalization": pol.obs_normalization},
        "algorithm": {"class_name": MonitoredPPO, "learning_rate": ppo.learning_rate,
                      "schedule": ppo.schedule, "desired_kl": ppo.desired_kl,
                      "min_learning_rate": ppo.min_learning_rate,
                      "max_learning_rate": ppo.max_learning_rate,
                      "num_learning_epochs": ppo.num_learning_epochs,
                      "num_mini_batches": ppo.num_mini_batches, "gamma": ppo.gamma,
                      "lam": ppo.lam, "clip_param": ppo.clip_param,
                      "entropy_coef": ppo.entropy_coef,
                      "value_loss_coef": ppo.value_loss_coef,
                      "max_grad_norm": ppo.max_grad_norm,
                      "use_clipped_value_loss": ppo.use_clipped_value_loss},
        "multi_gpu": None,
    }


def make_ppo(env: VecEnv, cfg: PretrainConfig, device: str,
             ddp: Distributed | None = None) -> MonitoredPPO:
    """Actor, critic, storage and optimiser for ``env`` (rsl-rl mutates its dict: a copy).

    With ``ddp`` on G > 1 processes, rsl-rl's ``multi_gpu`` config is filled and rank 0's
    initial weights are copied to every process (``OnPolicyRunner`` does the same)."""
    train = copy.deepcopy(train_config(cfg))
    if ddp is not None:
        train["multi_gpu"] = ddp.multi_gpu_cfg()
    alg = MonitoredPPO.construct_algorithm(env.get_observations().to(device), env, train, device)
    if ddp is not None and ddp.enabled:
        alg.broadcast_parameters()
    return alg


def set_noise_std(alg: MonitoredPPO, cfg: PolicyConfig, iteration: int) -> None:
    """Before ``iteration``: the actor's action std as ``cfg.noise`` schedules it (nothing
    where PPO learns it; ``fixed`` and ``linear`` keep it out of the optimiser's reach,
    rsl-rl's ``learn_std=False``)."""
    std = cfg.noise_std(iteration)
    if std is not None:
        with torch.no_grad():
            alg.actor.distribution.std_param.fill_(std)
