"""Algorithm 1 (BMI), the bi-level loop: K outer iterations, each M1 PPO iterations that
fill the pair buffer D, then the decoder update (M2 steps) on D.

One function, ``run_bmi``, with the order of the official runner spelled out:

1. M1 = ``ppo_iterations`` PPO iterations; every env step adds its (latent sample,
   robot state) pairs to a fresh D (``PairBuffer``).
2. The check of the decoder's motion term on D before the update, at the frame the
   environment tracks and at the window's last frame (the official code's frame).
3. The decoder update on D, unless the run never updates it (the ``control`` run)
   or the stop rule froze it: once an update's mean motion term is below
   ``decoder_stop_loss`` the decoder stays frozen for the rest of the run (D's losses are
   still measured). D is dropped after each outer iteration.
4. Every ``drift_interval`` outer iterations (and after the last), the decoder drift
   hook measures what the references now ask for.

Every PPO iteration gets its own row in the history and the writer (step = the global
PPO iteration); the decoder's figures join the row of the outer iteration's last PPO
iteration, the drift figures the row at which they were measured.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import torch
from rsl_rl.algorithms import PPO

from bmi.config import FinetuneConfig
from bmi.env.tracking_env import TrackingEnv
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.rl.bmi_decoder import (
    PairBuffer,
    decoder_losses,
    motion_loss_per_dimension,
    state_weights,
    update_decoder,
)
from bmi.rl.distributed import Distributed
from bmi.rl.episodes import EpisodeTracker
from bmi.rl.ppo_iteration import ppo_iteration
from bmi.writer import MetricsWriter, NullWriter

DriftHook = Callable[[LatentCheckpoint], dict[str, float]]
"""The decoder's current figures (``drift/...`` keys) from the fine-tuned checkpoint."""

ProgressHook = Callable[[int, dict[str, float]], None]
"""Called after each outer iteration with its number (1-based) and its last row."""


@dataclass
class BmiRun:
    """What ``run_bmi`` did.

    ``history``: one metrics row per PPO iteration (``K * M1``); ``decoder``: one row of
    decoder figures per outer iteration (``K``); ``drift``: the drift hook's rows, each
    with ``outer_iteration`` (the decoder updates applied before it: 0 = the original);
    ``stopped_at``: the outer iteration (1-based) whose update met the stop rule, or None;
    ``per_dimension_first`` / ``_last``: the motion term per state dimension ``(27,)`` on
    the first D with the original decoder, and on the last D with the final decoder.
    """

    history: list[dict[str, float]] = field(default_factory=list)
    decoder: list[dict[str, float]] = field(default_factory=list)
    drift: list[dict[str, float]] = field(default_factory=list)
    stopped_at: int | None = None
    per_dimension_first: list[float] = field(default_factory=list)
    per_dimension_last: list[float] = field(default_factory=list)


def _logged(drift_row: dict[str, float]) -> dict[str, float]:
    return {k: v for k, v in drift_row.items() if k != "outer_iteration"}


def _per_dimension(latent: LatentCheckpoint, pairs: PairBuffer, ddp: Distributed | None
                   ) -> list[float]:
    per_dim = motion_loss_per_dimension(latent, pairs).double()
    if ddp is not None:
        ddp.all_reduce_mean([per_dim])
    return per_dim.tolist()


def reset_learning_rate(alg: PPO, learning_rate: float) -> None:
    """Restart PPO's (adaptive) learning rate at ``learning_rate``, in the optimiser too."""
    alg.learning_rate = learning_rate
    for group in alg.optimizer.param_groups:
        group["lr"] = learning_rate


def run_bmi(env: TrackingEnv, alg: PPO, latent: LatentCheckpoint,
            optimizer: torch.optim.Optimizer | None, cfg: FinetuneConfig, num_steps: int,
            generator: torch.Generator, ddp: Distributed | None = None,
            writer: MetricsWriter | NullWriter | None = None,
            drift: DriftHook | None = None, progress: ProgressHook | None = None) -> BmiRun:
    """Algorithm 1 on ``env`` (whose references ``latent`` decodes) from ``alg``'s policy.

    ``optimizer`` None: the decoder is never updated (the control run; D's losses are
    still measured); otherwise it holds the decoder's parameters. ``num_steps``: env
    steps per robot per PPO iteration. Raises ``BmiError`` from the decoder update when D
    has fewer valid pairs than ``decoder_minibatches``.
    """
    writer = writer if writer is not None else NullWriter()
    run = BmiRun()
    last_frame = latent.model.window - 1
    weights = state_weights(cfg.decoder_state_weights)
    tracker = EpisodeTracker(env.num_envs)
    obs = env.get_observations().to(alg.device)
    alg.train_mode()
    pending: dict[str, float] = {}
    if drift is not None:
        run.drift.append({"outer_iteration": 0.0} | drift(latent))
        pending = _logged(run.drift[-1])
    for k in range(cfg.iterations):
        # ------------------------------------------------ policy learning (M1), fills D
        pairs = PairBuffer.empty()
        rows = []
        for m in range(cfg.ppo_iterations):
            it = k * cfg.ppo_iterations + m
            obs, metrics = ppo_iteration(env, alg, obs, num_steps, tracker, it,
                                         on_step=pairs.add_from)
            rows.append(metrics | pending)
            pending = {}
        # ------------------------------------------------ the loss check on D
        before = decoder_losses(latent, pairs, cfg.beta, ddp, weights=weights)
        check = {"decoder/check/motion_target_frame": before["decoder/motion"],
                 "decoder/check/motion_last_frame":
                 decoder_losses(latent, pairs, cfg.beta, ddp, frame=last_frame)
                 ["decoder/motion"]}
        if k == 0:
            run.per_dimension_first = _per_dimension(latent, pairs, ddp)
        # ------------------------------------------------ decoder update (M2)
        learning = optimizer is not None and run.stopped_at is None
        if learning:
            assert optimizer is not None
            losses = update_decoder(latent, optimizer, pairs, cfg.decoder_epochs,
                                    cfg.decoder_minibatches, cfg.beta, generator, ddp,
                                    cfg.decoder_batch_norm, weights)
            if losses["decoder/motion"] < cfg.decoder_stop_loss:
                run.stopped_at = k + 1
        else:  # frozen or never learning: D's loss is still measured, nothing learns
            losses = before
        if k + 1 == cfg.iterations:
            run.per_dimension_last = _per_dimension(latent, pairs, ddp)
        decoder = losses | check | {"decoder/pairs": float(len(pairs)),
                                    "decoder/frozen": float(not learning)}
        run.decoder.append(decoder)
        rows[-1] |= decoder
        # ------------------------------------------------ what the references ask for now
        if drift is not None and ((k + 1) % cfg.drift_interval == 0
                                  or k + 1 == cfg.iterations):
            run.drift.append({"outer_iteration": float(k + 1)} | drift(latent))
            pending = _logged(run.drift[-1])
        for m, row in enumerate(rows):
            writer.log(k * cfg.ppo_iterations + m, row)
        run.history += rows
        if progress is not None:
            progress(k + 1, rows[-1])
    if pending:  # measured after the last update: a row of its own
        writer.log(cfg.iterations * cfg.ppo_iterations, pending)
    return run
