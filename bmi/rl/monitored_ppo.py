"""rsl-rl-lib 5.5.1's PPO with its learning-rate schedule made explicit and measured.

``MonitoredPPO.update`` is rsl-rl's ``PPO.update`` for feed-forward actors and critics
(the only kind this project builds), step for step: the same minibatches, losses,
gradient clipping, multi-process gradient reduction and observation-normaliser update
after the epochs. What it adds:

- the schedule's bounds as parameters (rsl-rl hard-codes ``[1e-5, 1e-2]``);
- a third schedule, ``kl_per_update``: the rate changes once per update, from the KL
  between the rollout's policy and the updated one over the whole rollout (above
  2 x ``desired_kl``: / 1.5; below ``desired_kl`` / 2: x 1.5), instead of rsl-rl's
  ``adaptive`` rule, which applies that test before every minibatch step to the KL
  accumulated since the rollout, so that its first minibatches (KL near 0) always raise
  the rate and its last ones cut it;
- ``diagnostics`` of the last update (``DIAGNOSTICS``), and its minibatches' KLs and
  rates (``minibatch_kl``, ``minibatch_rate``).
"""

from __future__ import annotations

import math

import torch
from rsl_rl.algorithms import PPO
from torch import nn

from bmi.errors import BmiError

DIAGNOSTICS = {
    "kl_mean": "mean over the minibatches of the KL (rollout policy || current policy) "
               "before each step",
    "kl_max": "the largest of those",
    "kl_update": "KL (rollout policy || updated policy) over the whole rollout",
    "clip_fraction": "share of samples whose probability ratio left [1 - clip, 1 + clip]",
    "explained_variance": "1 - Var(returns - values) / Var(returns) of the rollout's values",
    "value_loss": "the value loss, mean over the minibatches",
    "learning_rate_mean": "the rate of the update's steps, their mean",
    "learning_rate_end": "the rate after the update (the next update starts at it)",
}
"""Key -> what it measures, per update."""


def explained_variance(values: torch.Tensor, returns: torch.Tensor) -> float:
    """``1 - Var(returns - values) / Var(returns)``; NaN when the returns do not vary."""
    var = float(returns.var())
    return 1.0 - float((returns - values).var()) / var if var > 0 else math.nan


def mean_kl(actor: nn.Module, old: tuple[torch.Tensor, ...],
            new: tuple[torch.Tensor, ...]) -> torch.Tensor:
    """Mean over the samples of ``KL(old || new)`` of the actor's distribution (scalar)."""
    return actor.get_kl_divergence(old, new).mean()


