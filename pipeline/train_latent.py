"""Stage train_latent@<variant>: the periodic autoencoder, FLD (beta = 0) or SCAE."""

from __future__ import annotations

import time
from pathlib import Path

import torch

from bmi.config import TrainLatentConfig, load_section, to_dict
from bmi.data.prepared import PreparedDataset
from bmi.errors import BmiError
from bmi.io import write_json, write_yaml
from bmi.latent.checkpoint import save_latent_model
from bmi.latent.trainer import train_latent
from bmi.perf import tune_allocator
from bmi.stage import parser, run


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--variant", required=True)
    p.add_argument("--prepared", required=True, type=Path)
    p.add_argument("--out", required=True, type=Path, help="output folder")
    args = p.parse_args(argv)
    cfg = load_section(TrainLatentConfig, args.params, "train_latent")
    if args.variant not in cfg.variants:
        raise BmiError(f"unknown variant '{args.variant}': params key "
                       f"'train_latent.variants' has {sorted(cfg.variants)}")
    beta = cfg.variants[args.variant].beta
    data = PreparedDataset.load(args.prepared)
    tune_allocator()
    resolved = {k: v for k, v in to_dict(cfg).items() if k != "variants"}
    resolved.update(variant=args.variant, beta=beta)

    from dvclive import Live  # imported here: it is slow to import

    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with Live(dir=str(args.out / "live"), dvcyaml=None, save_dvc_exp=False,
              report=None) as live:
        def log(iteration: int, metrics: dict[str, float]) -> None:
            for key, value in metrics.items():
                if key != "windows_per_s":
                    live.log_metric(key, value)
            live.next_step()
            elapsed = time.perf_counter() - start
            left = elapsed / (iteration + 1) * (cfg.iterations - iteration - 1)
            print(f"[{args.variant}] it {iteration + 1}/{cfg.iterations}  "
                  f"{metrics['windows_per_s']:.0f} windows/s  "
                  f"motion {metrics['eval/motion_error']:.4f}  "
                  f"latent {metrics['eval/latent_error']:.4f}  ~{left:.0f}s left", flush=True)

        model, history = train_latent(data, cfg, beta, log)
    final = history[-1]
    mean, std = torch.from_numpy(data.mean), torch.from_numpy(data.std)
    write_yaml(args.out / "config.yaml", {"train_latent": resolved})
    write_json(args.out / "metrics.json", {
        "variant": args.variant, "beta": beta, "iterations": len(history),
        "motion_error": final["eval/motion_error"], "latent_error": final["eval/latent_error"],
        "train_loss": final["train/loss"],
    })
    save_latent_model(args.out / "model.pt", model, mean, std, args.variant, beta,
                      {"train_latent": resolved})
    print(f"[{args.variant}] done in {time.perf_counter() - start:.0f}s: motion error "
          f"{final['eval/motion_error']:.4f}, latent error {final['eval/latent_error']:.4f}")


if __name__ == "__main__":
    run(main)
