"""Throughput of the MuJoCo Warp backend with the tracking env on one device, in one run.

Prints one JSON object (the ``env.py`` benchmark's measures, with Warp and the device):

- ``physics_steps_per_s``: policy steps per second (``decimation`` physics steps each)
  of the Warp simulator alone, constant PD targets;
- ``env_steps_per_s``: policy steps per second of the full ``TrackingEnv`` on the same
  device, with the decoder in the step (one batched decode of every reference per step),
  random actions;
- ``ratio``: env / physics (goal: >= 0.5);
- ``ppo_iteration_s`` and ``ppo_env_steps_per_s``: medians of ``--iterations`` PPO
  iterations of the params' ``pretrain`` section (collection and update) after one
  warm-up;
- ``peak_torch_gib`` (torch's own allocations, CUDA only) and ``device_used_gib``
  (everything on the card, Warp's buffers included, read from the driver at the end).

Rounds alternate and each figure is a median, as in ``env.py``. The decoder has the
params' architecture and random weights (the cost does not depend on the weights).

    python benchmarks/gpu.py --profile paper --num-envs 4096 --json
    python benchmarks/gpu.py --smoke --json
        # Warp's CPU device, 4 robots, one round of 2 steps, one PPO iteration: a smoke
        # run (kernel compilation first, cached on disk for the next run)
"""

from __future__ import annotations

# ruff: noqa: E402  (--help is parsed before the heavy imports)
import argparse
import dataclasses
import json
import sys
import tempfile
from pathlib import Path


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, default=4096)
    parser.add_argument("--profile", default="paper",
                        help="profiles/NAME.yaml applied over the default (unless --params)")
    parser.add_argument("--params", type=Path, default=None, help="a whole params file")
    parser.add_argument("--device", default="cuda", help="torch and Warp device")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=50, help="policy steps per round")
    parser.add_argument("--iterations", type=int, default=5, help="timed PPO iterations")
    parser.add_argument("--json", action="store_true", help="print only the JSON object")
    parser.add_argument("--smoke", action="store_true",
                        help="Warp's CPU device, 4 robots, one round of 2 steps, one PPO "
                             "iteration")
    return parser


if __name__ == "__main__":  # --help answers here, before the heavy imports below
    build_parser().parse_args()

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from env import _random_latent, measure, measure_pretrain

from bmi.config import EnvConfig, load_section
from bmi.perf import tune_allocator
from bmi.profiles import DEFAULT_PARAMS, apply_text

ROOT = Path(__file__).resolve().parents[1]

GOAL_RATIO = 0.5


def main(argv: list[str] | None = None) -> None:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.smoke:
        args.device, args.num_envs, args.rounds, args.steps, args.iterations = \
            "cpu", 4, 1, 2, 1
    if args.json:  # Warp logs its banner and module loads to stdout otherwise
        import warp
        warp.config.log_level = warp.LOG_WARNING  # warp-lang >= 1.12 (config.quiet before)
    tune_allocator()
    if args.params is None:
        args.params = Path(tempfile.mkdtemp()) / f"{args.profile}.yaml"
        args.params.write_text(apply_text(DEFAULT_PARAMS.read_text(),
                                          ROOT / "profiles" / f"{args.profile}.yaml"))
    cfg = load_section(EnvConfig, args.params, "env")
    warp = dataclasses.replace(cfg.warp, device=args.device)
    cfg = dataclasses.replace(cfg, num_envs=args.num_envs, backend="warp", warp=warp)
    cuda = args.device.startswith("cuda")
    if cuda and not torch.cuda.is_available():
        sys.exit("benchmarks/gpu.py: torch sees no CUDA device (use --device cpu for "
                 "Warp's CPU device)")
    ckpt, buffer = _random_latent(args.params)
    result: dict[str, object] = {
        "device_name": torch.cuda.get_device_name(args.device) if cuda else "cpu"}
    result |= measure(cfg, ckpt, buffer, args.rounds, args.steps, args.device)
    if args.iterations:
        ppo = measure_pretrain(cfg, args.params, ckpt, buffer, args.iterations, args.device)
        result["ppo_iterations"] = args.iterations
        result["ppo_iteration_s"] = round(ppo["iteration_s"], 3)
        result["ppo_env_steps_per_s"] = round(ppo["steps_per_s"], 1)
    if cuda:
        free, total = torch.cuda.mem_get_info(args.device)
        result["peak_torch_gib"] = round(torch.cuda.max_memory_allocated(args.device) / 2**30,
                                         3)
        result["device_used_gib"] = round((total - free) / 2**30, 3)
    result["goal_ratio"] = GOAL_RATIO
    print(json.dumps(result) if args.json else json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
