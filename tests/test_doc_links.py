"""Every relative link and image of the README and docs/*.md reaches a file, and every
#anchor a heading of it (GitHub's slugs)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.conftest import ROOT

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")  # links and images
_FENCE = re.compile(r"^```.*?^```", re.M | re.S)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower().replace("`", ""))
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    text = _FENCE.sub("", path.read_text())
    return {slug(line.lstrip("#")) for line in text.splitlines() if line.startswith("#")}


def test_slugs_as_github_makes_them() -> None:
    assert slug("Fine-tuning against its control, over three seeds") == (
        "fine-tuning-against-its-control-over-three-seeds")
    assert slug("What pinned PPO's learning rate, and what limits learning") == (
        "what-pinned-ppos-learning-rate-and-what-limits-learning")
    assert slug("Table 1 of the two profiles") == "table-1-of-the-two-profiles"


def broken_links(doc: Path) -> list[str]:
    """The relative links of ``doc`` (outside code fences) that reach no file or heading."""
    broken = []
    for target in _LINK.findall(_FENCE.sub("", doc.read_text())):
        if re.match(r"[a-z]+://", target) or target.startswith("mailto:"):
            continue
        file, _, anchor = target.partition("#")
        path = (doc.parent / file).resolve() if file else doc
        if not path.exists():
            broken.append(f"{target}: no such file")
        elif anchor and path.suffix == ".md" and anchor not in anchors(path):
            broken.append(f"{target}: no heading #{anchor}")
    return broken


def test_a_broken_file_or_anchor_is_named(tmp_path: Path) -> None:
    (tmp_path / "b.md").write_text("# Some heading\n")
    doc = tmp_path / "a.md"
    doc.write_text("[ok](b.md#some-heading) [x](c.md) [y](b.md#other) ![i](pic.png) "
                   "[w](https://example.org/x) [self](#top)\n# Top\n```\n[z](gone.md)\n```\n")
    assert broken_links(doc) == ["c.md: no such file", "b.md#other: no heading #other",
                                 "pic.png: no such file"]


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(doc: Path) -> None:
    assert not broken_links(doc)
