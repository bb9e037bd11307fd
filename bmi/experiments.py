"""Sweeps as DVC experiments: arms of params overrides, queued over seeds, and the table
of their results read back from ``dvc exp show --json``.

A sweep file (YAML) names the stage (or stages) to reproduce, overrides shared by every
arm, the seed key, and the arms, each a list of overrides in ``dvc exp run -S`` syntax
(``key=value``; ``+key=value`` adds a key that params.yaml lacks); ``columns`` (optional,
default ``pretrain``) names the table's columns, one of ``COLUMN_SETS``; ``groups``
(optional) holds named override lists that arms splice in as YAML aliases
(``arms: {jump_flight: [*jump_alone, *flight]}``)::

    target: evaluate@scae                # or a list: [evaluate@bmi, evaluate@control]
    seed_key: pretrain.seed
    set: [pretrain.iterations=300]
    columns: pretrain
    arms:
      base: []
      residual: [env.action_offset=reference]

Each (arm, seed) is one experiment named ``<arm>-s<seed>``
(``queue_commands``); ``collect`` reads every experiment of that form from
``dvc exp show --json`` and ``aggregate`` gives each arm's mean, min and max over its
seeds of the ``COLUMNS`` figures.
"""

from __future__ import annotations

import copy
import json
import math
import re
import statistics
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from bmi.config import load_yaml
from bmi.errors import BmiError

NAME = re.compile(r"(?P<arm>[A-Za-z0-9_.]+)-s(?P<seed>\d+)")
"""An experiment of a sweep: ``<arm>-s<seed>``."""


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file (see the module docstring)."""

    target: tuple[str, ...]
    seed_key: str
    common: tuple[str, ...]
    arms: dict[str, tuple[str, ...]]
    columns: str = "pretrain"


def load_sweep(path: Path) -> Sweep:
    """Read and check a sweep file; a malformed one is one ``BmiError`` naming it."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise BmiError(f"{path}: cannot read the sweep file ({exc})") from None
    if not isinstance(data, dict) or not ({"target", "seed_key", "set", "arms"} <= set(data)
                                          <= {"target", "seed_key", "set", "arms", "columns",
                                              "groups"}):
        raise BmiError(f"{path}: a sweep file holds target, seed_key, set and arms (and "
                       "optionally columns and groups), nothing else")
    columns = str(data.get("columns", "pretrain"))
    if columns not in COLUMN_SETS:
        raise BmiError(f"{path}: columns {columns!r} is none of {', '.join(COLUMN_SETS)}")
    target = data["target"]
    targets = tuple(target) if isinstance(target, list) else (target,)
    if not targets or not all(isinstance(t, str) and t for t in targets):
        raise BmiError(f"{path}: 'target' must be a stage or a list of stages")
    arms = data["arms"]
    if not isinstance(arms, dict) or not arms:
        raise BmiError(f"{path}: 'arms' must map arm names to lists of overrides")
    arms = {name: _flatten(overrides) for name, overrides in arms.items()}
    for name, overrides in arms.items():
        if not re.fullmatch(r"[A-Za-z0-9_.]+", str(name)):
            raise BmiError(f"{path}: arm name {name!r} may hold letters, digits, '_' and "
                           "'.' only")
        if not isinstance(overrides, list) or not all(
                isinstance(o, str) and ("=" in o or o.startswith("~")) for o in overrides):
            raise BmiError(f"{path}: arm {name!r} must be a list of key=value (or ~key) "
                           "overrides")
    return Sweep(targets, str(data["seed_key"]), tuple(data["set"] or ()),
                 {str(k): tuple(v) for k, v in arms.items()}, columns)


def _flatten(overrides: Any) -> Any:
    """An arm's overrides with its groups (lists in the list: YAML aliases of ``groups``
    entries) spliced in; anything but a list is returned as it is, to be refused."""
    if not isinstance(overrides, list):
        return overrides
    out: list[Any] = []
    for item in overrides:
        out.extend(item if isinstance(item, list) else [item])
    return out


