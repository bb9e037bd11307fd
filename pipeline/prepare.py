"""Stage prepare: check, convert to our conventions, label and normalise every motion."""

from __future__ import annotations

from pathlib import Path

from bmi.config import PrepareConfig, load_section, to_dict
from bmi.data.prepare import prepare
from bmi.data.prepared import write_prepared
from bmi.io import atomic_dir, write_yaml
from bmi.stage import parser, run


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--dataset", required=True, type=Path, help="folder of motion files")
    p.add_argument("--retargeted", type=Path, help="the retarget stage's output folder")
    p.add_argument("--out", required=True, type=Path)
    args = p.parse_args(argv)
    cfg = load_section(PrepareConfig, args.params, "prepare")
    data = prepare(cfg, args.dataset, args.retargeted)
    with atomic_dir(args.out) as tmp:
        write_prepared(tmp, data)
        write_yaml(tmp / "params.yaml", {"prepare": to_dict(cfg)})
    print(f"prepared {len(data.motions)} motions, {len(data.frames)} frames -> {args.out}")


if __name__ == "__main__":
    run(main)