class MonitoredPPO(PPO):
    """PPO whose schedule is ``adaptive`` (rsl-rl's), ``kl_per_update`` or ``fixed``.

    Args (beyond rsl-rl's ``PPO``):
        min_learning_rate, max_learning_rate: the adaptive schedules' bounds.
    """

    SCHEDULES = ("adaptive", "kl_per_update", "fixed")

    def __init__(self, *args: object, min_learning_rate: float = 1e-5,
                 max_learning_rate: float = 1e-2, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        if self.schedule not in self.SCHEDULES:
            raise BmiError(f"unknown PPO schedule {self.schedule!r}; the schedules: "
                           f"{', '.join(self.SCHEDULES)}")
        if not 0 < min_learning_rate <= max_learning_rate:
            raise BmiError("the learning-rate bounds must be 0 < min <= max, got "
                           f"{min_learning_rate}, {max_learning_rate}")
        if self.actor.is_recurrent or self.critic.is_recurrent or self.rnd or self.symmetry:
            raise BmiError("MonitoredPPO updates feed-forward actors and critics without "
                           "RND or symmetry")
        self.min_learning_rate, self.max_learning_rate = min_learning_rate, max_learning_rate
        self.diagnostics: dict[str, float] = {}
        self.minibatch_kl: list[float] = []
        self.minibatch_rate: list[float] = []

    # ------------------------------------------------------------------ the rate
    def _global_mean(self, value: torch.Tensor) -> torch.Tensor:
        """``value`` averaged over the processes of a multi-GPU run."""
        if self.is_multi_gpu:
            value = value.clone()
            torch.distributed.all_reduce(value, op=torch.distributed.ReduceOp.SUM)
            value /= self.gpu_world_size
        return value

    def adapt_learning_rate(self, kl: float) -> None:
        """The adaptive rule on one KL: above 2 x desired the rate / 1.5, below half of it
        (and above 0) x 1.5, within the bounds; every process takes rank 0's rate."""
        if self.gpu_global_rank == 0:
            if kl > 2.0 * self.desired_kl:
                self.learning_rate = max(self.min_learning_rate, self.learning_rate / 1.5)
            elif 0.0 < kl < self.desired_kl / 2.0:
                self.learning_rate = min(self.max_learning_rate, self.learning_rate * 1.5)
        if self.is_multi_gpu:
            rate = torch.tensor(self.learning_rate, device=self.device)
            torch.distributed.broadcast(rate, src=0)
            self.learning_rate = float(rate)
        for group in self.optimizer.param_groups:
            group["lr"] = self.learning_rate

    # ------------------------------------------------------------------ the update
    def update(self) -> dict[str, float]:
        """One PPO update over the stored rollout (rsl-rl's); sets ``diagnostics``."""
        st = self.storage
        explained = explained_variance(st.values.flatten(), st.returns.flatten())
        sums = {"value": 0.0, "surrogate": 0.0, "entropy": 0.0}
        kls: list[float] = []
        clipped: list[float] = []
        rates: list[float] = []
        for batch in st.mini_batch_generator(self.num_mini_batches, self.num_learning_epochs):
            advantages = batch.advantages.squeeze(-1)
            if self.normalize_advantage_per_mini_batch:
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
            self.actor(batch.observations, stochastic_output=True)
            log_prob = self.actor.get_output_log_prob(batch.actions)
            values = self.critic(batch.observations)
            entropy = self.actor.output_entropy
            with torch.no_grad():
                kl = float(self._global_mean(mean_kl(
                    self.actor, batch.old_distribution_params,
                    self.actor.output_distribution_params)))
            kls.append(kl)
            if self.schedule == "adaptive":
                self.adapt_learning_rate(kl)
            rates.append(self.learning_rate)

            ratio = torch.exp(log_prob - batch.old_actions_log_prob.squeeze(-1))
            surrogate = torch.max(-advantages * ratio, -advantages * torch.clamp(
                ratio, 1.0 - self.clip_param, 1.0 + self.clip_param)).mean()
            if self.use_clipped_value_loss:
                clipped_values = batch.values + (values - batch.values).clamp(
                    -self.clip_param, self.clip_param)
                value_loss = torch.max((values - batch.returns).pow(2),
                                       (clipped_values - batch.returns).pow(2)).mean()
            else:
                value_loss = (batch.returns - values).pow(2).mean()
            loss = (surrogate + self.value_loss_coef * value_loss
                    - self.entropy_coef * entropy.mean())

            self.optimizer.zero_grad()
            loss.backward()
            if self.is_multi_gpu:
                self.reduce_parameters()
            nn.utils.clip_grad_norm_(self.actor.parameters(), self.max_grad_norm)
            nn.utils.clip_grad_norm_(self.critic.parameters(), self.max_grad_norm)
            self.optimizer.step()

            with torch.no_grad():
                clipped.append(float(((ratio - 1.0).abs() > self.clip_param).float().mean()))
            sums["value"] += value_loss.item()
            sums["surrogate"] += surrogate.item()
            sums["entropy"] += entropy.mean().item()

        update_kl = self._update_kl()
        if self.schedule == "kl_per_update":
            self.adapt_learning_rate(update_kl)
        obs = st.observations.flatten(0, 1)
        self.actor.update_normalization(obs)
        self.critic.update_normalization(obs)
        st.clear()

        self.minibatch_kl, self.minibatch_rate = kls, rates
        n = len(kls)
        losses = {k: v / n for k, v in sums.items()}
        self.diagnostics = {
            "kl_mean": sum(kls) / n, "kl_max": max(kls), "kl_update": update_kl,
            "clip_fraction": sum(clipped) / n, "explained_variance": explained,
            "value_loss": losses["value"], "learning_rate_mean": sum(rates) / n,
            "learning_rate_end": self.learning_rate}
        return losses

    def _update_kl(self) -> float:
        """KL (rollout policy || updated policy), mean over the stored rollout."""
        st = self.storage
        old = tuple(p.flatten(0, 1) for p in st.distribution_params)
        with torch.no_grad():
            self.actor(st.observations.flatten(0, 1), stochastic_output=True)
            return float(self._global_mean(mean_kl(self.actor, old,
                                                   self.actor.output_distribution_params)))
