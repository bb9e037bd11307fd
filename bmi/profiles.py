"""Parameter profiles as overrides of one complete default.

``bmi/default_params.yaml`` holds every key with its comment (the cpu profile);
``profiles/NAME.yaml`` holds only what differs. A profile applied is the default's text
with the profile's values put in place, so params.yaml keeps the default's comments:

- a section, or a sub-section with fixed keys (``env.termination``), merges key by key, and
  an override key the default lacks is an error naming it;
- a named mapping of sub-sections (``env.rewards``, ``finetune.runs``) merges per entry,
  and a new entry is added whole;
- any other value (a number, a string, a list, a mapping of plain values such as
  ``retarget.validate``) replaces the default's;
- a comment on an override's line replaces the default's comment of that key, and the
  profile's leading comment block replaces the default's header.

    text = apply_text(DEFAULT_PARAMS.read_text(), Path("profiles/long.yaml"))
"""

from __future__ import annotations

import dataclasses
import re
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from bmi.config import SECTIONS, load_yaml, validate_params
from bmi.errors import BmiError

DEFAULT_PARAMS = Path(__file__).with_name("default_params.yaml")
"""The complete default (the cpu profile), shipped with the package: what every profile
overrides, and the params of commands run outside a checkout."""

_KEY = re.compile(r"^( *)([A-Za-z0-9_]+):(?: (.*)|)$")


@dataclass
class _Entry:
    """One ``key: value  # comment`` line of a params file (and its continuations)."""

    path: tuple[str, ...]
    start: int                 # line index of the key
    end: int                   # one past its last line (a flow value's or a comment's)
    indent: int
    value: str                 # inline value text, "" for a block mapping
    comment: list[str]         # comment text per line, without the "# "
    column: int                # the column of its "#", or -1


def _split_comment(text: str) -> tuple[str, str | None, int]:
    """``value  # comment`` -> (value, comment, column of '#'), quotes respected."""
    quote = None
    for i, ch in enumerate(text):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or text[i - 1] == " "):
            return text[:i].rstrip(), text[i + 1:].removeprefix(" "), i
    return text.rstrip(), None, -1


def _depth(text: str) -> int:
    return sum(text.count(c) for c in "[{") - sum(text.count(c) for c in "]}")


def _entries(lines: list[str]) -> tuple[dict[tuple[str, ...], _Entry], int]:
    """Every key line by its path, and the index of the first one (the header's end)."""
    entries: dict[tuple[str, ...], _Entry] = {}
    stack: list[tuple[int, str]] = []
    first, i = len(lines), 0
    while i < len(lines):
        match = _KEY.match(lines[i])
        if not match:
            i += 1
            continue
        first = min(first, i)
        indent, key = len(match.group(1)), match.group(2)
        value, comment, col = _split_comment(match.group(3) or "")
        comments = [] if comment is None else [comment]
        column = -1 if col < 0 else len(lines[i]) - len(match.group(3) or "") + col
        start, i = i, i + 1
        depth = _depth(value)
        while depth > 0 and i < len(lines):  # a flow value over several lines
            more, _, _ = _split_comment(lines[i])
            value, depth, i = f"{value} {more.strip()}", depth + _depth(more), i + 1
        while column >= 0 and i < len(lines) and lines[i].find("#") == column \
                and not lines[i][:column].strip():  # the comment's continuation lines
            comments.append(lines[i][column + 1:].removeprefix(" "))
            i += 1
        while stack and stack[-1][0] >= indent:
            stack.pop()
        path = (*(k for _, k in stack), key)
        entries[path] = _Entry(path, start, i, indent, value, comments, column)
        if not value:
            stack.append((indent, key))
    return entries, first


def _kind(path: tuple[str, ...]) -> str:
    """How an override at ``path`` combines: "fields" (a dataclass: key by key),
    "entries" (a named mapping of dataclasses: per entry) or "value" (replaced)."""
    tp: Any = None
    for depth, key in enumerate(path):
        if depth == 0:
            tp = SECTIONS.get(key)
        elif dataclasses.is_dataclass(tp):
            tp = typing.get_type_hints(tp).get(key)
        elif typing.get_origin(tp) is dict:
            tp = typing.get_args(tp)[1]
        else:
            tp = None
        if tp is None:  # a plain value, or a key the default lacks (merge refuses it)
            return "value"
    if dataclasses.is_dataclass(tp):
        return "fields"
    if typing.get_origin(tp) is dict and dataclasses.is_dataclass(typing.get_args(tp)[1]):
        return "entries"
    return "value"