def _override_key(override: str) -> str:
    return override.split("=", 1)[0].lstrip("+~")


def merge_overrides(common: tuple[str, ...], arm: tuple[str, ...]) -> list[str]:
    """``common`` then ``arm``, an arm's override replacing a common one of the same key."""
    mine = {_override_key(o) for o in arm}
    return [o for o in common if _override_key(o) not in mine] + list(arm)


def apply_overrides(params: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """A copy of ``params`` with ``dvc exp run -S`` overrides applied as DVC (Hydra) applies
    them: ``key=value`` replaces a key that exists, ``+key=value`` adds one that does not,
    ``++key=value`` sets either way, ``~key`` removes one; values are YAML.

    A key that the override's form does not allow is one ``BmiError`` with DVC's reason, so a
    sweep is refused here, not half-way through its queue."""
    out = copy.deepcopy(params)
    for override in overrides:
        key, sep, raw = override.partition("=")
        mode = "++" if key.startswith("++") else key[0] if key[:1] in "+~" else ""
        path = key[len(mode):].split(".")
        node: Any = out
        for i, part in enumerate(path[:-1]):
            if not isinstance(node, dict) or part not in node:
                raise BmiError(f"override {override!r}: no key "
                               f"'{'.'.join(path[:i + 1])}' in params")
            node = node[part]
        leaf = path[-1]
        if not isinstance(node, dict):
            raise BmiError(f"override {override!r}: '{'.'.join(path[:-1])}' is no mapping")
        if mode == "~":
            if leaf not in node:
                raise BmiError(f"override {override!r}: no key '{key[1:]}' to remove")
            del node[leaf]
            continue
        if not sep:
            raise BmiError(f"override {override!r} is not key=value")
        if mode == "" and leaf not in node:
            raise BmiError(f"override {override!r}: no key '{key}' in params; "
                           f"add it with '+{key}=...'")
        if mode == "+" and leaf in node:
            raise BmiError(f"override {override!r}: key '{key[1:]}' is already in params; "
                           f"set it with '{key[1:]}=...'")
        try:
            value = load_yaml(raw) if raw else ""
        except yaml.YAMLError as exc:
            raise BmiError(f"override {override!r}: its value is not YAML ({exc})") from None
        if mode == "" and isinstance(value, dict) and isinstance(node[leaf], dict):
            value = _merge_struct(node[leaf], value, key, override)
        node[leaf] = value
    return out


def _merge_struct(old: dict[str, Any], new: dict[str, Any], key: str,
                  override: str) -> dict[str, Any]:
    """A mapping set over a mapping merges into it and may not add keys (Hydra's struct
    mode): ``motion_weights={kick: 1}`` over ``motion_weights: {}`` is refused."""
    out = dict(old)
    for k, v in new.items():
        if k not in old:
            raise BmiError(f"override {override!r}: key '{key}.{k}' is not in params; add "
                           f"it with '+{key}.{k}=...'")
        out[k] = (_merge_struct(old[k], v, f"{key}.{k}", override)
                  if isinstance(v, dict) and isinstance(old[k], dict) else v)
    return out


def check_sweep(sweep: Sweep, params: dict[str, Any],
                validate: Callable[[dict[str, Any]], object]) -> None:
    """Every arm's overrides (the common ones, its own and a seed) apply to ``params`` and
    give params that ``validate`` accepts (``bmi.config.validate_params``: this module sits
    below the config); the first arm that does not is one ``BmiError`` naming it."""
    for arm, own in sweep.arms.items():
        overrides = [*merge_overrides(sweep.common, own), f"{sweep.seed_key}=0"]
        try:
            validate(apply_overrides(params, overrides))
        except BmiError as exc:
            raise BmiError(f"arm {arm!r}: {exc}") from None


def arm_params(sweep: Sweep, arm: str, params: dict[str, Any], seed: int = 0,
               extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """The params one arm's experiment of ``seed`` runs with (``params`` with the common
    overrides, the arm's and the seed's), then ``extra`` overrides on top (an extra
    override replacing one of the same key), to run that arm outside DVC."""
    if arm not in sweep.arms:
        raise BmiError(f"no arm {arm!r} in the sweep; its arms: {', '.join(sweep.arms)}")
    overrides = [*merge_overrides(sweep.common, sweep.arms[arm]), f"{sweep.seed_key}={seed}"]
    return apply_overrides(params, merge_overrides(tuple(overrides), extra))


def queue_commands(sweep: Sweep, seeds: list[int],
                   arms: list[str] | None = None) -> list[list[str]]:
    """``dvc exp run --queue`` argument lists, every arm's seed 0 first, then seed 1, ..."""
    chosen = arms or list(sweep.arms)
    unknown = [a for a in chosen if a not in sweep.arms]
    if unknown:
        raise BmiError(f"no arm {unknown[0]!r} in the sweep; its arms: {', '.join(sweep.arms)}")
    commands = []
    for seed in seeds:
        for arm in chosen:
            sets = [*merge_overrides(sweep.common, sweep.arms[arm]), f"{sweep.seed_key}={seed}"]
            commands.append(["dvc", "exp", "run", "--queue", *sweep.target, "-n",
                             f"{arm}-s{seed}", *(x for s in sets for x in ("-S", s))])
    return commands


def uncached_outputs(lock: dict[str, Any], cache: Path) -> list[str]:
    """The outputs a ``dvc.lock`` (parsed) names whose content is not in the DVC cache
    folder ``cache`` (its ``files/md5/<2>/<rest>`` layout; a folder output needs its
    ``.dir`` listing and every file of it), as ``"<stage>: <path>"`` in the lock's order.

    A queued experiment starts from the lock of its commit: a stage whose inputs are
    unchanged but whose recorded outputs are not in the cache runs again in every
    experiment, and an experiment whose lock names a folder output holding one of
    dvc.yaml's plots, absent from the cache, fails as DVC records it (``failed to load
    directory``) after all its stages ran."""

    def cached(md5: str) -> bool:
        path = cache / "files" / "md5" / md5[:2] / md5[2:]
        if not path.is_file():
            return False
        if not md5.endswith(".dir"):
            return True
        try:
            entries = json.loads(path.read_text())
        except (OSError, ValueError):
            return False
        return all(isinstance(e, dict) and "md5" in e and cached(str(e["md5"]))
                   for e in entries)

    missing = []
    for stage, entry in (lock.get("stages") or {}).items():
        for out in entry.get("outs") or []:
            md5 = out.get("md5")
            if isinstance(md5, str) and md5 and not cached(md5):
                missing.append(f"{stage}: {out.get('path')}")
    return missing


def check_cached(lock_path: Path, cache: Path) -> None:
    """One ``BmiError`` unless every output of ``lock_path`` is in ``cache``
    (``uncached_outputs``); no lock at all passes (nothing ran yet: every stage runs)."""
    if not lock_path.is_file():
        return
    try:
        lock = yaml.safe_load(lock_path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise BmiError(f"{lock_path}: cannot read it ({exc})") from None
    missing = uncached_outputs(lock, cache)
    if missing:
        stages = sorted({m.split(":")[0] for m in missing})
        raise BmiError(
            f"{len(missing)} outputs that {lock_path} records are not in the DVC cache "
            f"{cache} (stages {', '.join(stages)}): each experiment would rerun those "
            "stages, and DVC could not record one whose lock names a plot's folder it "
            "cannot read; run `dvc repro` (or `dvc pull`) first, then queue the sweep")


# ------------------------------------------------------------------ reading the results
PRETRAIN = "artifacts/pretrain/scae/summary.json"
EVALUATE = "artifacts/evaluate/scae/metrics.json"
COLUMNS: dict[str, tuple[str, str, str]] = {
    "episode length, it 100": (PRETRAIN, "episode_length_at.100", "1"),
    "episode length, it 300": (PRETRAIN, "episode_length_at.300", "1"),
    "episode length, it 700": (PRETRAIN, "episode_length_at.700", "1"),
    "rate, median": (PRETRAIN, "learning_rate_median", "e"),
    "KL per update, median": (PRETRAIN, "kl_update_median", "3"),
    "action std, last": (PRETRAIN, "action_std_last", "2"),
    "survival, 13 motions": (EVALUATE, "mean.survival_rate", "2"),
    "kick % (episode)": (EVALUATE, "table1.kick_time_episode_pct", "2"),
    "decoded kick %": (EVALUATE, "table1_decoded.kick_time_pct", "1"),
    "jump % (episode)": (EVALUATE, "table1.jump_time_episode_pct", "2"),
    "decoded jump %": (EVALUATE, "table1_decoded.jump_time_pct", "1"),
    "kick survival": (EVALUATE, "table1.kick_survival", "2"),
    "jump survival": (EVALUATE, "table1.jump_survival", "2"),
    "joint RMSE vs reference (rad)": (EVALUATE, "mean.ref_joint_rmse", "3"),
}
"""Column -> (metrics file, dotted key, format: decimals or ``e``)."""


def _finetune_columns() -> dict[str, tuple[str, str, str]]:
    """The fine-tuning sweeps' columns: the start policy, BMI on its own and on SCAE's
    references and the control, each on Table 1's kick and jump, then BMI's decoder."""
    out: dict[str, tuple[str, str, str]] = {}
    for policy in ("scae", "bmi", "bmi_scae_refs", "control"):
        metrics = f"artifacts/evaluate/{policy}/metrics.json"
        out |= {f"{policy} kick % (episode)": (metrics, "table1.kick_time_episode_pct", "2"),
                f"{policy} kick height (m)": (metrics, "table1.kick_height", "3"),
                f"{policy} kick survival": (metrics, "table1.kick_survival", "2"),
                f"{policy} jump % (episode)": (metrics, "table1.jump_time_episode_pct", "2"),
                f"{policy} jump survival": (metrics, "table1.jump_survival", "2")}
    bmi, summary = "artifacts/evaluate/bmi/metrics.json", "artifacts/finetune/bmi/summary.json"
    control = "artifacts/finetune/control/summary.json"
    scae = "artifacts/evaluate/scae/metrics.json"
    out |= {"decoded_scae kick height (m)": (scae, "table1_decoded.kick_height", "3"),
            "decoded_bmi kick %": (bmi, "table1_decoded.kick_time_pct", "1"),
            "decoded_bmi kick height (m)": (bmi, "table1_decoded.kick_height", "3"),
            "decoded_bmi jump %": (bmi, "table1_decoded.jump_time_pct", "1"),
            "decoded kicking-foot peak at 50 (m)": (summary, "drift_at.50.kick_foot_peak", "3"),
            "bmi training episode length, last": (summary, "mean_episode_length_last", "0"),
            "control training episode length, last": (control, "mean_episode_length_last",
                                                      "0"),
            "decoder loss, first": (summary, "decoder_motion_loss_first", "2"),
            "decoder loss, last": (summary, "decoder_motion_loss_last", "2"),
            **{f"decoder {group} loss, {end}": (summary, f"decoder_motion_by_group_{end}.{group}",
                                                "2")
               for group in ("ang_vel", "leg_joints") for end in ("first", "last")},
            "decoder drift (motion)": (summary, "motion_distance", "2"),
            "decoder drift (latent)": (summary, "latent_distance", "3")}
    out |= {f"drift at {k} (motion)": (summary, f"drift_at.{k}.motion_distance", "2")
            for k in (10, 20, 30, 40, 50)}  # finetune.drift_interval outer iterations
    return out


_ABLATION_ONLY: dict[str, tuple[str, str, str]] = {
    "kick height (m)": (EVALUATE, "table1.kick_height", "3"),
    "kicking-foot peak (m)": (EVALUATE, "motions.kick.kick_foot_peak", "3"),
    "reward per step, last": (PRETRAIN, "mean_step_reward_last", "3"),
    "episode length, last": (PRETRAIN, "mean_episode_length_last", "0")}
ABLATION: dict[str, tuple[str, str, str]] = {
    name: (COLUMNS | _ABLATION_ONLY)[name] for name in (
        "kick % (episode)", "decoded kick %", "kick height (m)", "kicking-foot peak (m)",
        "kick survival", "jump % (episode)", "jump survival", "survival, 13 motions",
        "joint RMSE vs reference (rad)", "reward per step, last", "episode length, last")}
"""The policy ablation's columns: what one short pretraining makes of the kick and the
jump, of every motion's survival, and its last iteration's reward and episode length."""

_FLIGHT_ONLY: dict[str, tuple[str, str, str]] = {
    "action std, median": (PRETRAIN, "action_std_median", "2"),
    "spin kick % (episode)": (EVALUATE, "motions.spinkick.kick_time_episode_pct", "2"),
    "decoded spin kick %": (EVALUATE, "decoded.spinkick.kick_time_pct", "1"),
    "spin kick survival": (EVALUATE, "motions.spinkick.survival_rate", "2")}
FLIGHT: dict[str, tuple[str, str, str]] = {
    name: (COLUMNS | _FLIGHT_ONLY)[name] for name in (
        "episode length, it 100", "episode length, it 700", "KL per update, median",
        "action std, median", "action std, last", "kick % (episode)", "decoded kick %",
        "kick survival", "jump % (episode)", "decoded jump %", "jump survival",
        "spin kick % (episode)", "decoded spin kick %", "spin kick survival",
        "survival, 13 motions")}
"""The flight and turning screen's columns: how fast the episodes lengthen, PPO's KL and
the action std (medians over the run), then the kick, the jump and the spin kick over
whole episodes beside their decoded references', each with its survival, and the 13
motions' survival."""

LATENT_METRICS = "artifacts/train_latent/scae/metrics.json"
LATENT: dict[str, tuple[str, str, str]] = {
    "decoded jump time / dataset's": (LATENT_METRICS, "decoded_jump_time_ratio", "2"),
    "decoded kick time / dataset's": (LATENT_METRICS, "decoded_kick_time_ratio", "2"),
    "decoded kick height / dataset's": (LATENT_METRICS, "decoded_kick_height_ratio", "2"),
    "motion error": (LATENT_METRICS, "motion_error", "3"),
    "latent error": (LATENT_METRICS, "latent_error", "3")}
"""The latent schedule's columns: what SCAE's decoded references keep of the dataset's
jump and kick (whole 20 s references, replayed kinematically) and its errors (its
training time is in the stage's log, not in its outputs, which stay byte for byte)."""

COLUMN_SETS: dict[str, dict[str, tuple[str, str, str]]] = {
    "pretrain": COLUMNS, "finetune": _finetune_columns(), "ablation": ABLATION,
    "flight": FLIGHT, "latent": LATENT}
"""A sweep's ``columns`` -> its table's columns."""


def _get(data: dict[str, Any], dotted: str) -> float | None:
    for part in dotted.split("."):
        if not isinstance(data, dict) or part not in data:
            return None
        data = data[part]
    return float(data) if isinstance(data, int | float) and not isinstance(data, bool) \
        else None


def _finished(show: list[dict[str, Any]]) -> Iterator[tuple[str, dict[str, Any],
                                                          re.Match[str]]]:
    """``(baseline commit, rev entry, name match)`` of every finished ``<arm>-s<seed>``
    experiment of a ``dvc exp show --json`` listing, in its order."""
    for commit in show:
        for exp in commit.get("experiments") or []:
            if ((exp.get("executor") or {}).get("state") or "success") != "success":
                continue
            for rev in exp.get("revs") or []:
                match = NAME.fullmatch(str(rev.get("name") or ""))
                if match is None or (rev.get("data") or {}).get("status",
                                                               "Success") != "Success":
                    continue
                yield str(commit.get("rev") or ""), rev, match


def collect(show: list[dict[str, Any]], columns: dict[str, tuple[str, str, str]] = COLUMNS
            ) -> dict[str, dict[int, dict[str, float | None]]]:
    """Arm -> seed -> column -> value (``columns``) of every finished ``<arm>-s<seed>``
    experiment in a ``dvc exp show --json`` listing (any baseline commit; queued, running
    and failed ones are left out; a name seen twice keeps the newest, which ``dvc exp
    show`` lists first)."""
    out: dict[str, dict[int, dict[str, float | None]]] = {}
    for _, rev, match in _finished(show):
        metrics = (rev.get("data") or {}).get("metrics") or {}
        values = {col: _get((metrics.get(path) or {}).get("data") or {}, key)
                  for col, (path, key, _) in columns.items()}
        out.setdefault(match["arm"], {}).setdefault(int(match["seed"]), values)
    return out


def experiment_revs(show: list[dict[str, Any]]) -> dict[str, dict[int, dict[str, str]]]:
    """Arm -> seed -> ``{"experiment": its commit, "baseline": the commit it ran on}``, for
    the experiments ``collect`` keeps."""
    out: dict[str, dict[int, dict[str, str]]] = {}
    for baseline, rev, match in _finished(show):
        out.setdefault(match["arm"], {}).setdefault(
            int(match["seed"]), {"experiment": str(rev.get("rev") or ""), "baseline": baseline})
    return out


def saved_results(data: dict[str, Any], source: str
                  ) -> dict[str, dict[int, dict[str, float | None]]]:
    """The ``results`` of a file written by ``tools/experiments.py table --save`` (seeds
    are JSON strings there); a malformed one is one ``BmiError`` naming ``source``."""
    try:
        return {arm: {int(seed): {col: (None if v is None else float(v))
                                  for col, v in values.items()}
                      for seed, values in seeds.items()}
                for arm, seeds in data["results"].items()}
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise BmiError(f"{source}: not a saved sweep table ({exc!r})") from None


def aggregate(values: list[float | None]) -> tuple[float, float, float] | None:
    """(mean, min, max) of the defined values; None when none is."""
    defined = [v for v in values if v is not None and math.isfinite(v)]
    if not defined:
        return None
    return statistics.fmean(defined), min(defined), max(defined)


def cell(stats: tuple[float, float, float] | None, fmt: str) -> str:
    """``mean [min, max]`` in the column's format; a dash for no value."""
    if stats is None:
        return "-"
    f = (lambda v: f"{v:.1e}") if fmt == "e" else (lambda v: f"{v:.{int(fmt)}f}")
    mean, low, high = stats
    return f(mean) if low == high else f"{f(mean)} [{f(low)}, {f(high)}]"


def only_columns(columns: dict[str, tuple[str, str, str]],
                 texts: list[str]) -> dict[str, tuple[str, str, str]]:
    """The ``columns`` whose name contains any of ``texts`` (all of them if none), in their
    order; an error names a text that matches no column."""
    if not texts:
        return columns
    for text in texts:
        if not any(text in name for name in columns):
            raise BmiError(f"no column contains {text!r}; the columns: {', '.join(columns)}")
    return {name: spec for name, spec in columns.items() if any(t in name for t in texts)}


def table_rows(results: dict[str, dict[int, dict[str, float | None]]],
               arms: list[str], columns: dict[str, tuple[str, str, str]] = COLUMNS
               ) -> list[list[str]]:
    """One Markdown row per arm with results, in ``arms`` order: arm, seeds, the columns."""
    rows = []
    for arm in arms:
        seeds = results.get(arm)
        if not seeds:
            continue
        row = [f"`{arm}`", ", ".join(str(s) for s in sorted(seeds))]
        for col, (_, _, fmt) in columns.items():
            row.append(cell(aggregate([seeds[s].get(col) for s in seeds]), fmt))
        rows.append(row)
    return rows


# ------------------------------------------------------------------ Table 1 over seeds
TABLE1_FIGURES: dict[str, tuple[str, str]] = {
    "kick_time_pct": ("kick_time_pct", "1"),
    "kick_height_m": ("kick_height", "3"),
    "jump_time_pct": ("jump_time_pct", "1"),
    "kick_time_episode_pct": ("kick_time_episode_pct", "2"),
    "jump_time_episode_pct": ("jump_time_episode_pct", "2"),
    "kick_survival": ("kick_survival", "2"),
    "jump_survival": ("jump_survival", "2"),
}
"""Table 1's column -> (key under ``table1`` of an evaluation's metrics.json, format)."""

PAPER_COLUMNS = ("kick_time_pct", "kick_height_m", "jump_time_pct")
"""The figures the paper publishes per policy (``paper_<column>`` beside ours)."""


def evaluated_policies(sweep: Sweep, policies: tuple[str, ...]) -> tuple[str, ...]:
    """The ``policies`` (in their order) whose evaluation the sweep reproduces: those with
    ``evaluate@<policy>`` (or the whole ``evaluate`` stage) in its target. An experiment
    also holds the metrics of the stages it did not run, unchanged from the commit it
    started from; those are another experiment's policy and must not enter its table."""
    if "evaluate" in sweep.target:
        return policies
    return tuple(p for p in policies if f"evaluate@{p}" in sweep.target)


def table1_columns(policies: tuple[str, ...]) -> dict[str, tuple[str, str, str]]:
    """``"<policy>|<figure>"`` -> (metrics file, dotted key, format), for ``collect``: every
    Table 1 figure of each of ``policies`` (Table 1's, in its order:
    ``bmi.eval.tables.POLICIES``, or those ``evaluated_policies`` keeps)."""
    return {f"{policy}|{figure}": (f"artifacts/evaluate/{policy}/metrics.json",
                                   f"table1.{key}", fmt)
            for policy in policies for figure, (key, fmt) in TABLE1_FIGURES.items()}


def table1_header() -> list[str]:
    """The columns of ``table1_rows``."""
    return ["policy", "seeds", *TABLE1_FIGURES, *(f"paper_{c}" for c in PAPER_COLUMNS)]


def table1_rows(seeds: dict[int, dict[str, float | None]],
                paper: dict[str, dict[str, float]],
                policies: tuple[str, ...]) -> list[list[str]]:
    """Table 1 over the seeds of one arm (``collect(show, table1_columns(policies))[arm]``):
    one row per policy of ``policies`` that any seed evaluated, in that order, its seeds,
    each figure's ``mean [min, max]`` over them (one figure where every seed gave the same:
    a policy the seed key does not change), then the paper's values (``paper``: policy ->
    column)."""
    rows = []
    for policy in policies:
        have = sorted(s for s, values in seeds.items()
                      if any(values.get(f"{policy}|{f}") is not None for f in TABLE1_FIGURES))
        if not have:
            continue
        row = [policy, ", ".join(str(s) for s in have)]
        for figure, (_, fmt) in TABLE1_FIGURES.items():
            row.append(cell(aggregate([seeds[s].get(f"{policy}|{figure}") for s in have]),
                            fmt))
        for column in PAPER_COLUMNS:
            value = (paper.get(policy) or {}).get(column)
            row.append("" if value is None else f"{value:g}")
        rows.append(row)
    return rows
