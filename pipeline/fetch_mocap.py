"""Stage fetch_mocap: DeepMimic's humanoid3d character and clips into data/raw/, checked."""

from __future__ import annotations

import os
from pathlib import Path

from bmi.config import FetchMocapConfig, load_section
from bmi.io import atomic_dir, write_json
from bmi.retarget.fetch import SOURCE_ENV, fetch_mocap
from bmi.stage import parser, run


def fetch(cfg: FetchMocapConfig, out: Path) -> str:
    """Fill ``out``; return a line describing where the files came from."""
    if cfg.mocap == "none":
        with atomic_dir(out) as tmp:
            write_json(tmp / "manifest.json", {"mocap": "none", "files": {}})
        return f"no MoCap clips (fetch_mocap.mocap: none): empty {out}"
    files = fetch_mocap(out, cfg.upstream_ref, cfg.timeout_s)
    origin = os.environ.get(SOURCE_ENV) or f"upstream (ref {cfg.upstream_ref})"
    return f"fetched {len(files)} DeepMimic files from {origin} into {out}, all sums match"


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--out", required=True, type=Path)
    args = p.parse_args(argv)
    print(fetch(load_section(FetchMocapConfig, args.params, "fetch_mocap"), args.out))


if __name__ == "__main__":
    run(main)
