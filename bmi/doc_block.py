"""Generated parts of Markdown files, each with the JSON it was rendered from in a file
beside it.

Used by ``tools/speed_tables.py``, ``tools/learning_curves.py``, ``tools/report_blocks.py`` and
``tools/profile_tables.py`` (no pipeline stage imports it).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from bmi.io import atomic_path


class DataBlock:
    """A generated part of a Markdown file and the JSON it was rendered from.

    The block runs from ``begin`` to ``end`` (HTML comments); its data lives in
    ``docs/data/<file>-<label>.json`` (``data_path``), which the block names in a short
    ``<!-- {label} data: ... -->`` line, so that a tool can render it anew from its own
    data and a test can check that no figure in it was edited by hand.
    """

    def __init__(self, label: str, begin: str, end: str) -> None:
        self.label, self.begin, self.end = label, begin, end
        self.marker = f"<!-- {label} data: "

    def data_path(self, path: Path) -> Path:
        """The data file of the block in the Markdown file ``path``: ``docs/data/`` of
        its folder (or the folder itself when it is ``docs/``)."""
        docs = path.parent if path.parent.name == "docs" else path.parent / "docs"
        slug = "-".join(self.label.replace("/", " ").split())
        return docs / "data" / f"{path.stem.lower()}-{slug}.json"

    def make(self, markdown: str, path: Path) -> str:
        """The whole block for the file ``path``: markers, ``markdown``, its data's name."""
        where = Path(os.path.relpath(self.data_path(path), path.parent)).as_posix()
        return f"{self.begin}\n{markdown}\n{self.marker}{where} -->\n{self.end}"

    def span(self, text: str, path: Path) -> tuple[int, int]:
        """Start and end offsets of the block in ``text`` (read from ``path``)."""
        start, end = text.find(self.begin), text.find(self.end)
        if start < 0 or end < start:
            raise SystemExit(f"{path}: no '{self.begin}' ... '{self.end}' block")
        return start, end + len(self.end)

    def data(self, text: str, path: Path) -> Any:
        """The JSON the block in ``text`` (read from ``path``) was rendered from."""
        self.span(text, path)
        source = self.data_path(path)
        try:
            return json.loads(source.read_text())
        except FileNotFoundError:
            raise SystemExit(f"{source}: the {self.label} block's data is missing (the "
                             f"block is in {path})") from None
        except json.JSONDecodeError as exc:
            raise SystemExit(f"{source}: the {self.label} block's data is not JSON "
                             f"({exc})") from None

    def save(self, path: Path, data: Any) -> None:
        """Write the data of the block in ``path`` (atomically)."""
        target = self.data_path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(target) as tmp:
            tmp.write_text(json.dumps(data, indent=1) + "\n")

    def current(self, text: str, path: Path, render: Callable[[Any], str]) -> bool:
        """Whether the block in ``text`` is ``render`` of its own data (no hand edits)."""
        start, end = self.span(text, path)
        return text[start:end] == self.make(render(self.data(text, path)), path)

    def replace(self, text: str, path: Path, block: str) -> str:
        """``text`` with the block replaced by ``block``."""
        start, end = self.span(text, path)
        return text[:start] + block + text[end:]

    def check(self, path: Path, render: Callable[[Any], str], tool: str) -> int:
        """Exit status of a tool's ``--check``: 0 if the block in ``path`` is current, else 1
        with a message naming ``tool`` to regenerate it."""
        if self.current(path.read_text(), path, render):
            return 0
        print(f"{path}: the {self.label} block differs from its data: regenerate it with "
              f"{tool}", file=sys.stderr)
        return 1

    def write(self, path: Path, markdown: str, data: Any) -> None:
        """Replace the block in ``path`` by ``markdown`` and its data file by ``data``."""
        text = path.read_text()
        block = self.replace(text, path, self.make(markdown, path))
        self.save(path, data)
        with atomic_path(path) as tmp:
            tmp.write_text(block)

    def add_arguments(self, parser: argparse.ArgumentParser, keep: bool = False) -> None:
        """A tool's ``--readme FILE`` (the file holding the block) and ``--check``; with
        ``keep``, ``--keep LABEL`` (``kept_runs``)."""
        parser.add_argument("--readme", type=Path,
                            help="a Markdown file with the block to rewrite")
        parser.add_argument("--check", action="store_true",
                            help="exit 1 unless the --readme block renders its own data")
        if keep:
            parser.add_argument("--keep", action="append", default=[], metavar="LABEL",
                                help="keep this run's figures from the --readme block (its "
                                     "folder need not exist any more); repeatable")

    def kept_runs(self, readme: Path | None, labels: list[str],
                  given: Iterable[str] = ()) -> dict[str, Any]:
        """``--keep``: the block data of ``readme`` (its ``runs`` narrowed to ``labels``),
        so that a tool can rewrite the block from new runs and runs that no longer exist.
        Empty without labels; exits naming a label the block does not hold or one that
        is also among the ``given`` runs' labels."""
        if not labels:
            return {"runs": {}}
        both = [label for label in labels if label in set(given)]
        if both:
            raise SystemExit(f"{', '.join(both)}: both kept and given")
        if readme is None:
            raise SystemExit("--keep takes its runs from the --readme block: give --readme")
        data = self.data(readme.read_text(), readme)
        missing = [label for label in labels if label not in data.get("runs", {})]
        if missing:
            raise SystemExit(f"{readme}: the {self.label} block has no run "
                             f"{', '.join(missing)} to keep (it has "
                             f"{', '.join(data.get('runs', {})) or 'none'})")
        return data | {"runs": {label: data["runs"][label] for label in labels}}

    def check_command(self, parser: argparse.ArgumentParser, args: argparse.Namespace,
                      render: Callable[[Any], str], tool: str) -> int:
        """``--check``: takes ``--readme`` and no runs (``args.runs``); ``check``'s status."""
        if args.readme is None or args.runs or getattr(args, "keep", None):
            parser.error("--check takes --readme and no runs")
        return self.check(args.readme, render, tool)

    def output(self, readme: Path | None, markdown: str, data: Any, what: str) -> int:
        """Print ``markdown`` (no ``readme``) or write the block into ``readme``, saying
        so with ``what`` (the runs it was made from); exit status 0."""
        if readme is None:
            print(markdown)
            return 0
        self.write(readme, markdown, data)
        print(f"{readme}: {self.label} block rewritten ({what})")
        return 0


def report_problems(problems: list[str], ok: str) -> int:
    """Print each problem of a docs check one per line, or ``ok`` when there is none; the
    check's exit status (1 or 0)."""
    print("\n".join(problems) if problems else ok)
    return 1 if problems else 0


def _git(root: Path, *args: str) -> str:
    out = subprocess.run(["git", *args], capture_output=True, text=True, cwd=root)
    return out.stdout.strip()


def run_commits(root: Path) -> dict[str, str]:
    """Where the committed DAG run came from: ``lock``, the last commit that changed
    ``dvc.lock``; ``run``, its parent, the code the DAG ran on (the project commits a
    run's lock alone, after the run); ``head``, the commit this is read at (short hashes;
    ``unknown`` outside a git checkout)."""
    lock = _git(root, "log", "-1", "--format=%h", "--", "dvc.lock") or "unknown"
    run = _git(root, "rev-parse", "--short", f"{lock}^") if lock != "unknown" else ""
    return {"run": run or "unknown", "lock": lock,
            "head": _git(root, "rev-parse", "--short", "HEAD") or "unknown"}
