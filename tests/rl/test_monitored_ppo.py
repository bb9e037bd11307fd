"""MonitoredPPO: rsl-rl's update step for step, its diagnostics, and why rsl-rl's adaptive
schedule reports a rate near its floor (the KL it tests grows through every update)."""

from __future__ import annotations

import copy
import math
from types import SimpleNamespace

import pytest
import torch
from rsl_rl.algorithms import PPO
from tensordict import TensorDict

from bmi.config import PretrainConfig, from_dict
from bmi.errors import BmiError
from bmi.rl.monitored_ppo import DIAGNOSTICS, MonitoredPPO, explained_variance
from bmi.rl.ppo import train_config
from tests.conftest import profile

OBS, ACTIONS, ENVS, STEPS = 6, 3, 32, 8


def _config(**ppo: object) -> PretrainConfig:
    data = copy.deepcopy(profile("smoke")["pretrain"])
    data["ppo"].update(ppo)
    data["num_steps_per_env"] = STEPS
    return from_dict(PretrainConfig, data, "pretrain")


def _obs(generator: torch.Generator) -> TensorDict:
    x = torch.randn(ENVS, OBS, generator=generator)
    return TensorDict({"policy": x, "critic": x}, batch_size=[ENVS])


def _build(cls: type, **ppo: object) -> PPO:
    """PPO of class ``cls`` on a stand-in env of ENVS envs (same weights for the same seed)."""
    torch.manual_seed(0)
    train = copy.deepcopy(train_config(_config(**ppo)))
    train["algorithm"]["class_name"] = cls
    if cls is PPO:
        for key in ("min_learning_rate", "max_learning_rate"):
            train["algorithm"].pop(key)
    env = SimpleNamespace(num_envs=ENVS, num_actions=ACTIONS)
    alg = PPO.construct_algorithm(_obs(torch.Generator().manual_seed(1)), env, train, "cpu")
    alg.train_mode()
    return alg


def _rollout(alg: PPO, seed: int) -> None:
    """STEPS steps of a synthetic task (reward: minus the distance of the action to the
    observation's first columns), then returns: the storage is ready for ``update``."""
    g = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)  # the actions' noise
    obs = _obs(g)
    with torch.inference_mode():
        for _ in range(STEPS):
            actions = alg.act(obs)
            rewards = -(actions - obs["policy"][:, :ACTIONS]).square().sum(-1)
            obs = _obs(g)
            alg.process_env_step(obs, rewards, torch.zeros(ENVS, dtype=torch.bool), {})
        alg.compute_returns(obs)


@pytest.mark.parametrize("schedule", ["adaptive", "fixed"])
def test_update_is_rsl_rl_s_step_for_step(schedule: str) -> None:
    """Same weights, rollouts and seeds: the same parameters, rate and losses as rsl-rl's
    ``PPO.update`` after three updates."""
    ours, theirs = _build(MonitoredPPO, schedule=schedule), _build(PPO, schedule=schedule)
    for k in range(3):
        for alg in (ours, theirs):
            _rollout(alg, seed=10 + k)
        torch.manual_seed(100 + k)
        a = ours.update()
        torch.manual_seed(100 + k)
        b = theirs.update()
        assert a == pytest.approx(b, rel=1e-5, abs=1e-8)
        assert ours.learning_rate == pytest.approx(theirs.learning_rate, rel=1e-9)
    for mine, other in zip(ours.actor.state_dict().values(),
                           theirs.actor.state_dict().values(), strict=True):
        assert torch.allclose(mine, other, atol=1e-6)


