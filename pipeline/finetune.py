"""Stage finetune: BMI, Algorithm 1, from pretrain@scae and train_latent@scae, or its
control run; ``--run`` names the run (``finetune.runs``: ``bmi`` updates the decoder,
``control`` runs the same loop and PPO budget with the decoder never updated).

The loop is ``bmi.rl.bilevel.run_bmi`` (K = ``finetune.iterations`` outer iterations of
M1 = ``finetune.ppo_iterations`` PPO iterations, then the decoder update on the pairs they
collected, the official stop rule). The official mechanics are params: the decoder's
Adam weight decay, its batch norms in train mode during the update, PPO's learning rate
restarted at ``pretrain.ppo.learning_rate`` (the optimiser state, the environment's
adaptive tolerances, curriculum and sampler continue from pretraining). The first
episodes get random time limits (``TrackingEnv.spread_time_outs``): a pretrained policy
survives, so without them every surviving robot would time out on the same step and that
burst would tighten the height curriculum far beyond what the policy sustains (measured:
0.44 m to 0.29 m at iteration 42, and the mean episode length fell from 328 to 60 steps).
Every ``finetune.drift_interval`` outer iterations the decoded kick and jump
(``bmi.rl.decoder_drift``) are logged as ``drift/...``; the whole run's figures go into
``summary.json``.
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

import torch

from bmi.config import (
    EnvConfig,
    EvaluateConfig,
    FinetuneConfig,
    PretrainConfig,
    load_section,
    result_dict,
    to_dict,
)
from bmi.data.prepared_dataset import PreparedDataset
from bmi.errors import BmiError
from bmi.eval.dataset_metrics import reference_metrics
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.bilevel import run_bmi
from bmi.rl.bmi_decoder import decoder_optimizer, freeze_all_but_decoder
from bmi.rl.decoder_drift import DecoderDrift
from bmi.rl.runner import Runner
from bmi.rl.summary import finetune_summary
from bmi.robot.kinematics import load_model
from bmi.stage import Progress, parser, run

DISTANCE_SAMPLES = 2048
"""Buffer rows (with their own phases) on which the decodings are compared."""


def _parser() -> argparse.ArgumentParser:
    p = parser(__doc__)
    p.add_argument("--run", default="bmi", help="which of finetune.runs (bmi, control)")
    p.add_argument("--policy", required=True, type=Path, help="pretrain@scae's policy.pt")
    p.add_argument("--model", required=True, type=Path, help="train_latent@scae's model.pt")
    p.add_argument("--buffer", required=True, type=Path, help="build_buffer@scae's buffer.pt")
    p.add_argument("--prepared", required=True, type=Path,
                   help="prepare's training data (the kicking foot of the drift figures)")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    return p


def _report(progress: Progress, is_main: bool, k: int, row: dict[str, float]) -> None:
    if is_main:
        progress.print(k, f"{row['env_steps_per_s']:.0f} steps/s  reward {row['mean_reward']:.3f}"
                          f"  decoder motion {row['decoder/motion']:.4f} "
                          f"latent {row['decoder/latent']:.4f}")


def main(argv: list[str] | None = None) -> None:
    args = _parser().parse_args(argv)
    env_cfg, pre = load_section(EnvConfig, args.params, "env"), load_section(
        PretrainConfig, args.params, "pretrain")
    cfg = load_section(FinetuneConfig, args.params, "finetune")
    ev = load_section(EvaluateConfig, args.params, "evaluate")
    if args.run not in cfg.runs:
        raise BmiError(f"{args.params}: no fine-tuning run '{args.run}': "
                       f"'finetune.runs' has {sorted(cfg.runs)}")
    learn_decoder = cfg.runs[args.run].update_decoder
    latent, buffer = load_latent_model(args.model), LatentBuffer.load(args.buffer)
    data, policy = PreparedDataset.load(args.prepared), ckpt_io.load_policy(args.policy)
    runner = Runner(__file__, argv, pre)
    latent = latent.to(runner.device)  # the decoder learns where the environment decodes
    original = copy.deepcopy(latent)
    generator = torch.Generator().manual_seed(runner.ddp.seed(cfg.seed))
    runner.build(env_cfg, latent, buffer, cfg.seed)
    runner.restore_pretrained(policy, args.policy,
                              pre.ppo.learning_rate if cfg.reset_learning_rate else None)
    freeze_all_but_decoder(latent.model)
    optimizer = decoder_optimizer(latent.model, cfg.decoder_learning_rate,
                                  cfg.decoder_weight_decay) if learn_decoder else None
    rows = torch.randperm(len(buffer.motion_id), generator=generator)[:DISTANCE_SAMPLES]
    samples = tuple(x[rows].to(runner.device) for x in buffer.params)
    drift = None
    if runner.is_main:
        args.out.mkdir(parents=True, exist_ok=True)
        _, feet = reference_metrics(load_model(), data, ev.kick_height, ev.jump_height)
        drift = DecoderDrift(original, buffer, feet, cfg.drift_episodes,
                             int(runner.env.max_episode_length), runner.env.dt,
                             ev.kick_height, ev.jump_height, samples)
    progress = Progress(args.run, cfg.iterations)
    with runner.writer(args.out) as writer:
        result = run_bmi(runner.env, runner.alg, latent, optimizer, cfg, pre.num_steps_per_env,
                         generator, runner.ddp, writer, drift,
                         lambda k, row: _report(progress, runner.is_main, k, row))
    if not runner.finish():
        return
    if result.stopped_at is not None:
        print(f"[{args.run}] decoder frozen after outer iteration {result.stopped_at} "
              f"(motion loss below {cfg.decoder_stop_loss})", flush=True)
    summary = finetune_summary(result, args.run, learn_decoder, original, latent, samples,
                               pre.ppo.min_learning_rate)
    resolved = {"env": result_dict("env", env_cfg), "pretrain": result_dict("pretrain", pre),
                "finetune": to_dict(cfg), "run": args.run}
    runner.save_finetuned(args.out, latent, result, summary, resolved,
                          {"model": args.model, "buffer": args.buffer, "policy": args.policy})
    print(f"[{args.run}] done in {progress.elapsed():.0f}s: decoder changed "
          f"{summary['decoder_changed']}, encoder changed {summary['encoder_changed']}, "
          f"motion distance {summary['motion_distance']:.4g}")


if __name__ == "__main__":
    run(main)
