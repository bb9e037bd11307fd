"""Stage finetune: BMI, Algorithm 1, from pretrain@scae and train_latent@scae.

K = ``finetune.iterations`` outer iterations, each: ``finetune.ppo_iterations`` PPO
iterations (M1) whose rollouts fill the buffer D with (latent sample, robot state) pairs,
then ``decoder_epochs x decoder_minibatches`` decoder updates (M2) on D (see
``bmi.rl.bmi_decoder``). The environment's references come from the updated decoder from
then on. Once an update's mean robot-state loss falls below ``finetune.decoder_stop_loss``
the decoder is frozen for the rest of the run, as BMI's official runner does (its loss is
the same mean over the batch of the squared error summed over the 27 de-normalised
dimensions); the outer iteration at which it stopped goes into ``summary.json``. PPO keeps
the pretraining hyperparameters and continues from its optimiser state (and the
environment from its adaptive tolerances, curriculum and sampler). The first episodes get
random time limits (``TrackingEnv.spread_time_outs``): a pretrained policy survives, so
without them every surviving robot would time out on the same step and that burst would
tighten the height curriculum far beyond what the policy sustains (measured: 0.44 m to
0.29 m at iteration 42, and the mean episode length fell from 328 to 60 steps).
"""

from __future__ import annotations

import copy
from pathlib import Path

import torch

from bmi.config import (
    EnvConfig,
    FinetuneConfig,
    PretrainConfig,
    load_section,
    result_dict,
    to_dict,
)
from bmi.env.tracking_env import TrackingEnv
from bmi.io import sha256, write_json, write_yaml
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model, save_latent_model
from bmi.perf import tune_allocator
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.bmi_decoder import (
    PairBuffer,
    decoder_losses,
    decoder_parameters,
    decoding_distance,
    freeze_all_but_decoder,
    parameters_equal,
    update_decoder,
)
from bmi.rl.distributed import init_distributed, process_env_config, relaunch
from bmi.rl.episodes import EpisodeTracker
from bmi.rl.loop import ppo_iteration
from bmi.rl.ppo import make_ppo
from bmi.rl.summary import summarize
from bmi.stage import Progress, parser, run
from bmi.writer import MetricsWriter, NullWriter

DISTANCE_SAMPLES = 2048
"""Buffer rows (with their own phases) on which the decodings are compared."""


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--policy", required=True, type=Path, help="pretrain@scae's policy.pt")
    p.add_argument("--model", required=True, type=Path, help="train_latent@scae's model.pt")
    p.add_argument("--buffer", required=True, type=Path, help="build_buffer@scae's buffer.pt")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    args = p.parse_args(argv)
    env_cfg = load_section(EnvConfig, args.params, "env")
    pre = load_section(PretrainConfig, args.params, "pretrain")
    cfg = load_section(FinetuneConfig, args.params, "finetune")
    latent, buffer = load_latent_model(args.model), LatentBuffer.load(args.buffer)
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
    env.spread_time_outs()  # the pretrained robots survive: no burst of time-outs
    freeze_all_but_decoder(latent.model)
    optimizer = torch.optim.Adam(decoder_parameters(latent.model), lr=cfg.decoder_learning_rate)

    if ddp.is_main:
        args.out.mkdir(parents=True, exist_ok=True)
    tracker = EpisodeTracker(env.num_envs)
    obs = env.get_observations().to(device)
    alg.train_mode()
    history: list[dict[str, float]] = []
    stopped_at: int | None = None
    progress = Progress("bmi", cfg.iterations)
    with MetricsWriter(args.out) if ddp.is_main else NullWriter() as writer:
        for k in range(cfg.iterations):
            # ---------------------------------------------- policy learning (M1)
            pairs = PairBuffer.empty()
            for m in range(cfg.ppo_iterations):
                it = k * cfg.ppo_iterations + m
                obs, metrics = ppo_iteration(env, alg, obs, pre.num_steps_per_env, tracker, it,
                                             on_step=pairs.add_from)
            # ---------------------------------------------- decoder update (M2)
            if stopped_at is None:
                losses = update_decoder(latent, optimizer, pairs, cfg.decoder_epochs,
                                        cfg.decoder_minibatches, cfg.beta, generator, ddp)
                if losses["decoder/motion"] < cfg.decoder_stop_loss:
                    stopped_at = k + 1
                    print(f"[bmi] decoder loss {losses['decoder/motion']:.3f} < "
                          f"{cfg.decoder_stop_loss}: decoder frozen after outer iteration "
                          f"{stopped_at}", flush=True)
            else:  # frozen: D's loss is still measured, nothing learns
                losses = decoder_losses(latent, pairs, cfg.beta, ddp)
            frozen = stopped_at is not None and stopped_at <= k
            metrics |= losses | {"decoder/pairs": float(len(pairs)),
                                 "decoder/frozen": float(frozen)}
            history.append(metrics)
            writer.log(k, metrics)
            if ddp.is_main:
                progress.print(k + 1, f"{metrics['env_steps_per_s']:.0f} steps/s  "
                                      f"reward {metrics['mean_reward']:.3f}  "
                                      f"decoder motion {losses['decoder/motion']:.4f} "
                                      f"latent {losses['decoder/latent']:.4f}")
    env.close()
    ddp.close()
    if not ddp.is_main:
        return

    rows = torch.randperm(len(buffer.motion_id), generator=generator)[:DISTANCE_SAMPLES]
    samples = tuple(x[rows].to(device) for x in buffer.params)
    distance = decoding_distance(original, latent, samples)
    summary = summarize(history, "bmi", 0) | {
        "decoder_changed": not parameters_equal(decoder_parameters(latent.model),
                                                decoder_parameters(original.model)),
        "encoder_changed": latent.model.encoder_digest() != original.model.encoder_digest(),
        "latent_distance": distance["latent"], "motion_distance": distance["motion"],
        "decoder_motion_loss_first": history[0]["decoder/motion"],
        "decoder_motion_loss_last": history[-1]["decoder/motion"],
        "decoder_latent_loss_first": history[0]["decoder/latent"],
        "decoder_latent_loss_last": history[-1]["decoder/latent"],
        "decoder_stopped_at": stopped_at,
    }
    resolved = {"env": result_dict("env", env_cfg), "pretrain": result_dict("pretrain", pre),
                "finetune": to_dict(cfg)}
    write_yaml(args.out / "config.yaml", resolved)
    write_json(args.out / "summary.json", summary)
    save_latent_model(args.out / "model.pt", latent.model, latent.mean, latent.std, "bmi",
                      latent.beta, latent.config | {"finetune": to_dict(cfg),
                                                    "finetuned_from": sha256(args.model)})
    meta = {"variant": "bmi", "model_sha256": sha256(args.out / "model.pt"),
            "buffer_sha256": sha256(args.buffer), "pretrained_from": sha256(args.policy)}
    ckpt_io.save_policy(args.out / "policy.pt", alg, cfg.iterations,
                        ckpt_io.without_timings(history), ckpt_io.fingerprint(meta),
                        meta | resolved, env.learning_state())
    print(f"[bmi] done in {progress.elapsed():.0f}s: decoder changed "
          f"{summary['decoder_changed']}, encoder changed {summary['encoder_changed']}, "
          f"latent distance {distance['latent']:.4g}")


if __name__ == "__main__":
    run(main)
