"""Throughput of the tracking environment against the physics alone, measured in one run.

Prints one JSON object:

- ``physics_steps_per_s``: policy steps per second (``decimation`` physics steps each) of
  the same robot model, batch size and thread count, stepped through the same simulator
  with constant PD targets (the default pose; each round starts standing);
- ``env_steps_per_s``: policy steps per second of the full ``TrackingEnv`` with random
  actions: PD targets, physics, state, rewards, terminations and resets, one batched
  decode of every reference, observations with noise;
- ``ratio``: env / physics;
- with ``--pretrain-iterations N``: ``pretrain_steps_per_s``, env steps per second of N
  PPO iterations of the ``pretrain`` params (collection and update together, after one
  warm-up iteration), and ``pretrain_ratio`` = that / ``physics_steps_per_s``.

Rounds of the two alternate (physics, env, physics, env, ...) and each figure is the
median over rounds, so a noisy machine slows both alike. The decoder's weights come from
``--model`` and ``--buffer`` when given (a trained checkpoint and its buffer), otherwise
from a randomly initialised model with the params' architecture and a random buffer:
the decoding cost depends on the architecture, not on the weights.

    python benchmarks/env.py --num-envs 256 --json
    python benchmarks/env.py --num-envs 256 --json --check   # exit 1 unless ratio >= 0.3
    python benchmarks/env.py --num-envs 256 --json --pretrain-iterations 20
    python benchmarks/env.py --smoke --json   # 4 robots, 1 round of 2 steps, 1 PPO iteration
"""

from __future__ import annotations

# ruff: noqa: E402  (--help is parsed before the heavy imports)
import argparse
import contextlib
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

TARGET_RATIO = 0.3


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, default=256)
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--model", type=Path, help="latent model checkpoint (model.pt)")
    parser.add_argument("--buffer", type=Path, help="its latent buffer (buffer.pt)")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--steps", type=int, default=50, help="policy steps per round")
    parser.add_argument("--pretrain-iterations", type=int, default=0,
                        help="also time this many PPO iterations (pretrain params)")
    parser.add_argument("--json", action="store_true", help="print only the JSON object")
    parser.add_argument("--check", action="store_true",
                        help=f"exit 1 unless ratio >= {TARGET_RATIO}")
    parser.add_argument("--smoke", action="store_true",
                        help="tiny sizes (4 robots, one round of 2 steps, one PPO iteration)")
    return parser


if __name__ == "__main__":  # --help answers here, before the heavy imports below
    build_parser().parse_args()

import mujoco
import numpy as np
import torch

from bmi.config import EnvConfig, TrainLatentConfig, load_section
from bmi.env.tracking_env import TrackingEnv
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint, load_latent_model
from bmi.latent.model import LatentParams, PeriodicAutoencoder
from bmi.motion import layout
from bmi.perf import tune_allocator
from bmi.robot.kinematics import default_joint_pos, floor_height, load_model
from bmi.sim.make import make_simulator
from bmi.sim.simulator import Simulator


def _random_latent(params: Path, rows: int = 4096) -> tuple[LatentCheckpoint, LatentBuffer]:
    cfg = load_section(TrainLatentConfig, params, "train_latent").model
    torch.manual_seed(0)
    model = PeriodicAutoencoder(layout.STATE_DIM, cfg.window, cfg.latent_channels,
                                cfg.encoder_channels, cfg.decoder_channels, 0.02).eval()
    mean = torch.zeros(layout.STATE_DIM)
    mean[layout.GRAVITY] = torch.tensor([0.0, 0.0, -1.0])
    mean[layout.JOINT_POS] = torch.from_numpy(default_joint_pos()).float()
    ckpt = LatentCheckpoint(model, mean, torch.full((layout.STATE_DIM,), 0.1), "random", 0.0,
                            {})
    c = cfg.latent_channels
    theta = LatentParams(torch.rand(rows, c) - 0.5, 0.5 + 2 * torch.rand(rows, c),
                         torch.rand(rows, c), 0.3 * torch.randn(rows, c))
    ids = torch.arange(rows)
    buffer = LatentBuffer(theta, ids % 13, ids % 10, ids, [f"motion_{k}" for k in range(13)], "",
                          model.encoder_digest())
    return ckpt, buffer


def _physics_round(sim: Simulator, start: tuple[torch.Tensor, torch.Tensor],
                   targets: torch.Tensor, steps: int) -> float:
    sim.reset(torch.arange(sim.num_envs), *start)
    _sync(sim.device)
    begin = time.perf_counter()
    for _ in range(steps):
        sim.step(targets)
    _sync(sim.device)
    return sim.num_envs * steps / (time.perf_counter() - begin)


def _sync(device: torch.device) -> None:
    """Wait for the device's queued work (CUDA is asynchronous), so timings are true."""
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _env_round(env: TrackingEnv, steps: int, generator: torch.Generator) -> float:
    actions = [torch.randn(env.num_envs, env.num_actions, generator=generator,
                           device=generator.device) for _ in range(steps)]
    _sync(env.sim.device)
    begin = time.perf_counter()
    for a in actions:
        env.step(a)
    _sync(env.sim.device)
    return env.num_envs * steps / (time.perf_counter() - begin)


