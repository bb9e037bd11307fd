"""tools/learning_curves.py: runs' curves at equal wall time, its block and its checks."""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import pytest

from bmi.errors import BmiError

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("learning_curves",
                                               ROOT / "tools/learning_curves.py")
lc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(lc)


def _run_folder(root: Path, name: str, num_envs: int, seconds: list[float],
                lengths: list[float]) -> Path:
    """A policy stage output: config.yaml and dvclive curves (collect + update = seconds)."""
    folder = root / name
    plots = folder / "live/plots/metrics"
    plots.mkdir(parents=True)
    (folder / "config.yaml").write_text(
        f"env:\n  num_envs: {num_envs}\npretrain:\n  num_steps_per_env: 24\n")
    columns = {"collect_s": [0.75 * s for s in seconds], "update_s": [0.25 * s for s in seconds],
               "mean_episode_length": lengths, "mean_reward": [x / 10 for x in lengths]}
    for key, values in columns.items():
        rows = "".join(f"{i}\t{v}\n" for i, v in enumerate(values))
        (plots / f"{key}.tsv").write_text(f"step\t{key}\n{rows}")
    return folder


def test_equal_wall_time_figures_by_hand(tmp_path: Path) -> None:
    # a: 1 s per iteration, 6 iterations; b: 2 s per iteration (twice the envs), 4 iterations
    a = _run_folder(tmp_path, "a", 4, [1.0] * 6, [10, 20, 30, 40, 50, float("nan")])
    b = _run_folder(tmp_path, "b", 8, [2.0] * 4, [100, 200, 300, 400])
    runs = {"a": lc.load_run(a), "b": lc.load_run(b)}
    assert runs["a"]["wall"] == [1, 2, 3, 4, 5, 6] and runs["b"]["steps"] == [192, 384, 576, 768]
    s = lc.summarise(runs, points=2, window=2)
    assert s["times_s"] == [3.0, 6.0]  # up to the shorter run's end: a's 6 s (b: 8 s)
    at3, at6, end_a = s["runs"]["a"]
    assert (at3["iterations"], at3["steps"], at3["mean_episode_length"]) == (3, 288, 25.0)
    assert at6["mean_episode_length"] == 50.0  # the NaN of the last iteration is skipped
    assert end_a["time_s"] == 6.0 and end_a["iterations"] == 6
    b3, b6, end_b = s["runs"]["b"]
    assert (b3["iterations"], b3["steps"], b3["mean_episode_length"]) == (1, 192, 100.0)
    assert (b6["iterations"], b6["mean_episode_length"], b6["mean_reward"]) == (3, 250.0, 25.0)
    assert (end_b["time_s"], end_b["mean_episode_length"]) == (8.0, 350.0)
    text = lc.render(s)
    assert "| b | episode length | 100.0 | 250.0 | 350.0 |" in text
    assert "| a | env steps (M) | 0.00 | 0.00 | 0.00 |" in text
    # up to the longer run's end (b: 8 s): a ended at 6 s, its 8 s cell is a dash
    s = lc.summarise(runs, points=2, window=2, span="longest")
    assert s["times_s"] == [4.0, 8.0]
    text = lc.render(s)
    assert "| a | episode length | 35.0 | - | 50.0 |" in text
    assert "| b | episode length | 150.0 | 350.0 | 350.0 |" in text


def test_block_rewrite_check_and_hand_edit(tmp_path: Path) -> None:
    a = _run_folder(tmp_path, "a", 4, [1.0] * 6, [10, 20, 30, 40, 50, 60])
    readme = tmp_path / "results.md"
    readme.write_text(f"# r\n\n{lc.BLOCK.begin}\nold\n{lc.BLOCK.end}\n\ntail\n")
    png = tmp_path / "curves.png"
    command = [sys.executable, "tools/learning_curves.py"]
    proc = subprocess.run([*command, f"now={a}", "--readme", str(readme), "--png", str(png),
                           "--points", "3"], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    text = readme.read_text()
    assert "old" not in text and text.endswith(f"{lc.BLOCK.end}\n\ntail\n")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert lc.main(["--check", "--readme", str(readme)]) == 0
    row = "| now | episode length | 15.0 |"
    assert row in text
    readme.write_text(text.replace(row, row.replace("15.0", "16.0")))
    assert lc.main(["--check", "--readme", str(readme)]) == 1
    assert not list(tmp_path.glob("*.tmp*"))


def test_keep_adds_a_block_run_on_the_same_time_axis(tmp_path: Path) -> None:
    a = _run_folder(tmp_path, "a", 4, [1.0] * 6, [10, 20, 30, 40, 50, 60])
    b = _run_folder(tmp_path, "b", 8, [2.0] * 4, [100, 200, 300, 400])
    readme = tmp_path / "results.md"
    readme.write_text(f"{lc.BLOCK.begin}\nold\n{lc.BLOCK.end}\n")
    common = ["--points", "2", "--window", "2", "--span", "longest", "--readme", str(readme)]
    assert lc.main([f"a={a}", f"b={b}", *common]) == 0
    before = lc.BLOCK.data(readme.read_text(), readme)
    # a new run of 7 s beside the kept b (8 s, the longest): times stay 4 and 8 s
    c = _run_folder(tmp_path, "c", 4, [1.0] * 7, [1, 2, 3, 4, 5, 6, 7])
    assert lc.main([f"c={c}", "--keep", "b", *common]) == 0
    after = lc.BLOCK.data(readme.read_text(), readme)
    assert after["times_s"] == [4.0, 8.0] and list(after["runs"]) == ["c", "b"]
    assert after["runs"]["b"] == before["runs"]["b"]
    assert "| c | episode length | 3.5 | - | 6.5 |" in readme.read_text()
    assert lc.main(["--check", "--readme", str(readme)]) == 0
    # a new run longer than the kept one would move the time axis: refused
    d = _run_folder(tmp_path, "d", 4, [1.0] * 10, list(range(10)))
    with pytest.raises(SystemExit, match=r"kept runs \(b\) were summarised at other times"):
        lc.main([f"d={d}", "--keep", "b", *common])
    with pytest.raises(SystemExit, match="b: both kept and given"):
        lc.main([f"b={b}", "--keep", "b", *common])
    with pytest.raises(SystemExit, match="other times or another window"):
        lc.main([f"c={c}", "--keep", "b", *common[:2], "--window", "3", *common[4:]])


def test_bad_runs_are_named(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="give a run as LABEL=FOLDER"):
        lc.main(["nolabel"])
    with pytest.raises(SystemExit, match=r"missing/config.yaml: cannot read num_envs"):
        lc.main([f"x={tmp_path / 'missing'}"])
    a = _run_folder(tmp_path, "a", 4, [1.0], [10])
    (a / "live/plots/metrics/update_s.tsv").unlink()
    with pytest.raises(BmiError, match="update_s.tsv: cannot read"):
        lc.main([f"x={a}"])
    assert math.isnan(lc._window_mean([float("nan")], 1, 5))


@pytest.mark.parametrize("page", ["docs/results.md", "docs/long.md"])
def test_the_committed_blocks_render_their_data(page: str) -> None:
    assert lc.main(["--check", "--readme", str(ROOT / page)]) == 0
