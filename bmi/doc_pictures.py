"""Pictures in the docs that are copies of a committed DAG run's outputs.

A picture is a file of a stage output folder (``artifacts/report/kick_foot_heights.png``
of the ``artifacts/report`` output); ``copy_pictures`` copies each under ``docs/`` and
records, in a JSON file, its MD5 and the output folder's hash as ``dvc.lock`` holds it
(DVC's ``<md5>.dir``). ``check_pictures`` then holds the copies to the run:

- each copy's MD5 is the recorded one (no picture edited or replaced by hand);
- each recorded output hash is ``dvc.lock``'s now (the pictures come from the run the lock
  describes; a rerun needs a new copy);
- where the DVC cache holds that output's manifest, the recorded MD5 is the manifest's
  entry for the file (the copy is that run's file, not only a file someone recorded).
"""

from __future__ import annotations

import hashlib
import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from bmi.errors import BmiError
from bmi.io import atomic_path, write_json


@dataclass(frozen=True)
class Picture:
    """``docs`` (the copy, relative to the repository) of file ``name`` of stage output
    folder ``out`` (a path of ``dvc.lock``)."""

    docs: str
    out: str
    name: str


def md5(path: Path) -> str:
    return hashlib.md5(path.read_bytes()).hexdigest()


def lock_hashes(lock: Path) -> dict[str, str]:
    """Every stage output path of ``dvc.lock`` -> its MD5 (``<md5>.dir`` for a folder)."""
    data = yaml.safe_load(lock.read_text()) or {}
    return {out["path"]: out["md5"] for stage in data.get("stages", {}).values()
            for out in stage.get("outs", []) if "md5" in out}


def _manifest(cache: Path, digest: str) -> dict[str, str] | None:
    """A folder output's manifest in the DVC cache (relpath -> MD5), or None if absent."""
    path = cache / "files" / "md5" / digest[:2] / digest[2:]
    if not path.is_file():
        return None
    return {entry["relpath"]: entry["md5"] for entry in json.loads(path.read_text())}


def copy_pictures(root: Path, pictures: list[Picture], record: Path, commit: str) -> None:
    """Copy each picture from its output folder under ``root`` to its place under
    ``root``, and write ``record`` (``commit``: the commit the copy was made at). Refuses
    an output that ``dvc.lock`` does not hold as the files at hand (the workspace differs
    from the lock: ``dvc checkout`` or ``dvc repro``)."""
    hashes = lock_hashes(root / "dvc.lock")
    rows: list[dict[str, Any]] = []
    for pic in pictures:
        source = root / pic.out / pic.name
        if pic.out not in hashes:
            raise BmiError(f"dvc.lock has no output {pic.out}")
        if not source.is_file():
            raise BmiError(f"{source}: missing (run `dvc checkout {pic.out}` or the DAG)")
        listed = _manifest(root / ".dvc/cache", hashes[pic.out])
        if listed is not None and listed.get(pic.name) != md5(source):
            raise BmiError(f"{source}: not the file dvc.lock's {pic.out} holds (the "
                           f"workspace is out of date: `dvc checkout {pic.out}`)")
        target = root / pic.docs
        target.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(target) as tmp:
            shutil.copyfile(source, tmp)
        rows.append({"docs": pic.docs, "out": pic.out, "name": pic.name, "md5": md5(target),
                     "out_md5": hashes[pic.out]})
    write_json(record, {"copied_at": commit, "pictures": rows})


def check_pictures(root: Path, record: Path) -> list[str]:
    """One line per picture that is not its recorded run's (see the module docstring)."""
    data = json.loads(record.read_text())
    hashes = lock_hashes(root / "dvc.lock")
    problems = []
    for row in data["pictures"]:
        copy = root / row["docs"]
        found = md5(copy) if copy.is_file() else None
        if found is None:
            problems.append(f"{row['docs']}: missing")
        elif found != row["md5"]:
            problems.append(f"{row['docs']}: changed since it was copied from {row['out']}/"
                            f"{row['name']} (MD5 {found}, recorded {row['md5']})")
        if hashes.get(row["out"]) != row["out_md5"]:
            problems.append(f"{row['docs']}: copied from {row['out']} {row['out_md5']}, but "
                            f"dvc.lock now holds {hashes.get(row['out'], 'no such output')}: "
                            f"copy it anew from the run")
            continue
        listed = _manifest(root / ".dvc/cache", row["out_md5"])
        if listed is not None and listed.get(row["name"]) != row["md5"]:
            problems.append(f"{row['docs']}: the recorded MD5 is not {row['out']}/"
                            f"{row['name']}'s in the DVC cache ({listed.get(row['name'])})")
    return problems
