"""Table 1 has one renderer: the report stage's ``table_markdown``, which the docs splice.

A small Table 1 is rendered once; the report's ``table1.md`` and the block that
``tools/report_blocks.py`` splices into a Markdown file hold that same text, and the
block's ``--check`` fails once a figure in it is edited by hand.
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from bmi.eval.tables import markdown_table, table_data, table_markdown
from tests.conftest import ROOT

_spec = importlib.util.spec_from_file_location("report_blocks", ROOT / "tools/report_blocks.py")
rb = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(rb)


def _frame() -> pd.DataFrame:
    return pd.DataFrame({"policy": ["reference", "scae"], "kick_time_pct": [35.1234, 1.0],
                         "kick_height_m": [0.32649, math.nan],
                         "kick_survival": [None, 0.875], "episodes": [10, 20]})


def test_table_data_and_its_markdown_by_hand() -> None:
    data = table_data(_frame(), "Table 1: kick and jump", "A note.")
    assert data["columns"] == ["policy", "kick_time_pct", "kick_height_m", "kick_survival",
                               "episodes"]
    assert data["rows"] == [["reference", 35.1234, 0.32649, None, 10],
                            ["scae", 1.0, None, 0.875, 20]]
    json.dumps(data, allow_nan=False)  # plain JSON: no NaN
    text = table_markdown(data)
    assert text == ("# Table 1: kick and jump\n\nA note.\n\n"
                    "| policy | kick_time_pct | kick_height_m | kick_survival | episodes |\n"
                    "|---|---|---|---|---|\n"
                    "| reference | 35.123 | 0.326 |  | 10 |\n"
                    "| scae | 1.000 |  | 0.875 | 20 |\n")
    assert markdown_table(_frame(), "Table 1: kick and jump", "A note.") == text
    assert table_markdown(data, heading=False) == text.split("\n\n", 1)[1]


def _report(tmp_path: Path) -> Path:
    report = tmp_path / "artifacts/report"
    report.mkdir(parents=True)
    data = table_data(_frame(), "Table 1: kick and jump", "A note.")
    (report / "table1.json").write_text(json.dumps(data))
    (report / "table1.md").write_text(table_markdown(data))
    return report


def _tool(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "tools/report_blocks.py"), *args],
                          capture_output=True, text=True, timeout=60)


def test_block_splices_the_report_output_and_checks_it(tmp_path: Path) -> None:
    report = _report(tmp_path)
    readme = tmp_path / "README.md"
    begin, end = rb.block("table1").begin, rb.block("table1").end
    readme.write_text(f"# Title\n\nBefore.\n\n{begin}\nold\n{end}\n\nAfter.\n")
    run = _tool("--report", str(report), "--readme", str(readme), "--commit", "abc1234",
                "--command", "bin/experiment")
    assert run.returncode == 0, run.stderr
    text = readme.read_text()
    assert text.startswith("# Title\n\nBefore.\n\n") and text.endswith("\n\nAfter.\n")
    body = (report / "table1.md").read_text().split("\n\n", 1)[1].rstrip("\n")
    head = rb.run_commits(rb.ROOT)["head"]
    assert ("From `bin/experiment` at commit `abc1234` (`artifacts/report/table1.md`), "
            f"spliced at commit `{head}`:\n\n" + body) in text  # the report's own, spliced
    saved = json.loads((tmp_path / "docs/data/readme-report-table1.json").read_text())
    assert saved["commit"] == "abc1234" and saved["data"]["rows"][1][0] == "scae"
    assert saved["spliced"] == head
    older = dict(saved)
    del older["spliced"]  # blocks spliced before the splice commit was kept render as before
    assert rb.render(older).startswith("From `bin/experiment` at commit `abc1234` "
                                       "(`artifacts/report/table1.md`):\n\n")
    assert "<!-- report table1 data: docs/data/readme-report-table1.json -->" in text
    assert _tool("--check", "--readme", str(readme)).returncode == 0
    readme.write_text(text.replace("| scae | 1.000 |", "| scae | 9.000 |"))
    check = _tool("--check", "--readme", str(readme))
    assert check.returncode == 1
    assert "report table1 block differs from its data" in check.stderr


def test_a_missing_or_foreign_report_is_one_clear_error(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="table1.json: cannot read"):
        rb.load(tmp_path, "table1", "abc", "dvc repro", "def")
    (tmp_path / "table1.json").write_text('{"rows": []}')
    with pytest.raises(SystemExit, match="not a report table"):
        rb.load(tmp_path, "table1", "abc", "dvc repro", "def")


def test_the_readme_headline_block_is_current() -> None:
    assert rb.block("table1").check(ROOT / "README.md", rb.render,
                                    "tools/report_blocks.py") == 0
