"""The planted-bug list stays plantable: every bug's line is in the code exactly once."""

from __future__ import annotations

import json

from tests.conftest import ROOT


def test_every_planted_bug_names_one_line_of_the_current_code() -> None:
    bugs = json.loads((ROOT / "tools/planted_bugs.json").read_text())
    assert len({b["id"] for b in bugs}) == len(bugs) >= 80
    for bug in bugs:
        text = (ROOT / bug["file"]).read_text()
        assert text.count(bug["old"]) == 1, bug["id"]
        assert bug["new"] != bug["old"], bug["id"]
