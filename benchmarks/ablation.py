"""Same-seed A/B of the policy-learning levers on a short budget (docs/results.md,
"Ablation: the policy levers, one at a time").

Each lever is a set of params overrides on top of ``--params`` (the cpu profile by
default, whose policy settings came from this ablation). For each, in order: ``pretrain``
of the SCAE variant for ``--iterations`` PPO iterations from the given latent model and
buffer, then ``evaluate`` with ``--episodes`` episodes per motion; one JSON line per lever
(also appended to ``OUT/results.jsonl``), then a Markdown table. Same seed everywhere, so
two runs of one lever give the same figures.

    python benchmarks/ablation.py --iterations 300 --episodes 4 --out /tmp/ablation \\
        --model artifacts/train_latent/scae/model.pt \\
        --buffer artifacts/build_buffer/scae/buffer.pt --prepared artifacts/prepare/train

``--levers previous,noise`` runs a subset. About 8 minutes per lever at 300 iterations on
2 cores.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path
from typing import Any

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bmi.markdown import table
from pipeline import evaluate, pretrain

NORMAL_MOTIONS = ("run", "jog", "step_fast", "back", "side_left", "jog_slow", "side_right",
                  "stride", "step")
"""The nine normal motions whose survival the ablation reports."""

FLD_REWARDS: dict[str, Any] = {
    "track_lin_vel": {"weight": 1.0, "params": {"tolerance": 5.0}},
    "track_ang_vel": {"weight": 1.0, "params": {"tolerance": 5.0}},
    "track_gravity": {"weight": 1.0, "params": {"tolerance": 1.0}},
    **{f"track_joint_pos_{k}": {"weight": 1.0, "params": {"tolerance": 1.0}}
       for k in ("leg_l", "leg_r", "arm_l", "arm_r")},
    "action_rate": {"weight": -0.01, "params": {}},
    "joint_acc": {"weight": -2.5e-7, "params": {}},
    "torque": {"weight": -1.0e-5, "params": {}},
}
"""FLD's code's seven tracking terms (left/right legs and arms) with the paper's penalties."""

_PREVIOUS = {"env.observation.joint_vel_noise": 0.75,
             "env.termination.tracking.enabled": False, "env.sampling.mode": "uniform"}
LEVERS: dict[str, dict[str, Any]] = {
    "previous": _PREVIOUS,
    "noise": _PREVIOUS | {"env.observation.joint_vel_noise": 0.075},
    "tracking": {"env.sampling.mode": "uniform"},
    "sampling": {},
    "adaptive_tolerance": {"env.adaptive_tolerance.enabled": True},
    "fld_rewards": {"env.rewards": FLD_REWARDS},
    "critic_target": {"env.critic_target": True},
}
"""Lever -> overrides of the cpu profile: ``previous`` is the defaults before this
ablation (joint velocity noise 0.75, falls only, uniform sampling); ``noise``, ``tracking`` and
``sampling`` add one lever each, cumulatively (``sampling`` is the cpu profile itself);
the last three each add one more on top of ``sampling``."""


