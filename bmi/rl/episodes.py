"""Episode statistics over a rollout: returns and lengths of finished episodes, term sums."""

from __future__ import annotations

from collections import deque

import torch


class EpisodeTracker:
    """Rolling means over the last ``window`` finished episodes (rsl-rl's convention).

    ``step`` takes each env step's rewards ``(N,)``, dones ``(N,)`` and ``extras["log"]``;
    ``pop_logs`` averages each log key over the steps that reported it since the last
    call (per-term episode sums are reported by the env only when episodes end).
    """

    def __init__(self, num_envs: int, window: int = 100) -> None:
        self.returns: deque[float] = deque(maxlen=window)
        self.lengths: deque[float] = deque(maxlen=window)
        self._ret = torch.zeros(num_envs)
        self._len = torch.zeros(num_envs)
        self._logs: dict[str, list[float]] = {}
        self.step_rewards: list[float] = []

    def step(self, rewards: torch.Tensor, dones: torch.Tensor, log: dict[str, float]) -> None:
        rewards, dones = rewards.detach().cpu().float(), dones.detach().cpu().bool()
        self._ret += rewards
        self._len += 1
        self.step_rewards.append(float(rewards.mean()))
        done = dones.nonzero().flatten()
        self.returns.extend(self._ret[done].tolist())
        self.lengths.extend(self._len[done].tolist())
        self._ret[done] = 0.0
        self._len[done] = 0.0
        for key, value in log.items():
            self._logs.setdefault(key, []).append(float(value))

    def mean_return(self) -> float:
        return sum(self.returns) / len(self.returns) if self.returns else float("nan")

    def mean_length(self) -> float:
        return sum(self.lengths) / len(self.lengths) if self.lengths else float("nan")

    def pop_logs(self) -> tuple[dict[str, float], float]:
        """Mean of every log key and the mean step reward since the last call."""
        means = {k: sum(v) / len(v) for k, v in self._logs.items()}
        step = sum(self.step_rewards) / len(self.step_rewards) if self.step_rewards else 0.0
        self._logs, self.step_rewards = {}, []
        return means, step
