"""Stage pretrain@<variant>: PPO on the tracking env, conditioned on one latent model.

Resumable: every ``pretrain.checkpoint_interval`` iterations a checkpoint goes to
``--checkpoints`` (not a DVC output, so it survives an interrupted run); a rerun with the
same inputs and params (the number of iterations aside) continues from the newest one.
SIGTERM stops after the current iteration with a checkpoint; SIGKILL loses at most the
iterations since the last one. The outputs are written only when the run completes.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from bmi.config import EnvConfig, PretrainConfig, load_section, result_dict
from bmi.errors import BmiError
from bmi.io import sha256
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.runner import Runner
from bmi.stage import parser, run


def _parser() -> argparse.ArgumentParser:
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
    return p


def main(argv: list[str] | None = None) -> None:
    args = _parser().parse_args(argv)
    env_cfg = load_section(EnvConfig, args.params, "env")
    cfg = load_section(PretrainConfig, args.params, "pretrain")
    if args.keep_every < 0 or args.keep_every % cfg.checkpoint_interval:
        raise BmiError(f"--keep-every {args.keep_every}: checkpoints are written every "
                       f"pretrain.checkpoint_interval = {cfg.checkpoint_interval} iterations; "
                       "keep a multiple of it")
    latent, buffer = load_latent_model(args.model), LatentBuffer.load(args.buffer)
    runner = Runner(__file__, argv, cfg)
    runner.build(env_cfg, latent.to(runner.device), buffer, cfg.seed)
    resolved = {"env": result_dict("env", env_cfg), "pretrain": result_dict("pretrain", cfg)}
    run_id = ckpt_io.fingerprint({
        "variant": args.variant, "env": resolved["env"],
        "pretrain": {k: v for k, v in resolved["pretrain"].items() if k != "iterations"},
        "model": sha256(args.model), "buffer": sha256(args.buffer)})
    meta = {"variant": args.variant, "model_sha256": sha256(args.model),
            "buffer_sha256": sha256(args.buffer)} | resolved
    runner.resume(args.checkpoints, run_id, args.variant)
    progress = runner.learn(args.out, args.checkpoints, run_id, meta, args.variant,
                            args.keep_every)
    if not runner.finish():
        return
    summary = runner.save_pretrained(args.out, args.checkpoints, run_id, meta, resolved,
                                     args.variant, args.keep_every)
    print(f"[{args.variant}] done in {progress.elapsed():.0f}s: reward "
          f"{summary['mean_reward_first']} -> {summary['mean_reward_last']}, episode length "
          f"{summary['mean_episode_length_first']} -> {summary['mean_episode_length_last']}")


if __name__ == "__main__":
    run(main)
