"""Stage prepare: check, convert to our conventions, label and normalise every motion.

Two outputs: the training motions (``--out``) and the motions only evaluated
(``--unseen-out``: the retargeted clips with ``prepare.retargeted: unseen``, normalised
with the training motions' statistics; no motion otherwise).
"""

from __future__ import annotations

from pathlib import Path

from bmi.config import PrepareConfig, load_section
from bmi.data.prepare import prepare, split_params
from bmi.data.prepared_dataset import write_prepared
from bmi.io import atomic_dir, write_yaml
from bmi.stage import parser, run


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--dataset", required=True, type=Path, help="folder of motion files")
    p.add_argument("--retargeted", type=Path, help="the retarget stage's output folder")
    p.add_argument("--out", required=True, type=Path, help="the training motions' folder")
    p.add_argument("--unseen-out", required=True, type=Path,
                   help="the folder of the motions only evaluated")
    args = p.parse_args(argv)
    cfg = load_section(PrepareConfig, args.params, "prepare")
    splits = prepare(cfg, args.dataset, args.retargeted)
    with atomic_dir(args.out) as train, atomic_dir(args.unseen_out) as unseen:
        for folder, data in ((train, splits.train), (unseen, splits.unseen)):
            write_prepared(folder, data)
            write_yaml(folder / "params.yaml", split_params(cfg, data))
    for what, data, out in (("training", splits.train, args.out),
                            ("unseen", splits.unseen, args.unseen_out)):
        print(f"prepared {len(data.motions)} {what} motions, {len(data.frames)} frames -> {out}")


if __name__ == "__main__":
    run(main)
