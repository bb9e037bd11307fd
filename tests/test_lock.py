"""requirements.lock against pyproject.toml, bin/setup's torch pin and the installed set."""

from __future__ import annotations

import re
import sys
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

from tests.conftest import ROOT

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==(\S+)")
NOT_LOCKED = {"torch", "bmi", "pip"}
"""torch: installed first from bin/setup's pin; bmi: the project (editable); pip: the
installer, upgraded by bin/setup and left out of ``pip freeze``."""


def parse_lock(text: str) -> dict[str, tuple[str, list[str]]]:
    """``{canonical name: (version, sha256 hashes)}`` of a pip-compile lock with hashes."""
    pins: dict[str, tuple[str, list[str]]] = {}
    current: str | None = None
    for line in text.splitlines():
        match = _PIN.match(line)
        if match:
            current = canonicalize_name(match.group(1))
            if current in pins:
                raise ValueError(f"requirements.lock: {current} pinned twice")
            pins[current] = (match.group(2), [])
        elif current and line.strip().startswith("--hash=sha256:"):
            pins[current][1].append(line.strip().split(":", 1)[1].rstrip(" \\"))
        elif not line.startswith(" "):
            current = None
    return pins


def _requirements(*extras: str) -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(project["dependencies"])
    for extra in ("dev", *extras):
        reqs += project["optional-dependencies"][extra]
    return [Requirement(r) for r in reqs]


LOCK = parse_lock((ROOT / "requirements.lock").read_text())
GPU_LOCK = parse_lock((ROOT / "requirements-gpu.lock").read_text())
"""bin/setup installs GPU_LOCK instead of LOCK with BMI_EXTRAS=gpu."""


def test_parse_lock_by_hand() -> None:
    text = ("numpy==2.4.6 \\\n    --hash=sha256:aa \\\n    --hash=sha256:bb\n"
            "    # via bmi (pyproject.toml)\nFlufl.Lock==9.2.0 \\\n    --hash=sha256:cc\n")
    assert parse_lock(text) == {"numpy": ("2.4.6", ["aa", "bb"]),
                                "flufl-lock": ("9.2.0", ["cc"])}
    with pytest.raises(ValueError, match="numpy pinned twice"):
        parse_lock("numpy==1 \\\n    --hash=sha256:aa\nnumpy==2 \\\n    --hash=sha256:bb\n")


@pytest.mark.parametrize("lock", [LOCK, GPU_LOCK], ids=["base", "gpu"])
def test_every_locked_package_has_hashes_and_torch_is_not_locked(
        lock: dict[str, tuple[str, list[str]]]) -> None:
    assert len(lock) > 50
    for name, (_, hashes) in lock.items():
        assert hashes and all(re.fullmatch(r"[0-9a-f]{64}", h) for h in hashes), name
    assert not NOT_LOCKED & set(lock)
    # resolved with torch's CPU build: none of the CUDA wheels PyPI's torch depends on
    cuda = [n for n in lock if re.match(r"cuda-|nvidia-(cu|nccl|nvjitlink|nvtx|nvshmem)", n)]
    assert not cuda, cuda


@pytest.mark.parametrize(("lock", "file", "extras"), [
    (LOCK, "requirements.lock", ()), (GPU_LOCK, "requirements-gpu.lock", ("gpu",))],
    ids=["base", "gpu"])
def test_lock_satisfies_pyproject(lock: dict[str, tuple[str, list[str]]], file: str,
                                  extras: tuple[str, ...]) -> None:
    for req in _requirements(*extras):
        name = canonicalize_name(req.name)
        if name == "torch":
            continue
        assert name in lock, f"{file} lacks {name} (pyproject.toml: {req})"
        version = lock[name][0]
        assert req.specifier.contains(version, prereleases=True), \
            f"{file} pins {name}=={version}, outside pyproject.toml's {req}"


def test_gpu_lock_is_the_base_lock_plus_the_extra() -> None:
    """Same pins and hashes for every package of the base lock; mujoco and mujoco-warp share
    major.minor (mujoco-warp X.Y fails at import with another mujoco)."""
    for name, pin in LOCK.items():
        assert GPU_LOCK.get(name) == pin, f"requirements-gpu.lock moves {name}: {pin[0]}"
    added = set(GPU_LOCK) - set(LOCK)
    assert {"mujoco-warp", "warp-lang"} <= added
    mujoco, mjw = (Version(GPU_LOCK[n][0]) for n in ("mujoco", "mujoco-warp"))
    assert (mujoco.major, mujoco.minor) == (mjw.major, mjw.minor), (mujoco, mjw)


def test_setup_torch_pin_satisfies_pyproject() -> None:
    pin = re.search(r"BMI_TORCH_SPEC:-torch==([0-9.]+)", (ROOT / "bin/setup").read_text())
    assert pin, "bin/setup: no default torch pin"
    torch_req = next(r for r in _requirements() if r.name == "torch")
    assert torch_req.specifier.contains(Version(pin.group(1)))


@pytest.mark.skipif(Path(sys.prefix).resolve() != (ROOT / ".venv").resolve(),
                    reason="not running in bin/setup's .venv")
def test_the_venv_holds_exactly_the_lock() -> None:
    installed = {canonicalize_name(d.metadata["Name"]): d.version
                 for d in metadata.distributions()}
    lock, file = ((GPU_LOCK, "requirements-gpu.lock") if "mujoco-warp" in installed
                  else (LOCK, "requirements.lock"))  # BMI_EXTRAS=gpu
    wrong = {n: (v, installed.get(n)) for n, (v, _) in lock.items() if installed.get(n) != v}
    assert not wrong, f"installed versions differ from {file}: {wrong}"
    extra = sorted(set(installed) - set(lock) - NOT_LOCKED)
    assert not extra, f"installed but not in {file}: {extra}"