def measure(cfg: EnvConfig, ckpt: LatentCheckpoint, buffer: LatentBuffer, rounds: int,
            steps: int, device: str = "cpu") -> dict[str, float | int | str]:
    """Alternating rounds of the simulator alone and of the environment on ``device``."""
    env = TrackingEnv(cfg, ckpt.to(device), buffer, seed=0, device=device)
    env.record_physics = False  # as in training
    model = load_model()
    sim = make_simulator(model, cfg)
    qpos = model.qpos0.copy()
    qpos[7:] = default_joint_pos()
    qpos[2] = floor_height(model, mujoco.MjData(model), qpos, 0.002)
    start = (torch.from_numpy(np.tile(qpos, (cfg.num_envs, 1))),
             torch.zeros(cfg.num_envs, model.nv, dtype=torch.float64))
    targets = torch.from_numpy(np.tile(default_joint_pos(), (cfg.num_envs, 1)))
    start = tuple(x.to(sim.device) for x in start)
    targets = targets.to(sim.device)
    generator = torch.Generator(device=device).manual_seed(0)
    _physics_round(sim, start, targets, 5)  # warm-up
    _env_round(env, 5, generator)
    physics, full = [], []
    for _ in range(rounds):
        physics.append(_physics_round(sim, start, targets, steps))
        full.append(_env_round(env, steps, generator))
    diverged = env.diverged_total
    env.close()
    sim.close()
    p, e = statistics.median(physics), statistics.median(full)
    return {"num_envs": cfg.num_envs, "backend": cfg.backend, "device": str(sim.device),
            "nthread": getattr(sim, "nthread", 0), "decimation": cfg.decimation,
            "rounds": rounds, "steps_per_round": steps,
            "physics_steps_per_s": round(p, 1), "env_steps_per_s": round(e, 1),
            "ratio": round(e / p, 3), "diverged": diverged}


def measure_pretrain(cfg: EnvConfig, params: Path, ckpt: LatentCheckpoint,
                     buffer: LatentBuffer, iterations: int, device: str = "cpu"
                     ) -> dict[str, float]:
    """Medians of PPO iterations (collection + update), one warm-up first: env steps/s
    (``steps_per_s``) and seconds (``iteration_s``)."""
    from bmi.config import PretrainConfig
    from bmi.rl.episodes import EpisodeTracker
    from bmi.rl.ppo import make_ppo
    from bmi.rl.ppo_iteration import ppo_iteration

    pre = load_section(PretrainConfig, params, "pretrain")
    torch.manual_seed(0)
    env = TrackingEnv(cfg, ckpt.to(device), buffer, seed=0, device=device)
    env.record_physics = False
    with contextlib.redirect_stdout(sys.stderr):  # rsl-rl prints the models: keep --json's
        alg = make_ppo(env, pre, device)         # stdout one JSON object
    alg.train_mode()
    obs, tracker = env.get_observations(), EpisodeTracker(env.num_envs)
    rates, seconds = [], []
    for it in range(iterations + 1):
        obs, metrics = ppo_iteration(env, alg, obs, pre.num_steps_per_env, tracker, it)
        if it:
            rates.append(metrics["env_steps_per_s"])
            seconds.append(metrics["collect_s"] + metrics["update_s"])
    env.close()
    return {"steps_per_s": statistics.median(rates), "iteration_s": statistics.median(seconds)}


def main(argv: list[str] | None = None) -> None:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.smoke:
        args.num_envs, args.rounds, args.steps, args.pretrain_iterations = 4, 1, 2, 1
    tune_allocator()
    cfg = load_section(EnvConfig, args.params, "env")
    cfg = dataclasses.replace(cfg, num_envs=args.num_envs)
    if (args.model is None) != (args.buffer is None):
        parser.error("--model and --buffer go together")
    if args.model is not None:
        ckpt, buffer = load_latent_model(args.model), LatentBuffer.load(args.buffer)
    else:
        ckpt, buffer = _random_latent(args.params)
    result = measure(cfg, ckpt, buffer, args.rounds, args.steps)
    if args.pretrain_iterations:
        rate = measure_pretrain(cfg, args.params, ckpt, buffer,
                                args.pretrain_iterations)["steps_per_s"]
        result["pretrain_iterations"] = args.pretrain_iterations
        result["pretrain_steps_per_s"] = round(rate, 1)
        result["pretrain_ratio"] = round(rate / result["physics_steps_per_s"], 3)
    result["decoder"] = str(args.model) if args.model else "random weights"
    print(json.dumps(result) if args.json else json.dumps(result, indent=2))
    if args.check and result["ratio"] < TARGET_RATIO:
        print(f"ratio {result['ratio']} < {TARGET_RATIO}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
