"""Check that every decimal figure in the docs' marked readings is in the data it names.

A reading starts at a line ``<!-- figures: SOURCE; SOURCE -->`` and runs to the next
heading, marker or generated block; its sources are blocks of the same file (``results``,
``results#Unseen motions`` for one of its tables, ``results#Unseen motions | mean survival
by policy`` for per-group means) or repository files (``docs/data/x.json``). Each decimal
number in the reading must be one of the sources' numbers at the reading's own rounding
(bmi/doc_figures.py). Prints one line per drifted figure; exit 1 if there is one.

    python tools/doc_figures.py                     # README.md and docs/*.md
    python tools/doc_figures.py docs/results.md     # one file
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bmi.doc_block import report_problems
from bmi.doc_figures import check_markdown, readings
from bmi.errors import BmiError

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("files", nargs="*", type=Path,
                        help="Markdown files (default: README.md and docs/*.md)")
    parser.add_argument("--root", type=Path, default=ROOT,
                        help="where the sources' file paths start (default: the repository)")
    args = parser.parse_args(argv)
    files = args.files or [args.root / "README.md", *sorted((args.root / "docs").glob("*.md"))]
    problems, checked = [], 0
    try:
        for doc in files:
            checked += len(readings(doc.read_text()))
            problems += check_markdown(doc, args.root)
    except (BmiError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return report_problems(problems,
                           f"{checked} readings in {len(files)} files: every figure is in its data")


if __name__ == "__main__":
    raise SystemExit(main())
