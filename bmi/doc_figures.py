"""Figures in the docs' prose held to the data they name.

A reading is the prose after a marker line ``<!-- figures: SOURCE; SOURCE ... -->`` up to
the next heading, the next such marker (``<!-- figures: end -->`` ends one without
starting another) or a generated block's ``begin`` marker. Each
SOURCE is either a generated block of the same Markdown file, named by its label (the
``results`` in ``<!-- results: begin ... -->``, the ``report table1`` in ``<!-- report
table1: begin ... -->``), or one table of it (``results#Unseen motions``: from the line
that starts with those words, bold or not, to the next bold caption), or a file of the
repository (JSON, Markdown or any text). A source may end in ``| column COLUMN`` (the
first Markdown table's cells of that column only) or ``| mean COLUMN by COLUMN`` (the
means of that column per value of the other: ``results#Unseen motions | mean survival by
policy`` is each policy's mean survival over the clips). Every
decimal number of the reading (``0.64``, ``52.5 %``; not integers, versions, numbers
glued to a letter such as ``4.3M``, code spans or link targets; signs are not compared)
must be one of the sources' numbers, at the reading's own rounding: ``52.5`` matches a
source's ``52.463``, ``0.4`` its ``0.425``, ``0.64`` neither ``0.6`` nor ``0.647``.

    problems = check_markdown(Path("docs/results.md"), root=Path("."))
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from decimal import ROUND_HALF_EVEN, ROUND_HALF_UP, Decimal
from pathlib import Path
from typing import Any

from bmi.errors import BmiError

MARKER = re.compile(r"^<!-- figures: (.+?) -->\s*$")
_BLOCK_BEGIN = re.compile(r"^<!-- (.+?): begin\b.*-->\s*$")
_CODE = re.compile(r"`[^`]*`")
_LINK_TARGET = re.compile(r"\]\([^)]*\)")
_NUMBER = re.compile(r"(?<![\w.])\d+\.\d+(?![\w]|\.\d)")
"""A decimal number standing alone: not part of a version (2.13.0), a word or a hash."""
_ANY_NUMBER = re.compile(r"\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


@dataclass(frozen=True)
class Reading:
    """The prose of one reading, where it starts (1-based line) and its sources."""

    line: int
    sources: tuple[str, ...]
    text: str


def readings(text: str) -> list[Reading]:
    """Every marked reading of a Markdown text, in order."""
    out: list[Reading] = []
    current: tuple[int, tuple[str, ...], list[str]] | None = None
    in_fence = False

    def close() -> None:
        if current is not None:
            out.append(Reading(current[0], current[1], "\n".join(current[2])))

    for number, line in enumerate(text.splitlines(), start=1):
        if line.startswith("```"):
            in_fence = not in_fence
            continue
        marker = MARKER.match(line)
        if marker:
            close()
            sources = tuple(s.strip() for s in marker.group(1).split(";") if s.strip())
            current = None if sources == ("end",) else (number + 1, sources, [])
            continue
        if current is not None and not in_fence and (
                line.startswith("#") or _BLOCK_BEGIN.match(line)):
            close()
            current = None
        if current is not None and not in_fence:
            current[2].append(line)
    close()
    return out


def prose_numbers(text: str) -> list[tuple[int, str]]:
    """``(line offset, number as written)`` for each decimal number of ``text`` outside code
    spans (which may run over a line break) and link targets."""
    def blank(match: re.Match[str]) -> str:
        return "\n" * match.group(0).count("\n")

    text = _LINK_TARGET.sub("]", _CODE.sub(blank, text))
    return [(text.count("\n", 0, m.start()), m.group(0)) for m in _NUMBER.finditer(text)]


def _numbers_in(value: Any) -> list[str]:
    """Every number in a JSON value, numbers inside strings included, as text."""
    if isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [repr(value)]
    if isinstance(value, str):
        return _ANY_NUMBER.findall(value)
    if isinstance(value, dict):
        return [n for k, v in value.items() for n in _ANY_NUMBER.findall(str(k)) + _numbers_in(v)]
    if isinstance(value, list):
        return [n for v in value for n in _numbers_in(v)]
    return []


def block_text(text: str, label: str) -> str | None:
    """The lines between ``<!-- LABEL: begin ... -->`` and ``<!-- LABEL: end -->``."""
    begin = re.search(rf"^<!-- {re.escape(label)}: begin\b.*-->$", text, re.M)
    end = re.search(rf"^<!-- {re.escape(label)}: end\b.*-->$", text, re.M)
    if not begin or not end or end.start() < begin.end():
        return None
    return text[begin.end():end.start()]


_MEAN = re.compile(r"^mean (.+) by (.+)$")
_COLUMN = re.compile(r"^column (.+)$")


def markdown_rows(text: str) -> list[dict[str, str]]:
    """The first Markdown table of ``text``: one dict per row, header -> cell."""
    lines = [line for line in text.splitlines() if line.startswith("|")]
    if len(lines) < 2:
        return []
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = []
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows.append(dict(zip(header, cells, strict=False)))
    return rows


def _table(text: str, columns: tuple[str, ...], where: str) -> list[dict[str, str]]:
    """``markdown_rows`` of ``text``, which must hold ``columns``."""
    rows = markdown_rows(text)
    if not rows or not all(c in rows[0] for c in columns):
        names = " and ".join(f"'{c}'" for c in columns)
        raise BmiError(f"{where}: no table with column{'s' if len(columns) > 1 else ''} "
                       f"{names}")
    return rows


def column_means(text: str, column: str, by: str, where: str) -> list[str]:
    """The mean of ``column`` per value of ``by`` over the first table of ``text``, each
    with the two ends of what the unrounded cells' mean can be (every printed cell is its
    value to within half a unit of its last digit): ``[mean, low, high]`` per group, so a
    figure computed from the data behind the table passes at its own rounding."""
    groups: dict[str, list[str]] = {}
    for row in _table(text, (column, by), where):
        cell = row[column]
        try:
            Decimal(cell)
        except ArithmeticError:
            raise BmiError(f"{where}: column '{column}' has a cell that is not a number: "
                           f"{cell!r}") from None
        groups.setdefault(row[by], []).append(cell)
    out = []
    for cells in groups.values():
        mean = sum(float(c) for c in cells) / len(cells)
        slack = sum(0.5 * 10.0 ** -(len(c.split(".")[1]) if "." in c else 0)
                    for c in cells) / len(cells)
        out += [repr(mean), repr(mean - slack), repr(mean + slack)]
    return out


def source_numbers(source: str, doc: Path, root: Path, doc_text: str | None = None
                   ) -> list[str]:
    """The numbers of one source of ``doc`` (its text ``doc_text``, read if not given): a
    block of ``doc`` or a file under ``root``."""
    doc_text = doc.read_text() if doc_text is None else doc_text
    source, _, aggregate = (part.strip() for part in source.partition("|"))
    text = source_text(source, doc, root, doc_text)
    if aggregate:
        mean, column = _MEAN.match(aggregate), _COLUMN.match(aggregate)
        where = f"{doc}: '{source}'"
        if column is not None:
            return [n for row in _table(text, (column.group(1),), where)
                    for n in _ANY_NUMBER.findall(row[column.group(1)])]
        if mean is not None:
            return column_means(text, mean.group(1), mean.group(2), where)
        raise BmiError(f"{doc}: figures source '{source} | {aggregate}': the aggregates "
                       f"are 'column COLUMN' and 'mean COLUMN by COLUMN'")
    if source.endswith(".json"):
        try:
            return _numbers_in(json.loads(text))
        except json.JSONDecodeError as exc:
            raise BmiError(f"{root / source}: not JSON ({exc})") from exc
    return _ANY_NUMBER.findall(text)


def source_text(source: str, doc: Path, root: Path, doc_text: str) -> str:
    """The text of one source: a block (or one table of it) of ``doc`` (whose text is
    ``doc_text``), or a file."""
    label, _, caption = source.partition("#")
    own = block_text(doc_text, label)
    if own is not None and caption:
        part = re.search(rf"^(?:\*\*)?{re.escape(caption)}.*?(?=^\*\*|\Z)", own, re.M | re.S)
        if part is None:
            raise BmiError(f"{doc}: figures source '{source}': block '{label}' has no "
                           f"line starting '{caption}'")
        own = part.group(0)
    if own is not None:
        return own
    path = root / source
    if not path.is_file():
        raise BmiError(f"{doc}: figures source '{source}' is neither a block of this file "
                       f"nor a file under {root}")
    return path.read_text()


def _rounded(value: str, places: int) -> set[Decimal]:
    """``value`` at ``places`` decimals, rounded half up and half even (printers differ)."""
    exact = Decimal(value)
    quantum = Decimal(1).scaleb(-places)
    return {exact.quantize(quantum, rounding=mode) for mode in (ROUND_HALF_UP, ROUND_HALF_EVEN)}


def matches(figure: str, numbers: list[str]) -> bool:
    """Whether the prose ``figure`` is one of ``numbers`` at the figure's printed rounding."""
    places = len(figure.split(".")[1])
    want = Decimal(figure)
    for number in numbers:
        try:
            if want in _rounded(number, places):
                return True
        except ArithmeticError:  # a number too large to quantize at these places
            continue
    return False


def check_markdown(doc: Path, root: Path) -> list[str]:
    """``"FILE:LINE: figure F is in none of SOURCES"`` for every drifted figure of ``doc``."""
    text = doc.read_text()
    problems = []
    for reading in readings(text):
        numbers = [n for s in reading.sources for n in source_numbers(s, doc, root, text)]
        for offset, figure in prose_numbers(reading.text):
            if not matches(figure, numbers):
                problems.append(f"{doc}:{reading.line + offset}: figure {figure} is in none "
                                f"of {'; '.join(reading.sources)}")
    return problems
