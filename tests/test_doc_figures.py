"""The figures of the docs' readings are held to their data (bmi/doc_figures.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from bmi.doc_figures import (
    check_markdown,
    column_means,
    matches,
    prose_numbers,
    readings,
    source_numbers,
)
from bmi.errors import BmiError
from tests.conftest import ROOT

DOC = """# Title

<!-- tab: begin (generated) -->
**Survival** (x):

| motion | policy | survival |
|---|---|---|
| kick | a | 0.25 |
| jump | a | 0.50 |
| kick | b | 1.00 |

**Heights**: 0.391 m, 52.463 %.
<!-- tab: end -->

<!-- figures: tab#Survival | mean survival by policy; tab#Heights -->
Policy a survives 0.38 on average, b 1.00; the foot peaks at 0.39 m,
`0.77 in code` and v2.13.0 and 4.3M steps and [a link](x0.99.md) are not figures,
the kick lasts 52.5 % ...

## Next
0.77 is outside every reading.
"""


def _doc(tmp_path: Path, text: str = DOC) -> Path:
    path = tmp_path / "doc.md"
    path.write_text(text)
    return path


def test_a_figure_matches_at_its_own_rounding() -> None:
    assert matches("52.5", ["52.463"]) and matches("0.4", ["0.425"])
    assert matches("0.64", ["0.6442857"]) and matches("1.00", ["1"])
    assert not matches("0.64", ["0.6"]) and not matches("0.64", ["0.647"])
    assert matches("0.12", ["0.125"])          # half even, as Python's format prints it
    assert matches("0.13", ["0.125"])          # half up, as a hand would
    assert not matches("0.37", ["0.644", "0.48"])


def test_prose_numbers_skip_code_versions_glued_units_and_links() -> None:
    text = "a 0.5 b `0.7\n0.8` c 2.13.0 d 4.3M e [l](f1.5.md) g 3.25.\nh 7 i 0.01"
    assert prose_numbers(text) == [(0, "0.5"), (1, "3.25"), (2, "0.01")]


def test_readings_end_at_a_heading_and_know_their_sources(tmp_path: Path) -> None:
    (reading,) = readings(DOC)
    assert reading.sources == ("tab#Survival | mean survival by policy", "tab#Heights")
    assert reading.line == 16 and "outside" not in reading.text
    text = "<!-- figures: a -->\nin 0.1\n<!-- figures: end -->\nout 0.2\n"
    (reading,) = readings(text)
    assert reading.text == "in 0.1"


def test_sources_give_block_parts_means_and_json(tmp_path: Path) -> None:
    doc = _doc(tmp_path)
    assert source_numbers("tab#Heights", doc, tmp_path) == ["0.391", "52.463"]
    means = source_numbers("tab#Survival | mean survival by policy", doc, tmp_path)
    # each policy's mean, then the ends the unrounded cells allow (half a unit each)
    assert [float(m) for m in means] == pytest.approx([0.375, 0.37, 0.38, 1.0, 0.995, 1.005])
    (tmp_path / "d.json").write_text(json.dumps({"rows": [{"x": 0.5, "y": "0.66 [0.62, 0.70]"},
                                                          True, 3]}))
    assert source_numbers("d.json", doc, tmp_path) == ["0.5", "0.66", "0.62", "0.70", "3"]
    assert source_numbers("tab#Survival | column survival", doc, tmp_path) == [
        "0.25", "0.50", "1.00"]
    assert column_means("| a | b |\n|---|---|\n| x | 1 |\n| x | 2 |", "b", "a", "w") == [
        "1.5", "1.0", "2.0"]


def test_a_mean_of_printed_cells_allows_the_mean_of_the_data_behind_them() -> None:
    # cells printed 0.00, 0.12, 0.62 (their mean 0.2467) may be 0.000, 0.125, 0.625 behind
    # the print (mean 0.25): the data allow 0.2417 to 0.2517, so 0.24 and 0.25, not 0.26
    table = "| p | s |\n|---|---|\n| a | 0.00 |\n| a | 0.12 |\n| a | 0.62 |"
    means = column_means(table, "s", "p", "w")
    assert matches("0.25", means) and matches("0.24", means)
    assert not matches("0.26", means) and not matches("0.23", means)


def test_the_example_checks_and_a_drifted_figure_is_named(tmp_path: Path) -> None:
    assert check_markdown(_doc(tmp_path), tmp_path) == []
    drifted = _doc(tmp_path, DOC.replace("peaks at 0.39 m", "peaks at 0.41 m"))
    assert check_markdown(drifted, tmp_path) == [
        f"{drifted}:16: figure 0.41 is in none of tab#Survival | mean survival by policy; "
        "tab#Heights"]


def test_bad_sources_are_one_line_each(tmp_path: Path) -> None:
    cases = {
        "nowhere.json": "figures source 'nowhere.json' is neither a block of this file nor "
                        "a file under",
        "tab#Missing": "figures source 'tab#Missing': block 'tab' has no line starting "
                       "'Missing'",
        "tab#Survival | median survival by policy": "the aggregates are 'column COLUMN' and "
                                                    "'mean COLUMN by COLUMN'",
        "tab#Survival | column height": "no table with column 'height'",
        "tab#Survival | mean height by policy": "no table with columns 'height' and 'policy'",
    }
    for source, message in cases.items():
        doc = _doc(tmp_path, DOC.replace("tab#Survival | mean survival by policy; tab#Heights",
                                         source))
        with pytest.raises(BmiError, match="^" + str(doc)) as info:
            check_markdown(doc, tmp_path)
        assert message in str(info.value), (source, str(info.value))


def test_the_committed_docs_pass_and_a_hand_edit_fails(tmp_path: Path) -> None:
    run = [sys.executable, str(ROOT / "tools/doc_figures.py")]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(run, capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.endswith("every figure is in its data\n")
    count = int(proc.stdout.split()[0])
    assert count >= 8, proc.stdout   # README, docs/results.md (6), docs/long.md
    edited = tmp_path / "docs/results.md"
    edited.parent.mkdir()
    text = (ROOT / "docs/results.md").read_text()
    assert text.count("SCAE 0.54, its control 0.55") == 1
    edited.write_text(text.replace("SCAE 0.54, its control 0.55", "SCAE 0.57, its control 0.55"))
    proc = subprocess.run([*run, str(edited), "--root", str(ROOT)], capture_output=True,
                          text=True, env=env)
    assert proc.returncode == 1
    line = text[:text.index("SCAE 0.54, its control")].count("\n") + 1
    assert proc.stdout == (f"{edited}:{line}: figure 0.57 is in none of results#Unseen motions "
                           "| mean survival by policy\n")
