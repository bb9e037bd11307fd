"""How far the decoder's batch-norm running statistics alone move its decodings.

Train-mode forward passes of the decoder (as BMI's official update runs it) on minibatches
drawn from some motions' latent samples, with no weight update; after each number of
passes, the decodings' distance from the original decoder's, on every motion
(bmi/eval/batch_norm_drift.py; the mechanism of docs/results.md, "Fine-tuning against its
control, over three seeds"). A fine-tuning run of K outer iterations with M2 decoder
minibatches each makes K x M2 such passes (the cpu profile: 50 x 2 = 100).

    python tools/batch_norm_drift.py --model artifacts/train_latent/scae/model.pt \\
        --buffer artifacts/build_buffer/scae/buffer.pt --source kick --source all \\
        --passes 1,10,100 [--batch 1024] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from bmi.errors import BmiError
from bmi.markdown import table

SHOWN = ("kick", "jump", "spinkick", "run")
"""The motions the table shows beside all of them (the JSON has every motion)."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", type=Path, required=True, help="a latent model.pt")
    parser.add_argument("--buffer", type=Path, required=True, help="its latent buffer.pt")
    parser.add_argument("--source", action="append", required=True,
                        help="motions the minibatches come from, comma-separated, or 'all' "
                             "(repeatable: one set of rows each)")
    parser.add_argument("--passes", default="1,10,100", help="ascending pass counts")
    parser.add_argument("--batch", type=int, default=1024, help="rows per minibatch")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args(argv)
    import torch

    from bmi.eval.batch_norm_drift import batch_norm_drift
    from bmi.latent.buffer import LatentBuffer
    from bmi.latent.checkpoint import load_latent_model

    torch.set_num_threads(1)
    try:
        passes = [int(p) for p in args.passes.split(",")]
        checkpoint = load_latent_model(args.model)
        buffer = LatentBuffer.load(args.buffer)
        rows = [row for source in args.source
                for row in batch_norm_drift(checkpoint, buffer, source.split(","), passes,
                                            args.batch)]
    except (BmiError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    shown = [m for m in SHOWN if f"{m}/motion" in rows[0]]
    header = ["minibatches from", "passes", "all motions: motion", "all motions: latent",
              *(f"{m}: motion" for m in shown)]
    print(table(header, [[str(r["source"]), str(r["passes"]), f"{r['all/motion']:.3f}",
                          f"{r['all/latent']:.4f}", *(f"{r[f'{m}/motion']:.3f}" for m in shown)]
                         for r in rows]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
