"""Stage fetch: the 13 motion files into data/raw/, SHA-256 checked (or synthetic ones)."""

from __future__ import annotations

import os
from pathlib import Path

from bmi.config import FetchConfig, load_section
from bmi.data.fetch import SOURCE_ENV, fetch_dataset
from bmi.data.synthetic import write_synthetic_dataset
from bmi.stage import parser, run


def fetch(cfg: FetchConfig, out: Path) -> str:
    """Fill ``out``; return a line describing where the files came from."""
    if cfg.dataset == "synthetic":
        s = cfg.synthetic
        write_synthetic_dataset(out, s.trajectories, s.steps, s.seed)
        return f"wrote 13 synthetic motions ({s.trajectories} x {s.steps} frames) to {out}"
    fetch_dataset(out, cfg.upstream_ref, cfg.timeout_s)
    origin = os.environ.get(SOURCE_ENV) or f"upstream (ref {cfg.upstream_ref})"
    return f"fetched 13 motion files from {origin} into {out}, all SHA-256 sums match"


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--out", required=True, type=Path)
    args = p.parse_args(argv)
    print(fetch(load_section(FetchConfig, args.params, "fetch"), args.out))


if __name__ == "__main__":
    run(main)
