"""Where a step of the tracking environment and a PPO iteration spend their time.

For each batch size N: the environment's step (random actions) split by phase, in
milliseconds per step, and a PPO iteration of the ``pretrain`` params split into policy
inference, environment step, storage, returns and the update, in seconds per iteration.
Phases are timed by wrapping the environment's own pieces (``TrackingEnv._read_state``,
``_rewards``, ..., the simulator's ``step``, the references' ``decode``) on the instance:
the code that runs is the code that trains. ``other`` is the step's time outside every
named piece (action clipping, the copies of the tracked step, Python between the
pieces). The physics-only rate of the same batch (``benchmarks/env.py``'s baseline) is
measured in the same process for the ratio.

    python benchmarks/step_profile.py --num-envs 256,512,1024 --json
    python benchmarks/step_profile.py --num-envs 256 --markdown   # docs/speed.md's table
    python benchmarks/step_profile.py --smoke --json               # 4 robots: does it run
"""

from __future__ import annotations

# ruff: noqa: E402  (--help is parsed before the heavy imports)
import argparse
import contextlib
import dataclasses
import functools
import json
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--num-envs", default="256,512,1024", help="comma-separated batch sizes")
    p.add_argument("--params", type=Path, default=Path("params.yaml"))
    p.add_argument("--model", type=Path, help="latent model checkpoint (model.pt)")
    p.add_argument("--buffer", type=Path, help="its latent buffer (buffer.pt)")
    p.add_argument("--steps", type=int, default=100, help="profiled env steps per size")
    p.add_argument("--iterations", type=int, default=3, help="profiled PPO iterations (0: none)")
    p.add_argument("--rounds", type=int, default=3, help="rounds of the physics baseline")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--markdown", action="store_true", help="print the tables")
    p.add_argument("--smoke", action="store_true",
                   help="4 robots, 2 steps, one PPO iteration: does it run")
    return p


if __name__ == "__main__":  # --help answers here, before the heavy imports below
    build_parser().parse_args()

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.env import _random_latent, measure
from bmi.config import EnvConfig, PretrainConfig, load_section
from bmi.env.tracking_env import TrackingEnv
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint, load_latent_model
from bmi.markdown import table
from bmi.perf import tune_allocator

STEP_PHASES = (
    ("physics", "sim", "step"),
    ("robot state", "env", "_read_state"),
    ("rewards", "env", "_rewards"),
    ("terminations", "env", "_terminations"),
    ("episode bookkeeping", "env", "_episode_log"),
    ("pushes", "env", "_push"),
    ("phase advance", "references", "advance"),
    ("new references", "env", "_draw"),
    ("decode", "references", "decode"),
    ("reference bodies", "reference_bodies", "advance"),
    ("restart bodies", "reference_bodies", "restart"),
    ("robot resets", "env", "_reset_robots"),
    ("observations", "env", "_observations"),
)
"""(label, owner, method): the pieces of ``TrackingEnv.step`` in its order."""

PPO_PHASES = (("policy", "act"), ("storage", "process_env_step"),
              ("returns", "compute_returns"), ("update", "update"))
"""(label, method of rsl-rl's PPO)."""


RATE_ROWS = (("physics_steps_per_s", "physics alone"), ("env_steps_per_s", "environment"),
             ("pretrain_steps_per_s", "pretraining"), ("env_ratio", "env / physics"),
             ("pretrain_ratio", "pretraining / physics"))
"""(key, title) of the rates table."""


