"""Speed of the latent model against a plain nn.Conv1d version, measured in one run.

Prints one JSON object: training windows/s (one Adam step of the SCAE loss, beta = 1,
multi-step horizon N, ``--samples`` of its N + 1 windows per loss as the pipeline's
``train_latent.horizon_samples`` draws them) and decoded windows/s (the target state of
each window, eval mode) for ``PeriodicAutoencoder`` and for ``PlainPeriodicAutoencoder``
(FLD's layout, nn.Conv1d), both holding the same weights, in one process with the
allocator setting the pipeline uses (``bmi.perf.tune_allocator``); their ratios; and
``max_rel_diff``, the largest ``max|fast - plain| / max|plain|`` over the compared
outputs (training-mode prediction, loss, and eval-mode decoded states).

    python benchmarks/latent.py --json            # batch 256, N = 50, 11 windows
    python benchmarks/latent.py --json --check    # exit 1 unless >= 3x, >= 5x, <= 1e-4
    python benchmarks/latent.py --json --smoke    # tiny sizes (seconds): does it run
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from typing import Any

import torch

from bmi.latent.losses import multi_step_loss, sample_offsets
from bmi.latent.model import PeriodicAutoencoder
from bmi.latent.plain import PlainPeriodicAutoencoder
from bmi.perf import tune_allocator

TARGETS = {"train_speedup": 3.0, "decode_speedup": 5.0, "max_rel_diff": 1e-4}


def _rel(a: torch.Tensor, b: torch.Tensor) -> float:
    return float((a.detach() - b.detach()).abs().max() / b.detach().abs().max())


def _time_train(models: list[torch.nn.Module], groups: torch.Tensor, horizon: int,
                steps: int, samples: int) -> list[float]:
    """Median seconds of one training step of each model (after one warm-up step each),
    ``samples`` windows per loss (``sample_offsets``; 0: all N + 1), the same offsets
    for both models at each step.

    The models' steps are interleaved (A B A B ...), so that a noisy machine slows both
    alike and the ratio stays meaningful.
    """
    optimizers = [torch.optim.Adam(m.parameters(), lr=1e-4) for m in models]
    std = torch.ones(groups.shape[-1])
    times: list[list[float]] = [[] for _ in models]
    generator = torch.Generator().manual_seed(0)
    for i in range(steps + 1):
        offsets = sample_offsets(horizon, samples, generator)
        for model, optimizer, log in zip(models, optimizers, times, strict=True):
            start = time.perf_counter()
            loss = multi_step_loss(model, groups, horizon, 1.0, 1.0, std,  # type: ignore[arg-type]
                                   offsets=offsets).total
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            if i:
                log.append(time.perf_counter() - start)
    return [statistics.median(t) for t in times]


@torch.no_grad()
def _time_decode(models: list[torch.nn.Module], params: list[torch.Tensor],
                 repeats: int) -> list[float]:
    """Median seconds of one ``decode_target`` call of each model, interleaved."""
    for model in models:
        model.eval()
        model.decode_target(*params)
    times: list[list[float]] = [[] for _ in models]
    for _ in range(repeats):
        for model, log in zip(models, times, strict=True):
            start = time.perf_counter()
            model.decode_target(*params)
            log.append(time.perf_counter() - start)
    return [statistics.median(t) for t in times]


def run(batch: int, horizon: int, train_steps: int, decode_repeats: int,
        samples: int = 0) -> dict[str, Any]:
    torch.manual_seed(0)
    fast = PeriodicAutoencoder(27, 51, 8, [64, 64], [64, 64], 0.02)
    plain = PlainPeriodicAutoencoder.from_fast(fast)
    groups = torch.randn(batch, 51 + horizon, 27)
    # ---- same function: training-mode outputs and loss, then eval-mode decoding
    std = torch.ones(27)
    check = groups[: min(batch, 32), : 51 + min(horizon, 5)]
    first = check[:, :51].transpose(1, 2)
    out_f, out_p = fast(first, 4), plain(first, 4)
    diffs = {"prediction": _rel(out_f.prediction, out_p.prediction)}
    n_check = min(horizon, 5)
    diffs["loss"] = _rel(multi_step_loss(fast, check, n_check, 1.0, 1.0, std).total,
                         multi_step_loss(plain, check, n_check, 1.0, 1.0, std).total)  # type: ignore[arg-type]
    latent = [torch.rand(batch, 8), torch.rand(batch, 8) * 3, torch.rand(batch, 8),
              torch.randn(batch, 8)]
    fast.eval()
    plain.eval()
    with torch.no_grad():
        diffs["decode"] = _rel(fast.decode_target(*latent), plain.decode_target(*latent))
    # ---- speed
    decode_fast, decode_plain = _time_decode([fast, plain], latent, decode_repeats)
    fast.train()
    plain.train()
    train_fast, train_plain = _time_train([fast, plain], groups, horizon, train_steps,
                                          samples)
    result: dict[str, Any] = {
        "batch": batch, "horizon": horizon, "samples": samples,
        "threads": torch.get_num_threads(),
        "train_windows_per_s": batch / train_fast,
        "train_windows_per_s_reference": batch / train_plain,
        "decode_per_s": batch / decode_fast,
        "decode_per_s_reference": batch / decode_plain,
        "max_rel_diff": max(diffs.values()),
        "rel_diff": diffs,
    }
    result["train_speedup"] = (result["train_windows_per_s"]
                               / result["train_windows_per_s_reference"])
    result["decode_speedup"] = result["decode_per_s"] / result["decode_per_s_reference"]
    result["targets_met"] = (result["train_speedup"] >= TARGETS["train_speedup"]
                             and result["decode_speedup"] >= TARGETS["decode_speedup"]
                             and result["max_rel_diff"] <= TARGETS["max_rel_diff"])
    return result


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--horizon", type=int, default=50)
    p.add_argument("--train-steps", type=int, default=3, help="timed steps (after a warm-up)")
    p.add_argument("--decode-repeats", type=int, default=30)
    p.add_argument("--samples", type=int, default=11,
                   help="windows per loss, as train_latent.horizon_samples (0: all N + 1)")
    p.add_argument("--smoke", action="store_true",
                   help="tiny sizes (batch 16, N = 5, 3 windows, one step): does it run")
    p.add_argument("--check", action="store_true", help=f"exit 1 unless targets {TARGETS}")
    args = p.parse_args(argv)
    if args.smoke:
        args.batch, args.horizon, args.samples = 16, 5, 3
        args.train_steps, args.decode_repeats = 1, 1
    tuned = tune_allocator()  # the process-wide setting the stages use, for both models
    result = run(args.batch, args.horizon, args.train_steps, args.decode_repeats,
                 args.samples)
    result["allocator_tuned"] = tuned
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        for key, value in result.items():
            print(f"{key:32s} {value}")
    if args.check and not result["targets_met"]:
        sys.exit(1)


if __name__ == "__main__":
    main()
