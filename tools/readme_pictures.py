"""The README's pictures: copies of the committed DAG run's figures, checked to be them.

``--copy`` copies each picture below from its stage output folder (as ``dvc.lock`` holds
it: the workspace must match the lock) to ``docs/pictures/`` and records their MD5s and
the output folders' lock hashes in ``docs/data/readme-pictures.json``; ``--check`` exits 1
unless every copy is unchanged and comes from the outputs the current ``dvc.lock`` holds
(and, where the DVC cache has those outputs' manifests, is their file) (bmi/doc_pictures.py).

    python tools/readme_pictures.py --copy     # after `dvc repro`, with its dvc.lock
    python tools/readme_pictures.py --check    # CI: no figure of another run, none edited
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from bmi.doc_block import report_problems
from bmi.doc_pictures import Picture, check_pictures, copy_pictures
from bmi.errors import BmiError

ROOT = Path(__file__).resolve().parents[1]
RECORD = "docs/data/readme-pictures.json"
PICTURES = [
    Picture("docs/pictures/kick_foot_heights.png", "artifacts/report", "kick_foot_heights.png"),
    Picture("docs/pictures/training_curves.png", "artifacts/report", "training_curves.png"),
    Picture("docs/pictures/kick_beside.png", "artifacts/evaluate/bmi/video", "kick_beside.png"),
    Picture("docs/pictures/survival.png", "artifacts/report", "survival.png"),
    Picture("docs/pictures/kick_beside_reference.png", "artifacts/report",
            "kick_beside_reference.png"),
]
"""The pictures the README and docs/results.md show, and where each comes from."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    action = parser.add_mutually_exclusive_group(required=True)
    action.add_argument("--copy", action="store_true", help="copy and record the pictures")
    action.add_argument("--check", action="store_true", help="exit 1 unless they are the run's")
    parser.add_argument("--root", type=Path, default=ROOT, help="the repository")
    args = parser.parse_args(argv)
    record = args.root / RECORD
    try:
        if args.copy:
            commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=args.root,
                                    capture_output=True, text=True).stdout.strip()
            copy_pictures(args.root, PICTURES, record, commit)
            print(f"{len(PICTURES)} pictures copied; their record: {record}")
            return 0
        problems = check_pictures(args.root, record)
    except (BmiError, OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return report_problems(problems,
                           f"{len(PICTURES)} pictures: each is its run's, as dvc.lock holds it")


if __name__ == "__main__":
    raise SystemExit(main())
