"""Fetching the 13-motion MIT Humanoid dataset (FLD's), pinned by SHA-256.

Sources, in order: ``BMI_DATA_SOURCE=<dir>`` (a local folder holding the 13 files), or
the upstream repository mit-biomimetics/fld. Every file is checked against its pinned
sum; nothing is written to the output folder unless all 13 files check out.
"""

from __future__ import annotations

import os
import shutil
import urllib.error
import urllib.request
from pathlib import Path

from bmi.motion.names import DATASET_MOTIONS
from bmi.errors import BmiError
from bmi.io import atomic_dir, sha256, write_json

UPSTREAM = "https://raw.githubusercontent.com/mit-biomimetics/fld/{ref}/resources/robots/" \
    "mit_humanoid/datasets/{group}/motion_data_{motion}.pt"
SOURCE_ENV = "BMI_DATA_SOURCE"

# motion -> (upstream folder, SHA-256 of motion_data_<motion>.pt). The paper's order.
PINNED: dict[str, tuple[str, str]] = {
    "run": ("misc", "df3492ecc27889d94b0cde2c00bd2ea5a3efadc44d99ecd91e4f7434667bf1fd"),
    "jog": ("misc", "0ef00141e01e6833865b45de60d47d105e4de3bf3367fb3740294210581bce87"),
    "step_fast": ("misc", "6a4f52058cfe9fada0745052bd24411de0f5f633d8eb71660fb6f8c1f083eae5"),
    "jump": ("anomalous", "88f0651c989053eb93736a8a6646be3cfe0b50e0205c18652a9229d77158e8f4"),
    "spinkick": ("anomalous",
                 "2218adfc0b11b17ea6269909608ccaa66a6f76272fe98397d5dcca3d9cf99f65"),
    "back": ("misc", "133d9d5037979aa264e5b805fc061c3566b1ce3c70caf9d7406f98c78d7bb929"),
    "side_left": ("misc", "c6d65c7b062746538f5c5ef34eab4daea094dc536136c4a869311f47854e83ea"),
    "jog_slow": ("misc", "d1eb715ff86d785206a053496b7f9b4522b017f0f0172e0657f85deeec86af9f"),
    "side_right": ("misc", "86016470f8828662cf99c88d4a357de147304ac373c8d6d6ac292066627150a9"),
    "crossover": ("anomalous",
                  "8324db0d44023bd2a629edf352621e9ffb130317a43741e8988454afece6aef2"),
    "kick": ("anomalous", "25574f23bacb8f257092105d8af0e84f90b61c518441641cea73efad3e52ffd7"),
    "stride": ("misc", "f608fa00f551144816f0bb7147786f4fd6329f32abf1e646f5e2cd31eb454576"),
    "step": ("misc", "1e8ade7f14e930b06f6f7466e9d3ffb951962a437e1b40444f7b68db4a4d2e59"),
}
MOTIONS: tuple[str, ...] = DATASET_MOTIONS  # the params' names (bmi.motion.names); PINNED's keys


def motion_filename(motion: str) -> str:
    return f"motion_data_{motion}.pt"


def download(url: str, dest: Path, timeout_s: float,
             offline_hint: str = f"set {SOURCE_ENV}=<dir> to a local copy of the 13 motion "
                                  "files") -> None:
    """``url`` into ``dest``; a failure is one ``BmiError`` naming the URL and the hint."""
    try:
        with urllib.request.urlopen(url, timeout=timeout_s) as response, open(dest, "wb") as f:
            shutil.copyfileobj(response, f)
    except (urllib.error.URLError, TimeoutError, OSError) as exc:
        reason = getattr(exc, "reason", exc)
        raise BmiError(f"cannot download {url} ({reason}); offline? {offline_hint}") from None


def verify(path: Path, expected: str) -> None:
    """Raise ``BmiError`` if ``path``'s SHA-256 is not ``expected``."""
    got = sha256(path)
    if got != expected:
        raise BmiError(f"{path.name}: checksum mismatch: expected sha256 {expected}, got {got}")


def fetch_dataset(out_dir: Path, upstream_ref: str, timeout_s: float,
                  source: str | None = None) -> dict[str, str]:
    """Fill ``out_dir`` with the 13 verified motion files; return ``{motion: sha256}``.

    ``source`` is a local folder (default: ``$BMI_DATA_SOURCE``); without one the files
    are downloaded from upstream at git ref ``upstream_ref``.
    """
    source = source if source is not None else os.environ.get(SOURCE_ENV) or None
    with atomic_dir(out_dir) as tmp:
        for motion, (group, digest) in PINNED.items():
            dest = tmp / motion_filename(motion)
            if source:
                src = Path(source) / motion_filename(motion)
                if not src.is_file():
                    raise BmiError(f"{SOURCE_ENV}={source}: {src.name} not found there")
                shutil.copyfile(src, dest)
            else:
                url = UPSTREAM.format(ref=upstream_ref, group=group, motion=motion)
                download(url, dest, timeout_s)
            try:
                verify(dest, digest)
            except BmiError as exc:
                where = Path(source) / dest.name if source else dest.name
                raise BmiError(f"{where}: {str(exc).split(': ', 1)[1]}") from None
        # The manifest names no origin, so the output is the same whatever the source.
        write_json(tmp / "manifest.json", {
            "dataset": "fld_mit_humanoid",
            "files": {motion_filename(m): d for m, (_, d) in PINNED.items()},
        })
    return {m: d for m, (_, d) in PINNED.items()}
