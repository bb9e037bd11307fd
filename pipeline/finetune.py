"""Stage finetune: BMI, Algorithm 1, from pretrain@scae and train_latent@scae, or its
control run; ``--run`` names the run (``finetune.runs``: ``bmi`` updates the decoder,
``continued`` runs the same loop and PPO budget with the decoder never updated).

The loop is ``bmi.rl.bmi_loop.run_bmi`` (K = ``finetune.iterations`` outer iterations of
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
from bmi.data.convert import LATENT_NAMES
from bmi.data.prepared import PreparedDataset
from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.eval.reference import reference_metrics
from bmi.io import sha256, write_json, write_yaml
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model, save_latent_model
from bmi.perf import tune_allocator
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.bmi_decoder import (
    STATE_GROUPS,
    decoder_optimizer,
    decoder_parameters,
    decoding_distance,
    freeze_all_but_decoder,
    parameters_equal,
)
from bmi.rl.bmi_loop import reset_learning_rate, run_bmi
from bmi.rl.decoder_drift import DecoderDrift
from bmi.rl.distributed import init_distributed, process_env_config, relaunch
from bmi.rl.ppo import make_ppo
from bmi.rl.summary import summarize
from bmi.robot.kinematics import load_model
from bmi.stage import Progress, parser, run
from bmi.writer import MetricsWriter, NullWriter

DISTANCE_SAMPLES = 2048
"""Buffer rows (with their own phases) on which the decodings are compared."""


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--run", default="bmi", help="which of finetune.runs (bmi, continued)")
    p.add_argument("--policy", required=True, type=Path, help="pretrain@scae's policy.pt")
    p.add_argument("--model", required=True, type=Path, help="train_latent@scae's model.pt")
    p.add_argument("--buffer", required=True, type=Path, help="build_buffer@scae's buffer.pt")
    p.add_argument("--prepared", required=True, type=Path,
                   help="prepare's training data (the kicking foot of the drift figures)")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    args = p.parse_args(argv)
    env_cfg = load_section(EnvConfig, args.params, "env")
    pre = load_section(PretrainConfig, args.params, "pretrain")
    cfg = load_section(FinetuneConfig, args.params, "finetune")
    ev = load_section(EvaluateConfig, args.params, "evaluate")
    if args.run not in cfg.runs:
        raise BmiError(f"{args.params}: no fine-tuning run '{args.run}': "
                       f"'finetune.runs' has {sorted(cfg.runs)}")
    learn_decoder = cfg.runs[args.run].update_decoder
    latent, buffer = load_latent_model(args.model), LatentBuffer.load(args.buffer)
    data = PreparedDataset.load(args.prepared)
    policy = ckpt_io.load_policy(args.policy)
    relaunch(pre.nproc_per_node, __file__, argv)  # G > 1: this script again on G processes
    ddp = init_distributed(pre.device)
    device = ddp.device(pre.device)
    tune_allocator()

    latent = latent.to(device)  # the decoder learns where the environment decodes
    original = copy.deepcopy(latent)
    torch.manual_seed(ddp.seed(cfg.seed))
    generator = torch.Generator().manual_seed(ddp.seed(cfg.seed))
    env = TrackingEnv(process_env_config(env_cfg, ddp), latent, buffer,
                      seed=ddp.seed(cfg.seed), device=device)
    env.record_physics = False
    alg = make_ppo(env, pre, device, ddp)
    ckpt_io.restore(alg, policy, args.policy, env=env)  # the same file on every process
    if cfg.reset_learning_rate:
        reset_learning_rate(alg, pre.ppo.learning_rate)
    env.spread_time_outs()  # the pretrained robots survive: no burst of time-outs
    freeze_all_but_decoder(latent.model)
    optimizer = decoder_optimizer(latent.model, cfg.decoder_learning_rate,
                                  cfg.decoder_weight_decay) if learn_decoder else None

    rows = torch.randperm(len(buffer.motion_id), generator=generator)[:DISTANCE_SAMPLES]
    samples = tuple(x[rows].to(device) for x in buffer.params)
    drift = None
    if ddp.is_main:
        args.out.mkdir(parents=True, exist_ok=True)
        _, feet = reference_metrics(load_model(), data, ev.kick_height, ev.jump_height)
        drift = DecoderDrift(original, buffer, feet, cfg.drift_episodes,
                             int(env.max_episode_length), env.dt, ev.kick_height,
                             ev.jump_height, samples)
    progress = Progress(args.run, cfg.iterations)

    def report(k: int, row: dict[str, float]) -> None:
        if ddp.is_main:
            progress.print(k, f"{row['env_steps_per_s']:.0f} steps/s  "
                              f"reward {row['mean_reward']:.3f}  "
                              f"decoder motion {row['decoder/motion']:.4f} "
                              f"latent {row['decoder/latent']:.4f}")

    with MetricsWriter(args.out) if ddp.is_main else NullWriter() as writer:
        result = run_bmi(env, alg, latent, optimizer, cfg, pre.num_steps_per_env, generator,
                         ddp, writer, drift, report)
    env.close()
    ddp.close()
    if not ddp.is_main:
        return
    if result.stopped_at is not None:
        print(f"[{args.run}] decoder frozen after outer iteration {result.stopped_at} "
              f"(motion loss below {cfg.decoder_stop_loss})", flush=True)

    distance = decoding_distance(original, latent, samples)
    first, last = result.decoder[0], result.decoder[-1]
    summary = summarize(result.history, args.run, 0, pre.ppo.min_learning_rate) | {
        "run": args.run, "update_decoder": learn_decoder,
        "decoder_changed": not parameters_equal(decoder_parameters(latent.model),
                                                decoder_parameters(original.model)),
        "encoder_changed": latent.model.encoder_digest() != original.model.encoder_digest(),
        "latent_distance": distance["latent"], "motion_distance": distance["motion"],
        "decoder_motion_loss_first": first["decoder/motion"],
        "decoder_motion_loss_last": last["decoder/motion"],
        "decoder_latent_loss_first": first["decoder/latent"],
        "decoder_latent_loss_last": last["decoder/latent"],
        "decoder_motion_loss_last_frame_first": first["decoder/check/motion_last_frame"],
        "decoder_motion_loss_last_frame_last": last["decoder/check/motion_last_frame"],
        "decoder_motion_by_group_first": {g: first[f"decoder/by_group/{g}"] for g in STATE_GROUPS},
        "decoder_motion_by_group_last": {g: last[f"decoder/by_group/{g}"] for g in STATE_GROUPS},
        "decoder_motion_by_dimension_first": dict(zip(LATENT_NAMES, result.per_dimension_first,
                                                      strict=True)),
        "decoder_motion_by_dimension_last": dict(zip(LATENT_NAMES, result.per_dimension_last,
                                                     strict=True)),
        "decoder_stopped_at": result.stopped_at,
        "drift": result.drift,
    }
    resolved = {"env": result_dict("env", env_cfg), "pretrain": result_dict("pretrain", pre),
                "finetune": to_dict(cfg), "run": args.run}
    write_yaml(args.out / "config.yaml", resolved)
    write_json(args.out / "summary.json", summary)
    save_latent_model(args.out / "model.pt", latent.model, latent.mean, latent.std, "bmi",
                      latent.beta, latent.config | {"finetune": to_dict(cfg), "run": args.run,
                                                    "finetuned_from": sha256(args.model)})
    meta = {"variant": "bmi", "run": args.run, "model_sha256": sha256(args.out / "model.pt"),
            "buffer_sha256": sha256(args.buffer), "pretrained_from": sha256(args.policy)}
    ckpt_io.save_policy(args.out / "policy.pt", alg, len(result.history),
                        ckpt_io.without_timings(result.history), ckpt_io.fingerprint(meta),
                        meta | resolved, env.learning_state())
    print(f"[{args.run}] done in {progress.elapsed():.0f}s: decoder changed "
          f"{summary['decoder_changed']}, encoder changed {summary['encoder_changed']}, "
          f"motion distance {distance['motion']:.4g}")


if __name__ == "__main__":
    run(main)
