"""Stage pretrain@<variant>: PPO on the tracking env, conditioned on one latent model.

Resumable: every ``pretrain.checkpoint_interval`` iterations a checkpoint goes to
``--checkpoints`` (not a DVC output, so it survives an interrupted run); a rerun with the
same inputs and params (the number of iterations aside) continues from the newest one.
SIGTERM stops after the current iteration with a checkpoint; SIGKILL loses at most the
iterations since the last one. The outputs are written only when the run completes.
"""

from __future__ import annotations

import shutil
import signal
from pathlib import Path

import torch

from bmi.config import EnvConfig, PretrainConfig, load_section, result_dict
from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.io import sha256, write_json, write_yaml
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model
from bmi.perf import tune_allocator
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.distributed import init_distributed, process_env_config, relaunch
from bmi.rl.episodes import EpisodeTracker
from bmi.rl.loop import ppo_iteration
from bmi.rl.ppo import make_ppo
from bmi.rl.summary import summarize
from bmi.stage import Progress, parser, run
from bmi.writer import MetricsWriter, NullWriter


class _Stop:
    """SIGTERM sets a flag; the loop checkpoints and stops after the current iteration."""

    def __init__(self) -> None:
        self.requested = False
        signal.signal(signal.SIGTERM, self._handle)

    def _handle(self, signum: int, frame: object) -> None:
        self.requested = True


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--variant", required=True)
    p.add_argument("--model", required=True, type=Path, help="latent model (model.pt)")
    p.add_argument("--buffer", required=True, type=Path, help="its latent buffer (buffer.pt)")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    p.add_argument("--checkpoints", required=True, type=Path,
                   help="folder of resumable intermediate checkpoints (not a DVC output)")
    p.add_argument("--keep-every", type=int, default=0, metavar="K",
                   help="keep the checkpoints of every K-th iteration there too (a learning "
                        "curve's policies, tools/steps_to_skill.py); default: the newest only")
    args = p.parse_args(argv)
    env_cfg = load_section(EnvConfig, args.params, "env")
    cfg = load_section(PretrainConfig, args.params, "pretrain")
    if args.keep_every < 0 or args.keep_every % cfg.checkpoint_interval:
        raise BmiError(f"--keep-every {args.keep_every}: checkpoints are written every "
                       f"pretrain.checkpoint_interval = {cfg.checkpoint_interval} iterations; "
                       "keep a multiple of it")
    latent, buffer = load_latent_model(args.model), LatentBuffer.load(args.buffer)
    relaunch(cfg.nproc_per_node, __file__, argv)  # G > 1: this script again on G processes
    ddp = init_distributed(cfg.device)
    device = ddp.device(cfg.device)
    tune_allocator()
    stop = _Stop()

    torch.manual_seed(ddp.seed(cfg.seed))
    env = TrackingEnv(process_env_config(env_cfg, ddp), latent.to(device), buffer,
                      seed=ddp.seed(cfg.seed), device=device)
    env.record_physics = False
    alg = make_ppo(env, cfg, device, ddp)
    resolved = {"env": result_dict("env", env_cfg), "pretrain": result_dict("pretrain", cfg)}
    run_id = ckpt_io.fingerprint({
        "variant": args.variant, "env": resolved["env"],
        "pretrain": {k: v for k, v in resolved["pretrain"].items() if k != "iterations"},
        "model": sha256(args.model), "buffer": sha256(args.buffer)})
    meta = {"variant": args.variant, "model_sha256": sha256(args.model),
            "buffer_sha256": sha256(args.buffer)} | resolved

    history: list[dict[str, float]] = []
    found = ckpt_io.latest(args.checkpoints, run_id, cfg.iterations)
    if found is not None:
        path, data = found
        ckpt_io.restore(alg, data, path, env=env)
        history = list(data["history"])
        if "rng" in data["meta"] and ddp.is_main:  # rank 0's; the others draw anew
            torch.set_rng_state(data["meta"]["rng"])
        else:
            torch.manual_seed(ddp.seed(cfg.seed) + 1_000_003 * data["iteration"])
        env.spread_time_outs()  # a fresh batch would otherwise time out all at once
        print(f"[{args.variant}] resuming from {path} (iteration {data['iteration']})")
    resumed_from = len(history)

    if ddp.is_main:
        args.out.mkdir(parents=True, exist_ok=True)
        shutil.rmtree(args.out / "tensorboard", ignore_errors=True)  # logged anew
    tracker = EpisodeTracker(env.num_envs)
    obs = env.get_observations().to(device)
    alg.train_mode()
    progress = Progress(args.variant, cfg.iterations, first=resumed_from)
    with MetricsWriter(args.out) if ddp.is_main else NullWriter() as writer:
        for step, row in enumerate(history):
            writer.log(step, row)
        for it in range(resumed_from, cfg.iterations):
            obs, metrics = ppo_iteration(env, alg, obs, cfg.num_steps_per_env, tracker, it)
            history.append(metrics)
            writer.log(it, metrics)
            done = it + 1
            stopping = ddp.any(stop.requested)  # every process stops after the same one
            if ddp.is_main:
                progress.print(done, f"{metrics['env_steps_per_s']:.0f} steps/s  "
                                     f"reward {metrics['mean_reward']:.3f}  "
                                     f"episode {metrics['mean_episode_length']:.1f}")
            if ddp.is_main and done < cfg.iterations and (
                    done % cfg.checkpoint_interval == 0 or stopping):
                path = args.checkpoints / f"iter_{done}.pt"
                ckpt_io.save_policy(path, alg, done, history, run_id,
                                    meta | {"rng": torch.get_rng_state()}, env.learning_state())
                ckpt_io.prune(args.checkpoints, keep=path, every=args.keep_every)
            if stopping:
                raise BmiError(f"stopped by SIGTERM after iteration {done}; a checkpoint is in "
                               f"{args.checkpoints}: rerun to resume")
    env.close()
    ddp.close()
    if not ddp.is_main:
        return
    final = args.checkpoints / f"iter_{cfg.iterations}.pt"  # a longer run continues from here
    ckpt_io.save_policy(final, alg, cfg.iterations, history, run_id,
                        meta | {"rng": torch.get_rng_state()}, env.learning_state())
    ckpt_io.prune(args.checkpoints, keep=final, every=args.keep_every)

    summary = summarize(history, args.variant, resumed_from, cfg.ppo.min_learning_rate)
    write_yaml(args.out / "config.yaml", resolved)
    write_json(args.out / "summary.json", summary)
    ckpt_io.save_policy(args.out / "policy.pt", alg, cfg.iterations,
                        ckpt_io.without_timings(history), run_id, meta, env.learning_state())
    print(f"[{args.variant}] done in {progress.elapsed():.0f}s: reward "
          f"{summary['mean_reward_first']} -> {summary['mean_reward_last']}, episode length "
          f"{summary['mean_episode_length_first']} -> {summary['mean_episode_length_last']}")


if __name__ == "__main__":
    run(main)