def merge(default: dict[str, Any], override: dict[str, Any], source: str,
          path: tuple[str, ...] = ()) -> dict[str, Any]:
    """``default`` with ``override`` merged in by the rules above (a new mapping)."""
    out = dict(default)
    open_names = bool(path) and _kind(path) == "entries"  # new entries allowed here
    for key, value in override.items():
        sub = (*path, str(key))
        if key not in default and not open_names:
            raise BmiError(f"{source}: unknown params key '{'.'.join(sub)}' "
                           f"(not in {DEFAULT_PARAMS.name})")
        if _kind(sub) in ("fields", "entries") and isinstance(value, dict) \
                and isinstance(default.get(key), dict):
            out[key] = merge(default[key], value, source, sub)
        else:
            out[key] = value
    return out


def _flow(value: Any) -> str:
    return yaml.safe_dump(value, default_flow_style=True, sort_keys=False,
                          width=10**6).strip().removesuffix("\n...").strip()


def _render(indent: int, key: str, value: str, comment: list[str], column: int) -> list[str]:
    head = f"{' ' * indent}{key}:" + (f" {value}" if value else "")
    if not comment:
        return [head]
    column = max(column, len(head) + 2) if column >= 0 else len(head) + 2
    lines = [f"{head:{column}s}# {comment[0]}".rstrip()]
    return lines + [f"{' ' * column}# {c}".rstrip() for c in comment[1:]]


def _overrides(text: str, source: str) -> dict[str, Any]:
    """A profile's overrides: a mapping of sections, or nothing (only comments)."""
    try:
        override = load_yaml(text)
    except yaml.YAMLError as exc:
        raise BmiError(f"{source}: not valid YAML ({exc})") from None
    if override is not None and not isinstance(override, dict):
        raise BmiError(f"{source}: must hold a mapping of sections (or only comments)")
    return override or {}


def apply_text(default_text: str, profile: Path) -> str:
    """The params file that ``profile`` (overrides) gives on ``default_text``, validated."""
    source = str(profile)
    try:
        profile_text = profile.read_text()
    except OSError as exc:
        raise BmiError(f"{source}: cannot read the profile ({exc.strerror})") from None
    override = _overrides(profile_text, source)
    default = load_yaml(default_text)
    merged = merge(default, override, source)
    lines = default_text.splitlines()
    entries, first = _entries(lines)
    own_lines = profile_text.splitlines()
    own, own_first = _entries(own_lines)
    edits: list[tuple[int, int, list[str]]] = []  # (start, end, new lines)

    def walk(over: dict[str, Any], path: tuple[str, ...]) -> None:
        for key, value in over.items():
            sub = (*path, str(key))
            entry, mine = entries.get(sub), own.get(sub)
            comment = mine.comment if mine and mine.comment else None
            if entry is None:  # a new entry of a named mapping: after its last sibling
                parent = entries[path]
                last = max(e.end for p, e in entries.items() if p[:len(path)] == path)
                new = _render(parent.indent + 2, sub[-1], _flow(_get(merged, sub)),
                              comment or [], mine.column if mine else -1)
                edits.append((last, last, new))
                continue
            if not entry.value and isinstance(value, dict) and \
                    _kind(sub) in ("fields", "entries"):
                walk(value, sub)
                if comment:
                    edits.append((entry.start, entry.start + 1, _render(
                        entry.indent, sub[-1], "", comment, entry.column)))
                continue
            new = _get(merged, sub)
            if mine and mine.value and load_yaml(mine.value) == new:
                text = mine.value  # the profile's own spelling
            else:
                text = _flow(new)
            # a replaced block mapping loses its child lines
            end = max(e.end for p, e in entries.items() if p[:len(sub)] == sub)
            column = entry.column if entry.column >= 0 or not mine else mine.column
            edits.append((entry.start, end, _render(
                entry.indent, sub[-1], text, comment or entry.comment, column)))

    walk(override, ())
    header = "\n".join(own_lines[:own_first]).rstrip().splitlines()
    if header:
        edits.append((0, first, header))
    for start, end, new in sorted(edits, key=lambda e: (e[0], e[1]), reverse=True):
        lines[start:end] = new
    text = "\n".join(lines) + "\n"
    if load_yaml(text) != merged:  # the text edit must say what the merge says
        raise BmiError(f"{source}: could not write its overrides into {DEFAULT_PARAMS.name}'s "
                       "text (a bug: please report it)")
    validate_params(merged, source)
    return text


def _get(data: dict[str, Any], path: tuple[str, ...]) -> Any:
    for key in path:
        data = data[key]
    return data


def description(profile: Path) -> str:
    """The first paragraph of ``profile``'s leading comment block, as one line.

    The paragraph ends at the first bare ``#`` line, a blank line or the first key.
    """
    words: list[str] = []
    for line in profile.read_text().splitlines():
        if not line.startswith("#") or not line.lstrip("#").strip():
            break
        words.append(line.lstrip("#").strip())
    return " ".join(words)


def profile_params(profile: Path, default: Path = DEFAULT_PARAMS) -> dict[str, Any]:
    """The params mapping that ``profile`` gives (validated)."""
    return load_yaml(apply_text(default.read_text(), profile))
