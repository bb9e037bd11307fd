"""File helpers every stage uses: atomic writes, safe tensor loading, checksums.

An output is written under a temporary name beside its final path and renamed when
complete (``os.replace`` is atomic on one file system), so a killed stage never leaves
a file that looks finished. Tensor files are untrusted input: they are loaded with
``weights_only=True`` so that a pickle can never run code.

torch is imported by the tensor functions alone: the torch-free controller of ``bmi play``
(``bmi.export.controller``) writes its files with the others.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import pickle
import shutil
import tempfile
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from bmi.errors import BmiError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    os.chmod(tmp_path, 0o666 & ~_UMASK)  # mkstemp's 0600 would outlive the rename
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        tmp_path.unlink(missing_ok=True)


@contextlib.contextmanager
def atomic_dir(path: str | Path) -> Iterator[Path]:
    """Yield a temporary directory; on success it replaces ``path`` as a whole.

    A stage that writes a directory output fills the temporary one, so an interrupted
    run leaves either the previous complete directory or nothing at ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent))
    os.chmod(tmp, 0o777 & ~_UMASK)
    try:
        yield tmp
        old = path.with_name(f".{path.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        if path.exists():
            os.replace(path, old)
        os.replace(tmp, path)
        shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def write_json(path: str | Path, data: Any) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")


def write_yaml(path: str | Path, data: Any) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(yaml.safe_dump(data, sort_keys=False))


def save_tensors(path: str | Path, data: Any) -> None:
    """``torch.save`` tensors and plain values, atomically and byte-reproducibly.

    Saving to a buffer first keeps the archive's inner name fixed ("archive"); saving to
    a path would embed the temporary file's random name, so equal data gave unequal files.
    """
    import torch

    buffer = io.BytesIO()
    torch.save(data, buffer)
    with atomic_path(path) as tmp:
        tmp.write_bytes(buffer.getvalue())


def load_tensors(path: str | Path, what: str = "file") -> Any:
    """Load a ``torch.save`` file without running any pickled code.

    Raises ``BmiError`` naming the file for a missing, empty, truncated, non-torch or
    code-carrying file.
    """
    import torch

    path = Path(path)
    if not path.is_file():
        raise BmiError(f"{path}: {what} not found")
    if path.stat().st_size == 0:
        raise BmiError(f"{path}: {what} is empty")
    try:
        with warnings.catch_warnings():  # torch warns about odd pickles before refusing them
            warnings.simplefilter("ignore", UserWarning)
            return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        raise BmiError(
            f"{path}: refused to load: the {what} holds objects other than tensors "
            f"(a pickle that could run code is never loaded): {refusal(exc)}"
        ) from None
    except Exception as exc:  # a malformed file can fail inside the unpickler in many ways
        first = first_line(exc)
        raise BmiError(f"{path}: not a readable torch file (truncated or corrupt?): {first}") \
            from None


def load_format(path: str | Path, what: str, fmt: str) -> dict[str, Any]:
    """``load_tensors`` of a file this project wrote: a mapping whose ``format`` is ``fmt``."""
    data = load_tensors(path, what=what)
    if not isinstance(data, dict) or data.get("format") != fmt:
        raise BmiError(f"{path}: not a {what} (expected format {fmt})")
    return data


def first_line(exc: BaseException, empty: str | None = None) -> str:
    """The first line of ``exc``'s message (``empty``, or its type's name, when it has none)."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else (empty or type(exc).__name__)


def refusal(exc: BaseException) -> str:
    """What a ``weights_only`` load refused (the global it met), without torch's advice
    to load the file with ``weights_only=False``."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    found = [line for line in lines if "GLOBAL" in line or "global" in line]
    return found[0] if found else "it holds a type a tensor file does not"


def malformed(path: str | Path, what: str, exc: BaseException) -> BmiError:
    """The error for a ``what`` file whose contents do not fit: its first line of ``exc``."""
    return BmiError(f"{path}: malformed {what}: {first_line(exc)}")


def sha256(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