def apply_overrides(params: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``params`` with each dotted key set; an unknown key is an error."""
    out = copy.deepcopy(params)
    for dotted, value in overrides.items():
        node = out
        *parents, leaf = dotted.split(".")
        for key in parents:
            if not isinstance(node.get(key), dict):
                raise KeyError(f"params has no section {dotted!r}")
            node = node[key]
        if leaf not in node:
            raise KeyError(f"params has no key {dotted!r}")
        node[leaf] = copy.deepcopy(value)
    return out


def lever_names(parser: argparse.ArgumentParser, text: str, levers: dict[str, Any]
                ) -> list[str]:
    """The comma-separated lever names of ``--levers``; an unknown one ends the parser."""
    names = [n for n in text.split(",") if n]
    unknown = [n for n in names if n not in levers]
    if unknown:
        parser.error(f"unknown lever {unknown[0]!r}; choose from {', '.join(levers)}")
    return names


def summarize(name: str, metrics: dict[str, Any], summary: dict[str, Any],
              seconds: float) -> dict[str, Any]:
    """The figures of one lever's run."""
    motions = metrics["motions"]
    row = {
        "lever": name, "pretrain_s": seconds,
        "kick_time_pct": metrics["table1"]["kick_time_pct"],
        "kick_height_m": metrics["table1"]["kick_height"],
        "jump_time_pct": metrics["table1"]["jump_time_pct"],
        "decoded_kick_time_pct": metrics["table1_decoded"]["kick_time_pct"],
        "decoded_jump_time_pct": metrics["table1_decoded"]["jump_time_pct"],
        "kick_foot_peak_m": motions["kick"]["kick_foot_peak"],
        "kick_survival": motions["kick"]["survival_rate"],
        "survival_normal": sum(motions[m]["survival_rate"] for m in NORMAL_MOTIONS)
        / len(NORMAL_MOTIONS),
        "survival_all": metrics["mean"]["survival_rate"],
        "step_reward_last": summary["mean_step_reward_last"],
        "episode_length_last": summary["mean_episode_length_last"],
    }
    return {k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()}


COLUMNS = ("lever", "kick_time_pct", "kick_height_m", "kick_foot_peak_m", "kick_survival",
           "jump_time_pct", "survival_normal", "survival_all", "step_reward_last",
           "episode_length_last")


def markdown(rows: list[dict[str, Any]]) -> str:
    """The results as a Markdown table."""
    def cell(v: Any) -> str:
        return "-" if v is None else (f"{v:.3f}" if isinstance(v, float) else str(v))
    return table(COLUMNS, [[cell(r[c]) for c in COLUMNS] for r in rows])


def run_lever(name: str, params: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    out = args.out / name
    out.mkdir(parents=True, exist_ok=True)
    lever = apply_overrides(params, LEVERS[name] | {"pretrain.iterations": args.iterations,
                                                    "evaluate.episodes_per_motion":
                                                        args.episodes})
    (out / "params.yaml").write_text(yaml.safe_dump(lever, sort_keys=False))
    common = ["--params", str(out / "params.yaml"), "--model", str(args.model),
              "--buffer", str(args.buffer)]
    start = time.perf_counter()
    pretrain.main([*common, "--variant", "scae", "--out", str(out / "pretrain"),
                   "--checkpoints", str(out / "checkpoints")])
    seconds = time.perf_counter() - start
    unseen_buffer = args.unseen_buffer or args.buffer.with_name("unseen.pt")
    evaluate.main([*common, "--name", name, "--policy", str(out / "pretrain/policy.pt"),
                   "--unseen-buffer", str(unseen_buffer), "--prepared", str(args.prepared),
                   "--unseen", str(args.unseen), "--out", str(out / "evaluate")])
    metrics = json.loads((out / "evaluate/metrics.json").read_text())
    summary = json.loads((out / "pretrain/summary.json").read_text())
    return summarize(name, metrics, summary, seconds)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--params", type=Path, default=Path("params.yaml"))
    p.add_argument("--model", type=Path, required=True, help="a train_latent model.pt")
    p.add_argument("--buffer", type=Path, required=True, help="its build_buffer buffer.pt")
    p.add_argument("--prepared", type=Path, default=Path("artifacts/prepare/train"))
    p.add_argument("--unseen", type=Path, default=Path("artifacts/prepare/unseen"),
                   help="the unseen motions (evaluated too)")
    p.add_argument("--unseen-buffer", type=Path,
                   help="their latent buffer (default: unseen.pt beside --buffer)")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--iterations", type=int, default=300)
    p.add_argument("--episodes", type=int, default=4, help="evaluation episodes per motion")
    p.add_argument("--levers", default=",".join(LEVERS),
                   help=f"comma-separated subset of {', '.join(LEVERS)}")
    args = p.parse_args(argv)
    names = lever_names(p, args.levers, LEVERS)
    params = yaml.safe_load(args.params.read_text())
    rows = []
    for name in names:
        row = run_lever(name, params, args)
        print(json.dumps(row), flush=True)
        with open(args.out / "results.jsonl", "a") as f:
            f.write(json.dumps(row) + "\n")
        rows.append(row)
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
