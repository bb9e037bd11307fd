"""Training the latent model: FLD (beta = 0) or SCAE (beta > 0), read top to bottom.

One iteration = ``epochs`` passes, each in ``minibatches`` minibatches, over the groups
drawn for that iteration (all of them, or ``samples_per_iteration`` drawn at random).
With ``horizon_samples`` K > 0 each minibatch's loss uses window 0 and K - 1 of the N
others, drawn at random (``bmi.latent.losses.sample_offsets``). After every iteration the
motion and latent reconstruction errors are measured on the whole dataset (every
``eval_stride``-th group of every trajectory; the same K windows each time) in eval mode,
for both variants alike: FLD measures the latent error without optimising it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import torch

from bmi.config import TrainLatentConfig
from bmi.data.prepared_dataset import PreparedDataset
from bmi.errors import BmiError
from bmi.latent.losses import multi_step_loss, sample_offsets
from bmi.latent.model import PeriodicAutoencoder
from bmi.latent.windows import gather_groups, group_starts


@dataclass(frozen=True)
class Evaluation:
    motion_error: float
    latent_error: float


@torch.no_grad()
def evaluate(model: PeriodicAutoencoder, states: torch.Tensor, starts: torch.Tensor,
             cfg: TrainLatentConfig, std: torch.Tensor, offsets: torch.Tensor | None = None,
             batch_size: int = 256) -> Evaluation:
    """Mean motion and latent reconstruction errors over the given groups and windows
    (``offsets``; None: all N + 1), eval mode."""
    was_training = model.training
    model.eval()
    length = cfg.model.window + cfg.horizon
    motion = latent = 0.0
    for chunk in torch.split(starts, batch_size):
        terms = multi_step_loss(model, gather_groups(states, chunk, length), cfg.horizon,
                                cfg.decay, 0.0, std, measure_latent=True, offsets=offsets)
        motion += float(terms.motion) * len(chunk)
        latent += float(terms.latent) * len(chunk)
    model.train(was_training)
    return Evaluation(motion / len(starts), latent / len(starts))


def train_latent(data: PreparedDataset, cfg: TrainLatentConfig, beta: float,
                 log: Callable[[int, dict[str, float]], None] | None = None,
                 ) -> tuple[PeriodicAutoencoder, list[dict[str, float]]]:
    """Train one variant; ``log(iteration, metrics)`` is called after every iteration."""
    # ---- setup
    torch.manual_seed(cfg.seed)
    generator = torch.Generator().manual_seed(cfg.seed)
    device = torch.device(cfg.device)
    states = data.normalized_latent().to(device)
    std = torch.from_numpy(data.std).float().to(device)
    length = cfg.model.window + cfg.horizon
    train_starts = torch.from_numpy(group_starts(data, length)).to(device)
    eval_starts = torch.from_numpy(group_starts(data, length, cfg.eval_stride)).to(device)
    model = PeriodicAutoencoder(states.shape[1], cfg.model.window, cfg.model.latent_channels,
                                cfg.model.encoder_channels, cfg.model.decoder_channels,
                                data.dt, cfg.model.target_frame).to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate,
                                 weight_decay=cfg.weight_decay)
    history: list[dict[str, float]] = []
    # the errors are measured on the same windows every iteration
    eval_offsets = sample_offsets(cfg.horizon, cfg.horizon_samples,
                                  torch.Generator().manual_seed(cfg.seed))
    per_iteration = cfg.samples_per_iteration or len(train_starts)
    per_iteration = min(per_iteration, len(train_starts))

    for iteration in range(cfg.iterations):
        t0 = time.perf_counter()
        model.train()
        # ---- draw this iteration's groups
        pick = torch.randperm(len(train_starts), generator=generator)[:per_iteration]
        sums = {"loss": 0.0, "motion_error": 0.0, "latent_error": 0.0}
        updates = 0
        # ---- epochs x minibatches of updates
        for _ in range(cfg.epochs):
            order = pick[torch.randperm(len(pick), generator=generator)]
            for batch_idx in torch.tensor_split(order, cfg.minibatches):
                if len(batch_idx) < 2:  # batch norm needs two samples
                    continue
                batch = gather_groups(states, train_starts[batch_idx], length)
                offsets = sample_offsets(cfg.horizon, cfg.horizon_samples, generator)
                terms = multi_step_loss(model, batch, cfg.horizon, cfg.decay, beta, std,
                                        offsets=offsets)
                if not torch.isfinite(terms.total):
                    raise BmiError(f"train_latent: loss became {float(terms.total.detach())} at "
                                   f"iteration {iteration}; lower the learning rate")
                optimizer.zero_grad(set_to_none=True)
                terms.total.backward()
                optimizer.step()
                for key, value in zip(sums, terms, strict=True):
                    sums[key] += float(value.detach())
                updates += 1
        train_s = time.perf_counter() - t0
        # ---- measure on the whole dataset
        ev = evaluate(model, states, eval_starts, cfg, std, eval_offsets)
        metrics = {f"train/{k}": v / max(updates, 1) for k, v in sums.items()}
        metrics.update({"eval/motion_error": ev.motion_error,
                        "eval/latent_error": ev.latent_error})
        if not all(math.isfinite(v) for v in metrics.values()):
            raise BmiError(f"train_latent: non-finite metrics at iteration {iteration}")
        history.append(metrics)
        if log is not None:
            log(iteration, {**metrics, "windows_per_s": per_iteration * cfg.epochs / train_s})
    return model.eval(), history
