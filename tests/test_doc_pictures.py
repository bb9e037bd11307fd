"""The README's pictures are the committed run's (bmi/doc_pictures.py)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from bmi.doc_pictures import Picture, check_pictures, copy_pictures, md5
from bmi.errors import BmiError
from tests.conftest import ROOT

PICS = [Picture("docs/pictures/a.png", "artifacts/report", "a.png")]


def _repo(tmp_path: Path, content: bytes = b"\x89PNG one", cached: bool = True) -> Path:
    """A repository with one report output of one picture, its lock and its cache."""
    (tmp_path / "artifacts/report").mkdir(parents=True)
    (tmp_path / "artifacts/report/a.png").write_bytes(content)
    digest = "0123456789abcdef0123456789abcdef.dir"
    (tmp_path / "dvc.lock").write_text(yaml.safe_dump({"schema": "2.0", "stages": {
        "report": {"outs": [{"path": "artifacts/report", "md5": digest}]}}}))
    if cached:
        manifest = tmp_path / ".dvc/cache/files/md5/01" / digest[2:]
        manifest.parent.mkdir(parents=True)
        manifest.write_text(json.dumps([{"relpath": "a.png",
                                         "md5": md5(tmp_path / "artifacts/report/a.png")}]))
    return tmp_path


def test_a_copy_checks_until_it_is_edited_or_the_lock_moves(tmp_path: Path) -> None:
    root = _repo(tmp_path)
    record = root / "docs/data/pics.json"
    copy_pictures(root, PICS, record, "abc1234")
    assert (root / "docs/pictures/a.png").read_bytes() == b"\x89PNG one"
    assert json.loads(record.read_text())["copied_at"] == "abc1234"
    assert check_pictures(root, record) == []
    (root / "docs/pictures/a.png").write_bytes(b"\x89PNG edited")
    (problem,) = check_pictures(root, record)
    assert problem.startswith("docs/pictures/a.png: changed since it was copied from "
                              "artifacts/report/a.png")
    (root / "docs/pictures/a.png").write_bytes(b"\x89PNG one")
    lock = yaml.safe_load((root / "dvc.lock").read_text())
    lock["stages"]["report"]["outs"][0]["md5"] = "ffff.dir"
    (root / "dvc.lock").write_text(yaml.safe_dump(lock))
    assert check_pictures(root, record) == [
        "docs/pictures/a.png: copied from artifacts/report 0123456789abcdef0123456789abcdef"
        ".dir, but dvc.lock now holds ffff.dir: copy it anew from the run"]


def test_a_record_that_is_not_the_cached_runs_file_fails(tmp_path: Path) -> None:
    root = _repo(tmp_path)
    record = root / "docs/data/pics.json"
    copy_pictures(root, PICS, record, "abc1234")
    data = json.loads(record.read_text())
    (root / "docs/pictures/a.png").write_bytes(b"\x89PNG other")  # a consistent forgery
    data["pictures"][0]["md5"] = md5(root / "docs/pictures/a.png")
    record.write_text(json.dumps(data))
    (problem,) = check_pictures(root, record)
    assert "the recorded MD5 is not artifacts/report/a.png's in the DVC cache" in problem


def test_copy_refuses_a_workspace_that_is_not_the_lock(tmp_path: Path) -> None:
    root = _repo(tmp_path)
    (root / "artifacts/report/a.png").write_bytes(b"\x89PNG newer")
    record = root / "docs/data/pics.json"
    with pytest.raises(BmiError, match="not the file dvc.lock's artifacts/report holds"):
        copy_pictures(root, PICS, record, "abc1234")
    with pytest.raises(BmiError, match="dvc.lock has no output artifacts/evaluate"):
        copy_pictures(root, [Picture("docs/x.png", "artifacts/evaluate", "x.png")], record,
                      "abc1234")
    assert not record.exists() and not (root / "docs/pictures/a.png").exists()


def test_the_committed_pictures_are_the_committed_runs_and_the_readme_shows_them() -> None:
    proc = subprocess.run([sys.executable, str(ROOT / "tools/readme_pictures.py"), "--check"],
                          capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    record = json.loads((ROOT / "docs/data/readme-pictures.json").read_text())
    readme = (ROOT / "README.md").read_text()
    results = (ROOT / "docs/results.md").read_text()
    for row in record["pictures"]:   # each shown by the README or by docs/results.md
        assert (f"]({row['docs']})" in readme
                or f"]({row['docs'].removeprefix('docs/')})" in results), row["docs"]


def test_the_readme_fits_200_lines_and_its_pictures_exist() -> None:
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 200
    pictures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", readme)
    assert len(pictures) >= 2 and all((ROOT / p).is_file() for p in pictures), pictures
