"""What every stage script shares: argument parsing and the user-facing error contract."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

from bmi.errors import BmiError


def run(main: Callable[[list[str] | None], None], argv: list[str] | None = None) -> None:
    """Run a stage's ``main``; a ``BmiError`` becomes one line on stderr and exit code 2."""
    try:
        main(argv)
    except BmiError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None


class Progress:
    """The progress line of an iterative stage: ``[label] it k/n  <fields>  ~Ns left``.

    The estimate extrapolates this process's own iterations (a resumed run counts from
    ``first``)."""

    def __init__(self, label: str, total: int, first: int = 0) -> None:
        self.label, self.total, self.first = label, total, first
        self.start = time.perf_counter()

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def line(self, done: int, fields: str) -> str:
        left = self.elapsed() / max(done - self.first, 1) * (self.total - done)
        return f"[{self.label}] it {done}/{self.total}  {fields}  ~{left:.0f}s left"

    def print(self, done: int, fields: str) -> None:
        print(self.line(done, fields), flush=True)


def parser(description: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--params", default="params.yaml", help="parameters file")
    return p
