"""BMI's fine-tuning levers, one at a time, against the control, over several seeds.

From one pretrained SCAE policy (``pretrain@scae``) and its latent model and buffer, each
lever (a set of ``finetune`` overrides, cumulative: each adds one official mechanism to
the one before) runs, for every fine-tuning seed: ``finetune --run bmi`` (Algorithm 1)
and ``finetune --run control`` (the control: the same PPO budget, the decoder never
updated; shared by the levers that do not change it), then the evaluation of the kick and
jump motions (``evaluate.episodes_per_motion`` episodes each, the evaluation's own seed)
of the BMI policy on its fine-tuned references (``bmi``), the same policy on SCAE's
references (``bmi_scae_refs``), the control (``control``) and, once, the pretrained
policy (``scae``). One JSON line per (lever, seed) in ``OUT/results.jsonl``, then a
Markdown table of the means and ranges over the seeds.

    python benchmarks/finetune_levers.py --out /tmp/levers --seeds 0,1,2 \\
        --policy artifacts/pretrain/scae/policy.pt \\
        --model artifacts/train_latent/scae/model.pt \\
        --buffer artifacts/build_buffer/scae/buffer.pt --prepared artifacts/prepare/train

``--levers official`` runs a subset; runs already in ``OUT`` are not run again, and
``--tables`` prints the tables of every result collected there (the newest row of each
lever and seed) without running anything. After the lever table comes the decoder drift:
the decoded kick and jump of fixed references and the decoder's distance from the
original, per lever and measured outer iteration (seed means). On 2 cores, about 3
minutes per fine-tuning run of 50 iterations and under a minute per evaluation.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.ablation import apply_overrides, lever_names
from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig, load_section
from bmi.data.prepared_dataset import PreparedDataset
from bmi.eval.evaluation import evaluate_motions, table1_entries
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model
from bmi.markdown import table
from bmi.rl import checkpoint as ckpt_io
from pipeline import finetune

MOTIONS = ("kick", "jump")
"""The motions of Table 1, the only ones evaluated here."""

_BEFORE = {"finetune.iterations": 100, "finetune.decoder_batch_norm": "frozen",
           "finetune.decoder_weight_decay": 0.0, "finetune.reset_learning_rate": False}
LEVERS: dict[str, dict[str, Any]] = {
    "before": _BEFORE,
    "iterations": _BEFORE | {"finetune.iterations": 50},
    "batch_norm": _BEFORE | {"finetune.iterations": 50, "finetune.decoder_batch_norm": "train"},
    "weight_decay": _BEFORE | {"finetune.iterations": 50, "finetune.decoder_batch_norm": "train",
                               "finetune.decoder_weight_decay": 5.0e-4},
    "official": {},
}
"""Lever -> overrides of the cpu profile. ``before``: the mechanics before the official
code was followed (100 iterations, the decoder's batch norms frozen, no weight decay, the
pretrained learning rate continued); each next lever adds one official mechanism;
``official`` (reset of PPO's learning rate on top) is the cpu profile itself."""

CONTROL_KEYS = ("finetune.iterations", "finetune.reset_learning_rate")
"""The overrides the control run depends on (it never updates the decoder)."""

FIGURES = ("kick_time_episode_pct", "kick_time_pct", "kick_survival", "kick_height",
           "jump_time_pct", "jump_survival")


def _value(params: dict[str, Any], dotted: str) -> Any:
    node = params
    for key in dotted.split("."):
        node = node[key]
    return node


def evaluate(params: Path, policy: Path, model: Path, buffer: LatentBuffer,
             data: PreparedDataset) -> dict[str, Any]:
    """Table 1's entries of ``policy`` tracking ``model``'s references of the kick and
    jump motions, and those of the decoded references (``decoded_*``)."""
    env_cfg = load_section(EnvConfig, params, "env")
    pre = load_section(PretrainConfig, params, "pretrain")
    cfg = load_section(EvaluateConfig, params, "evaluate")
    latent = load_latent_model(model).to(pre.device)
    result = evaluate_motions(env_cfg, cfg, pre, latent, buffer, data,
                              ckpt_io.load_policy(policy), policy)
    decoded = table1_entries(result.decoded)
    return table1_entries(result.per_motion) | {
        "decoded_kick_time_pct": decoded["kick_time_pct"],
        "decoded_kick_height": decoded["kick_height"],
        "decoded_jump_time_pct": decoded["jump_time_pct"]}


def _finetune(out: Path, params: dict[str, Any], run: str, args: argparse.Namespace) -> Path:
    """``finetune --run RUN`` into ``out`` unless it is there already; its folder."""
    if not (out / "policy.pt").is_file():
        out.mkdir(parents=True, exist_ok=True)
        (out / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
        finetune.main(["--params", str(out / "params.yaml"), "--run", run,
                       "--policy", str(args.policy), "--model", str(args.model),
                       "--buffer", str(args.buffer), "--prepared", str(args.prepared),
                       "--out", str(out)])
    return out


def run_lever(name: str, seed: int, params: dict[str, Any], args: argparse.Namespace,
              buffer: LatentBuffer, data: PreparedDataset) -> dict[str, Any]:
    """One (lever, seed): BMI and its control fine-tuned, then evaluated."""
    lever = apply_overrides(params, LEVERS[name] | {"finetune.seed": seed})
    start = time.perf_counter()
    bmi = _finetune(args.out / f"{name}/seed{seed}", lever, "bmi", args)
    seconds = time.perf_counter() - start
    control_id = "_".join(str(_value(lever, k)) for k in CONTROL_KEYS)
    control = _finetune(args.out / f"control_{control_id}/seed{seed}", lever, "control", args)
    params_file = bmi / "params.yaml"
    row: dict[str, Any] = {"lever": name, "seed": seed, "finetune_s": round(seconds, 1)}
    for policy, folder, model in (("bmi", bmi, bmi / "model.pt"),
                                  ("bmi_scae_refs", bmi, args.model),
                                  ("control", control, args.model)):
        figures = evaluate(params_file, folder / "policy.pt", model, buffer, data)
        row |= {f"{policy}/{k}": v for k, v in figures.items()
                if not k.startswith("decoded_") or policy == "bmi"}
    summary = json.loads((bmi / "summary.json").read_text())
    row |= {"decoder_stopped_at": summary["decoder_stopped_at"],
            "decoder_motion_loss_last": summary["decoder_motion_loss_last"],
            "motion_distance": summary["motion_distance"]}
    return row


def aggregate(rows: list[dict[str, Any]], baseline: dict[str, Any]) -> list[dict[str, Any]]:
    """Per lever: mean, min and max over its seeds of every numeric figure; ``baseline``
    (the pretrained policy's figures, ``scae/...``, and its decoded references') beside."""
    out = []
    for lever in dict.fromkeys(r["lever"] for r in rows):
        group = [r for r in rows if r["lever"] == lever]
        agg: dict[str, Any] = {"lever": lever, "seeds": len(group)}
        for key in group[0]:
            values = [r[key] for r in group if isinstance(r.get(key), int | float)
                      and not isinstance(r.get(key), bool) and r[key] == r[key]]
            if key in ("lever", "seed") or not values:
                continue
            agg[key] = (statistics.fmean(values), min(values), max(values))
        out.append(agg | baseline)
    return out


COLUMNS = (("bmi/kick_time_episode_pct", "bmi kick % (episode)"),
           ("control/kick_time_episode_pct", "control kick % (episode)"),
           ("bmi_scae_refs/kick_time_episode_pct", "bmi_scae_refs kick % (episode)"),
           ("bmi/kick_survival", "bmi kick survival"),
           ("control/kick_survival", "control kick survival"),
           ("bmi/jump_time_pct", "bmi jump %"),
           ("control/jump_time_pct", "control jump %"),
           ("bmi/decoded_kick_time_pct", "decoded_bmi kick %"),
           ("bmi/decoded_kick_height", "decoded_bmi kick height (m)"),
           ("motion_distance", "decoder drift"))


def markdown(aggregated: list[dict[str, Any]]) -> str:
    """Mean [min, max] per lever; the pretrained policy's and SCAE's decoded figures."""
    def cell(v: Any) -> str:
        if isinstance(v, tuple):
            return f"{v[0]:.3g} [{v[1]:.3g}, {v[2]:.3g}]"
        return "-" if v is None else (f"{v:.3g}" if isinstance(v, float) else str(v))
    head = ["lever", "seeds", *(title for _, title in COLUMNS)]
    rows = [[a["lever"], str(a["seeds"]), *(cell(a.get(k)) for k, _ in COLUMNS)]
            for a in aggregated]
    if aggregated:
        a = aggregated[0]
        rows.append(["scae (start)", "-", cell(a.get("scae/kick_time_episode_pct")), "-", "-",
                     cell(a.get("scae/kick_survival")), "-", cell(a.get("scae/jump_time_pct")),
                     "-", cell(a.get("scae/decoded_kick_time_pct")),
                     cell(a.get("scae/decoded_kick_height")), "0"])
    return table(head, rows)


DRIFT = (("drift/kick/kick_time_pct", "decoded kick %", ".1f"),
         ("drift/kick/kick_height", "decoded kick height (m)", ".3f"),
         ("drift/kick/kick_foot_peak", "kicking-foot peak (m)", ".3f"),
         ("drift/jump/jump_time_pct", "decoded jump %", ".1f"),
         ("drift/motion_distance", "decoder drift", ".2f"))
"""The decoder-drift figures of a BMI run's ``summary.json`` (``drift`` rows)."""


def drift_table(out: Path, levers: list[str], seeds: list[int]) -> str:
    """Per lever and measured outer iteration: the seeds' mean of the decoded kick and jump
    of the fixed references and of the decoder's distance from the original, read from
    each BMI run's ``summary.json``."""
    rows = []
    for lever in levers:
        runs = [json.loads(f.read_text())["drift"] for seed in seeds
                if (f := out / f"{lever}/seed{seed}/summary.json").is_file()]
        if not runs:
            continue
        for k, first in enumerate(runs[0]):
            at = [run[k] for run in runs if len(run) > k]
            rows.append([lever, str(len(at)), f"{first['outer_iteration']:.0f}",
                         *(format(statistics.fmean(r[key] for r in at), fmt)
                           for key, _, fmt in DRIFT)])
    return table(["lever", "seeds", "outer iteration", *(title for _, title, _ in DRIFT)],
                 rows)


def collected(out: Path, levers: list[str]) -> list[dict[str, Any]]:
    """The newest row of every (lever, seed) in ``OUT/results.jsonl``, levers in order."""
    latest: dict[tuple[str, int], dict[str, Any]] = {}
    path = out / "results.jsonl"
    if path.is_file():
        for line in path.read_text().splitlines():
            row = json.loads(line)
            latest[(row["lever"], row["seed"])] = row
    return [latest[key] for lever in levers for key in sorted(latest) if key[0] == lever]


def tables(out: Path, levers: list[str], seeds: list[int]) -> str:
    """The lever table over every row collected in ``out`` and the drift table."""
    baseline = json.loads((out / "baseline.json").read_text())
    rows = collected(out, levers)
    if not rows:
        raise SystemExit(f"{out / 'results.jsonl'}: no results of levers {', '.join(levers)}")
    aggregated = aggregate(rows, baseline)
    (out / "summary.json").write_text(json.dumps(aggregated, indent=1) + "\n")
    return markdown(aggregated) + "\n\n" + drift_table(out, levers, seeds)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--params", type=Path, default=Path("params.yaml"))
    p.add_argument("--policy", type=Path, help="pretrain@scae's policy.pt")
    p.add_argument("--model", type=Path, help="train_latent@scae's model.pt")
    p.add_argument("--buffer", type=Path, help="build_buffer@scae's buffer.pt")
    p.add_argument("--prepared", type=Path, default=Path("artifacts/prepare/train"))
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--seeds", default="0,1,2", help="comma-separated finetune.seed values")
    p.add_argument("--levers", default=",".join(LEVERS),
                   help=f"comma-separated subset of {', '.join(LEVERS)}")
    p.add_argument("--tables", action="store_true",
                   help="run nothing: the tables of every result already in OUT")
    args = p.parse_args(argv)
    names = lever_names(p, args.levers, LEVERS)
    seeds = [int(s) for s in args.seeds.split(",") if s]
    if args.tables:
        print(tables(args.out, names, seeds))
        return 0
    if None in (args.policy, args.model, args.buffer):
        p.error("--policy, --model and --buffer are needed to run levers")
    params = yaml.safe_load(args.params.read_text())
    data = PreparedDataset.load(args.prepared)
    data = dataclasses.replace(data, motions=data.motions[data.motions["motion"].isin(MOTIONS)])
    buffer = LatentBuffer.load(args.buffer)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    start = evaluate(args.out / "params.yaml", args.policy, args.model, buffer, data)
    (args.out / "baseline.json").write_text(json.dumps(
        {f"scae/{k}": v for k, v in start.items()}, indent=1) + "\n")
    for name in names:
        for seed in seeds:
            row = run_lever(name, seed, params, args, buffer, data)
            print(json.dumps(row), flush=True)
            with open(args.out / "results.jsonl", "a") as f:
                f.write(json.dumps(row) + "\n")
    print(tables(args.out, names, seeds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
