"""Stage report: the paper's Table 1 beside ours, reference fidelity, per-motion survival.

Table 1 rows: ``reference`` (the dataset motions replayed kinematically with their
recorded base positions, measured the same way), ``decoded_fld``, ``decoded_scae``,
``decoded_bmi`` (the decoded references that each policy's evaluation episodes tracked,
replayed kinematically: what the policy was asked to do), ``fld``, ``scae``, ``bmi``; the
paper's published values beside ours. The fidelity table puts, per motion, the
dataset's own figures (from its positions, and replayed from its 27-d states alone, the
decoded references' yardstick) beside each decoder's and each policy's. A third table
gives every motion's survival, tracking failures and tracking error per policy; a fourth
the unseen motions (``unseen.md``: motions no policy trained on), per policy and motion.
Figures: the kicking foot's and the standing foot's height over the kick episodes (the
paper's Figure 6) and the pretraining curves of both variants. ``results.md``: every table of
the run (``bmi.eval.results``), which ``tools/results_tables.py`` splices into
docs/results.md.
"""

from __future__ import annotations

from pathlib import Path

from bmi.config import EvaluateConfig, load_section
from bmi.eval.report import write_report
from bmi.stage import parser, run


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--artifacts", required=True, type=Path,
                   help="the stages' outputs (artifacts/: evaluate, pretrain, finetune, ...)")
    p.add_argument("--prepared", required=True, type=Path, help="the training motions")
    p.add_argument("--unseen", required=True, type=Path, help="the unseen motions")
    p.add_argument("--out", required=True, type=Path)
    args = p.parse_args(argv)
    cfg = load_section(EvaluateConfig, args.params, "evaluate")
    print(write_report(args.out, cfg, args.artifacts, args.prepared, args.unseen))


if __name__ == "__main__":
    run(main)
