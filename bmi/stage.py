"""What every stage script shares: argument parsing and the user-facing error contract."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from bmi.errors import BmiError


def run(main: Callable[[list[str] | None], None], argv: list[str] | None = None) -> None:
    """Run a stage's ``main``; a ``BmiError`` becomes one line on stderr and exit code 2."""
    try:
        main(argv)
    except BmiError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None


def parser(description: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--params", default="params.yaml", help="parameters file")
    return p
