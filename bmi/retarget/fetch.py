"""Fetching DeepMimic's humanoid3d character and clips, pinned by SHA-256.

Sources, in order: ``BMI_MOCAP_SOURCE=<dir>`` (a local folder holding
``character_humanoid3d.txt`` and ``humanoid3d_<clip>.txt``), or the upstream repository
xbpeng/DeepMimic (``data/characters/humanoid3d.txt``, ``data/motions/``). Each file is
pinned by the SHA-256 of its parsed JSON content written canonically (sorted keys, no
spaces), not of its bytes: the upstream files end in blank lines that copies drop, and
whitespace does not change a clip. Nothing is written unless every file checks out.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path

from bmi.data.fetch import download
from bmi.errors import BmiError
from bmi.io import atomic_dir, write_json
from bmi.motion.names import DEEPMIMIC_CLIPS

SOURCE_ENV = "BMI_MOCAP_SOURCE"
UPSTREAM = "https://raw.githubusercontent.com/xbpeng/DeepMimic/{ref}/data/{path}"
CHARACTER_FILE = "character_humanoid3d.txt"

# file -> (upstream path under data/, content SHA-256)
PINNED: dict[str, tuple[str, str]] = {
    CHARACTER_FILE: ("characters/humanoid3d.txt",
                     "f9e0fd85915c4c4fdb80f8e1f922d7f017531f51fbc6ceba14f3df92bfa5240f"),
    "humanoid3d_run.txt": ("motions/humanoid3d_run.txt",
                           "52ff389da8247c8872ab57b40e33892247ff68a24cdb3bcee7f72a86821c385d"),
    "humanoid3d_jog.txt": ("motions/humanoid3d_jog.txt",
                           "be8e718c40d59b400fde2d12e45ddc2b52586ca2dba06a6042e3648dc719d793"),
    "humanoid3d_jump.txt": ("motions/humanoid3d_jump.txt",
                            "7ca3912b8f23d98bd862148c5c620d244bc96f1a808e126c302a1506388e787c"),
    "humanoid3d_kick.txt": ("motions/humanoid3d_kick.txt",
                            "76132e43d725ea4858660bd81b6937e80acd41b1696353dcef5adff7603c11fa"),
    "humanoid3d_spinkick.txt": (
        "motions/humanoid3d_spinkick.txt",
        "115172fd8d4e18c0fb11e0b6340a38dcd1cf3551c552e7b62c71141b9c01bd4d"),
    "humanoid3d_backflip.txt": (
        "motions/humanoid3d_backflip.txt",
        "0e47e16371d897d5cb1c31c7fba4f40b012f670e9442e6f240cee4e286ea97f0"),
    "humanoid3d_cartwheel.txt": (
        "motions/humanoid3d_cartwheel.txt",
        "752b99c6d9cd84e984d9bdd52e4514da468c48ee77ee90a64bdb31de329299f7"),
}
CLIPS: tuple[str, ...] = DEEPMIMIC_CLIPS  # the params' names (bmi.motion.names), pinned above


def clip_filename(clip: str) -> str:
    return f"humanoid3d_{clip}.txt"


def content_sha256(path: Path) -> str:
    """SHA-256 of a JSON file's content, written canonically."""
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise BmiError(f"{path}: not a JSON file ({exc})") from None
    return hashlib.sha256(json.dumps(doc, sort_keys=True, separators=(",", ":"))
                          .encode()).hexdigest()


def fetch_mocap(out_dir: Path, upstream_ref: str, timeout_s: float,
                source: str | None = None) -> dict[str, str]:
    """Fill ``out_dir`` with the character and the clips, each checked; return
    ``{file: content sha256}``. ``source``: a local folder (default ``$BMI_MOCAP_SOURCE``)."""
    source = source if source is not None else os.environ.get(SOURCE_ENV) or None
    with atomic_dir(out_dir) as tmp:
        for name, (upstream, digest) in PINNED.items():
            dest = tmp / name
            if source:
                src = Path(source) / name
                if not src.is_file():
                    raise BmiError(f"{SOURCE_ENV}={source}: {name} not found there")
                shutil.copyfile(src, dest)
            else:
                download(UPSTREAM.format(ref=upstream_ref, path=upstream), dest, timeout_s,
                         f"set {SOURCE_ENV}=<dir> to a local copy of the DeepMimic clips")
            got = content_sha256(dest)
            if got != digest:
                where = Path(source) / name if source else name
                raise BmiError(f"{where}: checksum mismatch: expected content sha256 {digest}, "
                               f"got {got}")
        write_json(tmp / "manifest.json", {"mocap": "deepmimic_humanoid3d",
                                            "files": {n: d for n, (_, d) in PINNED.items()}})
    return {n: d for n, (_, d) in PINNED.items()}