class PhaseTimer:
    """Accumulated wall seconds per label of wrapped callables."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)

    def wrap(self, owner: object, name: str, label: str) -> None:
        """Replace ``owner.name`` by a timed version (an instance attribute)."""
        inner: Callable[..., Any] = getattr(owner, name)

        @functools.wraps(inner)
        def timed(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.seconds[label] += time.perf_counter() - start

        setattr(owner, name, timed)

    def reset(self) -> None:
        self.seconds.clear()


def _owners(env: TrackingEnv) -> dict[str, object]:
    return {"env": env, "sim": env.sim, "references": env.references,
            "reference_bodies": env.reference_bodies}


def wrap_step(env: TrackingEnv, timer: PhaseTimer) -> None:
    """Time every piece of ``env.step`` (``STEP_PHASES``) and the step itself (``step``)."""
    owners = _owners(env)
    for label, owner, name in STEP_PHASES:
        timer.wrap(owners[owner], name, label)
    timer.wrap(env, "step", "step")


def _step_table(seconds: dict[str, float], steps: int) -> dict[str, float]:
    """ms per step of every phase, ``other`` and ``total``."""
    out = {label: 1e3 * seconds.get(label, 0.0) / steps for label, _, _ in STEP_PHASES}
    total = 1e3 * seconds["step"] / steps
    out["other"] = total - sum(out.values())
    out["total"] = total
    return {k: round(v, 3) for k, v in out.items()}


def profile_step(cfg: EnvConfig, ckpt: LatentCheckpoint, buffer: LatentBuffer, steps: int
                 ) -> dict[str, float]:
    """ms per environment step by phase, over ``steps`` steps after 5 of warm-up."""
    env = TrackingEnv(cfg, ckpt, buffer, seed=0)
    env.record_physics = False  # as in training
    timer = PhaseTimer()
    wrap_step(env, timer)
    generator = torch.Generator().manual_seed(0)
    for i in range(steps + 5):
        if i == 5:
            timer.reset()
        env.step(torch.randn(env.num_envs, env.num_actions, generator=generator))
    env.close()
    return _step_table(timer.seconds, steps)


def profile_ppo(cfg: EnvConfig, params: Path, ckpt: LatentCheckpoint, buffer: LatentBuffer,
                iterations: int) -> dict[str, Any]:
    """Seconds per PPO iteration by phase (one warm-up iteration first), the environment
    step's own phases within it (ms per step), and env steps/s."""
    from bmi.rl.episodes import EpisodeTracker
    from bmi.rl.ppo import make_ppo
    from bmi.rl.ppo_iteration import ppo_iteration

    pre = load_section(PretrainConfig, params, "pretrain")
    torch.manual_seed(0)
    env = TrackingEnv(cfg, ckpt, buffer, seed=0)
    env.record_physics = False
    with contextlib.redirect_stdout(sys.stderr):  # rsl-rl prints its models
        alg = make_ppo(env, pre, "cpu")
    alg.train_mode()
    timer = PhaseTimer()
    wrap_step(env, timer)
    for label, name in PPO_PHASES:
        timer.wrap(alg, name, label)
    obs, tracker = env.get_observations(), EpisodeTracker(env.num_envs)
    wall = 0.0
    for it in range(iterations + 1):
        if it == 1:
            timer.reset()
        start = time.perf_counter()
        obs, _ = ppo_iteration(env, alg, obs, pre.num_steps_per_env, tracker, it)
        if it:
            wall += time.perf_counter() - start
    env.close()
    s = timer.seconds
    per_it = {label: s.get(label, 0.0) / iterations for label, _ in PPO_PHASES}
    per_it["env step"] = s["step"] / iterations
    per_it["other"] = wall / iterations - sum(per_it.values())
    per_it["total"] = wall / iterations
    steps = iterations * pre.num_steps_per_env
    return {"iteration_s": {k: round(v, 4) for k, v in per_it.items()},
            "step_ms": _step_table(s, steps),
            "steps_per_s": round(env.num_envs * steps / wall, 1)}


def run(sizes: list[int], params: Path, ckpt: LatentCheckpoint, buffer: LatentBuffer,
        steps: int, iterations: int, rounds: int) -> list[dict[str, Any]]:
    base = load_section(EnvConfig, params, "env")
    results = []
    for n in sizes:
        cfg = dataclasses.replace(base, num_envs=n)
        baseline = measure(cfg, ckpt, buffer, rounds, steps)
        row: dict[str, Any] = {"num_envs": n,
                               "physics_steps_per_s": baseline["physics_steps_per_s"],
                               "env_steps_per_s": baseline["env_steps_per_s"],
                               "step_ms": profile_step(cfg, ckpt, buffer, steps)}
        if iterations:
            ppo = profile_ppo(cfg, params, ckpt, buffer, iterations)
            row |= {"ppo_iteration_s": ppo["iteration_s"], "ppo_step_ms": ppo["step_ms"],
                    "pretrain_steps_per_s": ppo["steps_per_s"]}
            row["pretrain_ratio"] = round(ppo["steps_per_s"] / row["physics_steps_per_s"], 3)
        row["env_ratio"] = round(row["env_steps_per_s"] / row["physics_steps_per_s"], 3)
        results.append(row)
    return results


def markdown(results: list[dict[str, Any]]) -> str:
    """Two tables: ms per env step by phase, and seconds per PPO iteration by phase."""
    sizes = [str(r["num_envs"]) for r in results]
    labels = [label for label, _, _ in STEP_PHASES] + ["other", "total"]
    step = table(["env step phase (ms)", *sizes],
                 [[label, *(f"{r['step_ms'][label]:.2f}" for r in results)] for label in labels])
    rates = table(["policy steps/s", *sizes], [
        [title, *(f"{r.get(key, float('nan')):,.0f}" if "ratio" not in key
                  else f"{r.get(key, float('nan')):.2f}" for r in results)]
        for key, title in RATE_ROWS])
    if "ppo_iteration_s" not in results[0]:
        return step + "\n\n" + rates
    keys = [label for label, _ in PPO_PHASES] + ["env step", "other", "total"]
    ppo = table(["PPO iteration phase (s)", *sizes],
                [[k, *(f"{r['ppo_iteration_s'][k]:.3f}" for r in results)] for k in keys])
    return step + "\n\n" + ppo + "\n\n" + rates


def main(argv: list[str] | None = None) -> None:
    p = build_parser()
    args = p.parse_args(argv)
    if args.smoke:
        args.num_envs, args.steps, args.iterations, args.rounds = "4", 2, 1, 1
    sizes = [int(n) for n in args.num_envs.split(",") if n]
    if (args.model is None) != (args.buffer is None):
        p.error("--model and --buffer go together")
    tune_allocator()
    if args.model is not None:
        ckpt, buffer = load_latent_model(args.model), LatentBuffer.load(args.buffer)
    else:
        ckpt, buffer = _random_latent(args.params)
    results = run(sizes, args.params, ckpt, buffer, args.steps, args.iterations, args.rounds)
    out = {"threads": torch.get_num_threads(), "sizes": results}
    if args.json:
        print(json.dumps(out))
    if args.markdown or not args.json:
        print(markdown(results))


if __name__ == "__main__":
    main()