def test_diagnostics_of_an_update() -> None:
    alg = _build(MonitoredPPO, schedule="fixed", learning_rate=1e-3)
    _rollout(alg, seed=3)
    values, returns = alg.storage.values.flatten(), alg.storage.returns.flatten()
    expected = 1 - float((returns - values).var() / returns.var())
    alg.update()
    d = alg.diagnostics
    assert set(d) == set(DIAGNOSTICS)
    assert d["explained_variance"] == pytest.approx(expected, rel=1e-3)
    minibatches = alg.num_learning_epochs * alg.num_mini_batches
    assert len(alg.minibatch_kl) == len(alg.minibatch_rate) == minibatches
    assert d["kl_mean"] == pytest.approx(sum(alg.minibatch_kl) / minibatches)
    assert d["kl_max"] == max(alg.minibatch_kl) and d["kl_update"] > 0
    assert 0.0 <= d["clip_fraction"] <= 1.0
    assert d["learning_rate_mean"] == pytest.approx(1e-3) and d["learning_rate_end"] == 1e-3


def test_explained_variance_by_hand() -> None:
    returns = torch.tensor([1.0, 2.0, 3.0, 4.0])
    assert explained_variance(returns, returns) == 1.0
    # residuals 0.5, -0.5, 0.5, -0.5: variance 1/3 against 5/3 (unbiased both)
    values = returns + torch.tensor([0.5, -0.5, 0.5, -0.5])
    assert explained_variance(values, returns) == pytest.approx(1 - (1 / 3) / (5 / 3))
    assert math.isnan(explained_variance(values, torch.ones(4)))


def test_adaptive_rate_tests_a_kl_that_grows_through_the_update() -> None:
    """Why rsl-rl's adaptive schedule logs a rate near its floor: it tests, before each
    minibatch step, the KL between the rollout's policy and the current one. The first
    minibatch compares the policy with itself (KL exactly 0: the observation normaliser
    changes only after the update, so like is compared with like), and the KL then grows
    with every step; so every update starts by raising the rate and ends by cutting it,
    and the rate after the update (the one logged) lies below the rate its steps took."""
    alg = _build(MonitoredPPO, schedule="adaptive", learning_rate=1e-3, desired_kl=1e-3)
    ends, means = [], []
    for k in range(12):
        _rollout(alg, seed=20 + k)
        alg.update()
        kl = alg.minibatch_kl
        assert kl[0] == 0.0
        assert max(kl[-alg.num_mini_batches:]) > max(kl[:alg.num_mini_batches])
        ends.append(alg.diagnostics["learning_rate_end"])
        means.append(alg.diagnostics["learning_rate_mean"])
    rates = alg.minibatch_rate
    assert rates[1] == pytest.approx(1.5 * rates[0])  # the second step's KL is below half
    assert sorted(ends)[6] < 0.6 * sorted(means)[6]


def test_kl_per_update_changes_the_rate_between_updates_only() -> None:
    alg = _build(MonitoredPPO, schedule="kl_per_update", learning_rate=1e-2, desired_kl=1e-4,
                 min_learning_rate=1e-3)
    _rollout(alg, seed=5)
    alg.update()
    assert set(alg.minibatch_rate) == {1e-2}
    assert alg.diagnostics["kl_update"] > 2e-4  # far above the target: the rate / 1.5
    assert alg.learning_rate == pytest.approx(1e-2 / 1.5)
    assert alg.optimizer.param_groups[0]["lr"] == alg.learning_rate
    for k in range(10):
        _rollout(alg, seed=6 + k)
        alg.update()
    assert alg.learning_rate == 1e-3  # held at the floor


def test_unknown_schedule_and_bounds_are_refused() -> None:
    with pytest.raises(BmiError, match=r"'pretrain.ppo.schedule' must be one of \['adaptive', "
                                       r"'kl_per_update', 'fixed'\], got 'cosine'"):
        _config(schedule="cosine")
    train = train_config(_config())
    train["algorithm"]["schedule"] = "cosine"
    env = SimpleNamespace(num_envs=ENVS, num_actions=ACTIONS)
    with pytest.raises(BmiError, match="unknown PPO schedule 'cosine'; the schedules: "
                                       "adaptive, kl_per_update, fixed"):
        PPO.construct_algorithm(_obs(torch.Generator()), env, train, "cpu")
    with pytest.raises(BmiError, match="min_learning_rate' must be <= 'max_learning_rate'"):
        _config(min_learning_rate=1e-2, max_learning_rate=1e-3)
