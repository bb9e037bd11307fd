"""Stage train_latent@<variant>: the periodic autoencoder, FLD (beta = 0) or SCAE.

Besides the reconstruction errors, ``metrics.json`` reports how dynamic the decoded
references are: the decoded kick time, kick height and jump time as fractions of the
dataset's (``bmi.latent.fidelity``), on ``train_latent.fidelity``'s episodes: with
``evaluate``'s values, exactly the references the evaluation episodes will track, so that
``dvc exp show`` compares latent schedules by what the policies will be asked to do.
"""

from __future__ import annotations

import math
from pathlib import Path

import torch

from bmi.config import (
    EnvConfig,
    EvaluateConfig,
    TrainLatentConfig,
    load_section,
    to_dict,
)
from bmi.data.prepared_dataset import PreparedDataset
from bmi.errors import BmiError
from bmi.eval.dataset_metrics import reference_metrics
from bmi.io import write_json, write_yaml
from bmi.latent.buffer import build_buffer
from bmi.latent.checkpoint import LatentCheckpoint, save_latent_model
from bmi.latent.fidelity import decoded_metrics, ratios
from bmi.latent.model import PeriodicAutoencoder
from bmi.latent.trainer import train_latent
from bmi.perf import tune_allocator
from bmi.robot.kinematics import load_model
from bmi.stage import Progress, parser, run
from bmi.writer import MetricsWriter

FIDELITY_BATCH = 1024
"""Windows encoded at once for the buffer of the fidelity measurement."""


def decoded_fidelity(model: PeriodicAutoencoder, data: PreparedDataset, ckpt: LatentCheckpoint,
                     cfg: TrainLatentConfig, env: EnvConfig, ev: EvaluateConfig
                     ) -> dict[str, float | None]:
    """Decoded kick time, kick height and jump time as fractions of the dataset's."""
    robot = load_model()
    dt = float(robot.opt.timestep) * env.decimation
    buffer = build_buffer(model, data, 1, FIDELITY_BATCH, "")
    reference, feet = reference_metrics(robot, data, ev.kick_height, ev.jump_height)
    decoded = decoded_metrics(robot, ckpt, buffer, feet, cfg.fidelity.episodes_per_motion,
                              math.ceil(cfg.fidelity.episode_length_s / dt), dt,
                              ev.kick_height, ev.jump_height)
    return ratios(decoded, reference)


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--variant", required=True)
    p.add_argument("--prepared", required=True, type=Path)
    p.add_argument("--out", required=True, type=Path, help="output folder")
    args = p.parse_args(argv)
    cfg = load_section(TrainLatentConfig, args.params, "train_latent")
    env = load_section(EnvConfig, args.params, "env")
    ev = load_section(EvaluateConfig, args.params, "evaluate")
    if args.variant not in cfg.variants:
        raise BmiError(f"unknown variant '{args.variant}': params key "
                       f"'train_latent.variants' has {sorted(cfg.variants)}")
    beta = cfg.variants[args.variant].beta
    data = PreparedDataset.load(args.prepared)
    tune_allocator()
    resolved = {k: v for k, v in to_dict(cfg).items() if k != "variants"}
    resolved.update(variant=args.variant, beta=beta)

    args.out.mkdir(parents=True, exist_ok=True)
    progress = Progress(args.variant, cfg.iterations)
    with MetricsWriter(args.out, tensorboard=False, skip=("windows_per_s",)) as writer:
        def log(iteration: int, metrics: dict[str, float]) -> None:
            writer.log(iteration, metrics)
            progress.print(iteration + 1, f"{metrics['windows_per_s']:.0f} windows/s  "
                                          f"motion {metrics['eval/motion_error']:.4f}  "
                                          f"latent {metrics['eval/latent_error']:.4f}")

        model, history = train_latent(data, cfg, beta, log)
    model = model.cpu()  # trained on train_latent.device; measured and saved on the host
    final = history[-1]
    mean, std = torch.from_numpy(data.mean), torch.from_numpy(data.std)
    ckpt = LatentCheckpoint(model, mean.float(), std.float(), args.variant, beta, {})
    fidelity = decoded_fidelity(model, data, ckpt, cfg, env, ev)
    write_yaml(args.out / "config.yaml", {"train_latent": resolved})
    write_json(args.out / "metrics.json", {
        "variant": args.variant, "beta": beta, "iterations": len(history),
        "motion_error": final["eval/motion_error"], "latent_error": final["eval/latent_error"],
        "train_loss": final["train/loss"], **fidelity,
    })
    save_latent_model(args.out / "model.pt", model, mean, std, args.variant, beta,
                      {"train_latent": resolved})
    print(f"[{args.variant}] done in {progress.elapsed():.0f}s: motion error "
          f"{final['eval/motion_error']:.4f}, latent error {final['eval/latent_error']:.4f}; "
          f"decoded / dataset: {fidelity}")


if __name__ == "__main__":
    run(main)
