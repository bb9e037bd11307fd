"""tools/profile_tables.py: several runs' Table 1 side by side, its block and its checks."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from bmi.errors import BmiError
from tests.conftest import ROOT
from tests.test_results_tables import _artifacts

_spec = importlib.util.spec_from_file_location("profile_tables",
                                               ROOT / "tools/profile_tables.py")
pt = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pt)


def _two_runs(tmp_path: Path) -> tuple[Path, Path]:
    a = _artifacts(tmp_path / "a")
    b = _artifacts(tmp_path / "b")
    table1 = b / "report/table1.csv"
    table1.write_text(table1.read_text().replace("bmi,0.51,", "bmi,12.25,"))
    return a, b


def test_runs_side_by_side_by_hand(tmp_path: Path) -> None:
    a, b = _two_runs(tmp_path)
    data = {"runs": {"cpu": pt.load_run(a), "long": pt.load_run(b)}}
    # 600 iterations x 256 envs x 24 steps; 12 iterations of 45 + 15 s
    assert data["runs"]["cpu"]["budget"]["fld"] == {"env_steps": 3_686_400, "seconds": 720.0}
    text = pt.render(data)
    assert "`cpu`: fld 3.7M steps in 12 min, scae 3.7M steps in 12 min; `long`:" in text
    header = ("| row | kick time %: cpu | kick time %: long | kick height (m): cpu | "
              "kick height (m): long | jump time %: cpu | jump time %: long | "
              "kick time % (whole episode): cpu | kick time % (whole episode): long | "
              "survival (all motions): cpu | survival (all motions): long | "
              "paper: kick time % | paper: kick height (m) | paper: jump time % |")
    assert header in text
    # bmi: kick 0.51 / 12.25 %, no kick height, jump 17.16, whole-episode kick 0.25,
    # survival 0.538 from evaluate/bmi/metrics.json, the paper's 71.3 / 0.164 / 35.2
    assert ("| bmi | 0.5 | 12.2 | - | - | 17.2 | 17.2 | 0.2 | 0.2 | 0.54 | 0.54 | 71.3 | "
            "0.164 | 35.2 |") in text
    # the reference motions: no policy, no survival, no paper row
    assert "| reference | 35.1 | 35.1 | 0.326 | 0.326 | 32.5 | 32.5 | 35.1 | 35.1 | - | - | " \
           "- | - | - |" in text


def test_block_rewrite_check_and_hand_edit(tmp_path: Path) -> None:
    a, b = _two_runs(tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text(f"# r\n\n{pt.BLOCK.begin}\nold\n{pt.BLOCK.end}\n\ntail\n")
    proc = subprocess.run([sys.executable, "tools/profile_tables.py", f"cpu={a}", f"long={b}",
                           "--readme", str(readme)], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    text = readme.read_text()
    assert "old" not in text and text.endswith(f"{pt.BLOCK.end}\n\ntail\n")
    assert pt.main(["--check", "--readme", str(readme)]) == 0
    readme.write_text(text.replace("| bmi | 0.5 | 12.2 |", "| bmi | 0.5 | 22.2 |"))
    assert pt.main(["--check", "--readme", str(readme)]) == 1
    assert not list(tmp_path.glob("*.tmp*"))


def test_keep_takes_a_run_from_the_block(tmp_path: Path) -> None:
    a, b = _two_runs(tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text(f"{pt.BLOCK.begin}\nold\n{pt.BLOCK.end}\n")
    assert pt.main([f"cpu={a}", f"long={b}", "--readme", str(readme)]) == 0
    before = pt.BLOCK.data(readme.read_text(), readme)
    table1 = a / "report/table1.csv"
    table1.write_text(table1.read_text().replace("bmi,0.51,", "bmi,3.75,"))
    import shutil
    shutil.rmtree(b)  # the long run is gone; its figures stay
    assert pt.main([f"cpu={a}", "--keep", "long", "--readme", str(readme)]) == 0
    after = pt.BLOCK.data(readme.read_text(), readme)
    assert list(after["runs"]) == ["cpu", "long"]
    assert after["runs"]["long"] == before["runs"]["long"]
    assert after["runs"]["cpu"]["rows"]["bmi"]["kick_time_pct"] == 3.75
    assert "| bmi | 3.8 | 12.2 |" in readme.read_text()
    assert pt.main(["--check", "--readme", str(readme)]) == 0
    with pytest.raises(SystemExit, match="block has no run paper to keep .it has cpu, long."):
        pt.main([f"cpu={a}", "--keep", "paper", "--readme", str(readme)])
    with pytest.raises(SystemExit, match="cpu: both kept and given"):
        pt.main([f"cpu={a}", "--keep", "cpu", "--readme", str(readme)])
    with pytest.raises(SystemExit, match="--keep takes its runs from the --readme block"):
        pt.main([f"cpu={a}", "--keep", "long"])


def test_bad_runs_are_named(tmp_path: Path) -> None:
    a, _ = _two_runs(tmp_path)
    with pytest.raises(SystemExit, match="nolabel: give a run as LABEL=ARTIFACTS"):
        pt.main(["nolabel"])
    with pytest.raises(SystemExit, match="cpu: two runs with one label"):
        pt.main([f"cpu={a}", f"cpu={a}"])
    (a / "pretrain/scae/config.yaml").write_text("env: {}\n")
    with pytest.raises(SystemExit, match=r"pretrain/scae/config.yaml: cannot read the policy"):
        pt.load_run(a)
    with pytest.raises(BmiError, match=r"missing/report/table1.csv: cannot read"):
        pt.load_run(tmp_path / "missing")


def test_the_committed_long_block_renders_its_data() -> None:
    assert pt.main(["--check", "--readme", str(ROOT / "docs/long.md")]) == 0
