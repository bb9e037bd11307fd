"""Policy checkpoints: final results and resumable intermediate ones.

A checkpoint holds rsl-rl's actor and critic state (the observation normalisers are
inside them), the optimiser state, the iteration count, the per-iteration metrics so
far, what the environment learned alongside (``TrackingEnv.learning_state``: adaptive
tolerances, the termination curriculum, the sampler's failure rates), and a fingerprint of
everything the run depends on except its length. It is written atomically and read with
``weights_only=True``.

Resuming: intermediate checkpoints live in a folder that is not a DVC output (DVC
deletes a stage's outputs before rerunning it), named ``iter_<k>.pt``. A run starts from
the newest one whose fingerprint matches and which is not past the requested number of
iterations; the environments themselves start afresh (their state is not saved).
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path
from typing import Any

from rsl_rl.algorithms import PPO

from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.io import first_line, load_format, save_tensors

FORMAT = "bmi.policy/2"
TIMINGS = ("env_steps_per_s", "collect_s", "update_s")
"""Per-iteration metrics that measure the machine, not the run: kept in the resumable
checkpoints (so a resumed run's summary covers every iteration) and in the logs, left
out of a stage's final ``policy.pt`` so that equal runs give equal bytes."""
_KEYS = ("actor_state_dict", "critic_state_dict", "optimizer_state_dict")


def fingerprint(parts: dict[str, Any]) -> str:
    """SHA-256 of a JSON-able description of a run."""
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()


def save_policy(path: Path, alg: PPO, iteration: int, history: list[dict[str, float]],
                run_fingerprint: str, meta: dict[str, Any], env_state: dict[str, Any]) -> None:
    """Write ``path`` atomically; ``iteration`` = number of completed iterations."""
    state = alg.save()
    save_tensors(path, {"format": FORMAT, **{k: state[k] for k in _KEYS},
                        "iteration": iteration, "history": history,
                        "fingerprint": run_fingerprint, "meta": meta, "env_state": env_state})


def without_timings(history: list[dict[str, float]]) -> list[dict[str, float]]:
    """``history`` without the ``TIMINGS`` of each iteration."""
    return [{k: v for k, v in row.items() if k not in TIMINGS} for row in history]


def load_policy(path: Path) -> dict[str, Any]:
    """Read and check a policy checkpoint."""
    data = load_format(path, "policy checkpoint", FORMAT)
    missing = [k for k in (*_KEYS, "iteration", "history", "fingerprint", "meta", "env_state")
               if k not in data]
    if missing:
        raise BmiError(f"{path}: malformed policy checkpoint: missing {missing[0]!r}")
    return data


def restore(alg: PPO, data: dict[str, Any], path: Path, optimizer: bool = True,
            env: TrackingEnv | None = None, sampler: bool = True) -> None:
    """Load actor, critic (and optimiser) state into ``alg``, and the learning state of
    the environment into ``env`` (its sampler's too unless ``sampler=False``)."""
    try:
        alg.load(data, {"actor": True, "critic": True, "optimizer": optimizer}, strict=True)
        if env is not None:
            env.load_learning_state(data["env_state"], sampler=sampler)
    except (RuntimeError, KeyError, ValueError, TypeError, BmiError) as exc:
        raise BmiError(f"{path}: policy does not fit this configuration: "
                       f"{first_line(exc)}") from None


def latest(folder: Path, run_fingerprint: str, max_iteration: int
           ) -> tuple[Path, dict[str, Any]] | None:
    """The newest usable intermediate checkpoint in ``folder``, if any."""
    found = []
    for path in folder.glob("iter_*.pt") if folder.is_dir() else []:
        match = re.fullmatch(r"iter_(\d+)\.pt", path.name)
        if match and int(match.group(1)) <= max_iteration:
            found.append((int(match.group(1)), path))
    for _, path in sorted(found, reverse=True):
        try:
            data = load_policy(path)
        except BmiError as exc:
            print(f"ignoring {exc}")
            continue
        if data["fingerprint"] == run_fingerprint:
            return path, data
    return None


def prune(folder: Path, keep: Path, every: int = 0) -> None:
    """Remove every intermediate checkpoint in ``folder`` but ``keep`` (and, with
    ``every`` > 0, those of the iterations that are multiples of ``every``)."""
    for path in folder.glob("iter_*.pt"):
        match = re.fullmatch(r"iter_(\d+)\.pt", path.name)
        kept = every > 0 and match is not None and int(match.group(1)) % every == 0
        if path != keep and not kept:
            path.unlink(missing_ok=True)
