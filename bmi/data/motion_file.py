"""Reading and checking motion files in the dataset's format.

The same checks run in ``bmi data check`` and in the ``prepare`` stage. Files are
untrusted: they are loaded with ``weights_only=True`` (see ``bmi.io.load_tensors``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch

from bmi.data import format as fmt
from bmi.errors import BmiError
from bmi.io import load_tensors


@dataclass(frozen=True)
class MotionChecks:
    """Thresholds of the plausibility checks (from the ``prepare`` params section)."""

    min_base_height: float
    max_base_height: float
    quat_norm_tol: float


def _first_index(mask: torch.Tensor) -> tuple[int, ...]:
    return tuple(int(i) for i in torch.nonzero(mask)[0])


def _check_unit(v: torch.Tensor, tol: float, path: Path, what: str) -> None:
    """``v (T, S, k)`` must have unit norm within ``tol``; else ``what`` at the first frame."""
    norm = v.norm(dim=-1)
    bad = (norm - 1.0).abs() > tol
    if bad.any():
        t, s = _first_index(bad)
        raise BmiError(f"{path}: {what} at trajectory {t}, step {s}: "
                       f"norm {float(norm[t, s]):.4g}")


def validate_motion(data: object, path: Path, checks: MotionChecks) -> torch.Tensor:
    """Check a loaded object; return it as a float32 tensor ``[trajectories, steps, 52]``.

    Raises ``BmiError`` naming ``path`` and the first problem found.
    """
    if not isinstance(data, torch.Tensor):
        raise BmiError(f"{path}: expected a tensor, found {type(data).__name__}")
    if not data.is_floating_point():
        raise BmiError(f"{path}: expected a float tensor, found dtype {data.dtype}")
    if data.dim() != 3 or data.shape[-1] != fmt.RAW_DIM:
        raise BmiError(
            f"{path}: expected shape [trajectories, steps, {fmt.RAW_DIM}], "
            f"found {list(data.shape)}"
        )
    if data.shape[0] < 1 or data.shape[1] < 2:
        raise BmiError(f"{path}: needs at least 1 trajectory of 2 steps, found "
                       f"{list(data.shape)}")
    x = data.detach().to("cpu", torch.float32)
    bad = ~torch.isfinite(x)
    if bad.any():
        t, s, c = _first_index(bad)
        raise BmiError(f"{path}: non-finite value (NaN or inf) at trajectory {t}, step {s}, "
                       f"column {c} ({int(bad.sum())} in all)")
    _check_unit(x[..., fmt.BASE_QUAT], checks.quat_norm_tol, path,
                "base quaternion (columns 3:7) is not unit length")
    _check_unit(x[..., fmt.PROJECTED_GRAVITY], checks.quat_norm_tol, path,
                "projected gravity (columns 13:16) is not a unit vector")
    z = x[..., 2]
    bad = (z < checks.min_base_height) | (z > checks.max_base_height)
    if bad.any():
        t, s = _first_index(bad)
        raise BmiError(f"{path}: implausible base height {float(z[t, s]):.3f} m at trajectory "
                       f"{t}, step {s} (allowed {checks.min_base_height}.."
                       f"{checks.max_base_height} m)")
    return x


def load_motion(path: str | Path, checks: MotionChecks) -> torch.Tensor:
    """Load and check one motion file. Shape: ``(trajectories, steps, 52)``."""
    path = Path(path)
    return validate_motion(load_tensors(path, what="motion file"), path, checks)


def check_files(paths: list[Path], checks: MotionChecks) -> list[tuple[Path, str]]:
    """Check every file; return ``(path, message)`` for each bad one (empty if all good)."""
    problems = []
    for path in paths:
        try:
            load_motion(path, checks)
        except BmiError as exc:
            problems.append((path, str(exc)))
    return problems
