"""Stage report: the paper's Table 1 beside ours, reference fidelity, per-motion survival.

Table 1 rows: ``reference`` (the dataset motions replayed kinematically with their
recorded base positions, measured the same way), ``decoded_fld``, ``decoded_scae``,
``decoded_bmi`` (the decoded references that each policy's evaluation episodes tracked,
replayed kinematically: what the policy was asked to do), ``fld``, ``scae``, ``bmi``; the
paper's published values beside ours. The fidelity table puts, per motion, the
dataset's own figures (from its positions, and replayed from its 27-d states alone, the
decoded references' yardstick) beside each decoder's and each policy's. A third table
gives every motion's survival, tracking failures and tracking error per policy.
Figures: the kicking foot's and the standing foot's height over the kick episodes (the
paper's Figure 6) and the pretraining curves of both variants.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from bmi import markdown
from bmi.config import EvaluateConfig, load_section
from bmi.data.prepared import PreparedDataset
from bmi.errors import BmiError
from bmi.eval.fidelity import sequence_fidelity
from bmi.eval.metrics import foot_heights
from bmi.eval.reference import dataset_qpos, reference_metrics
from bmi.io import atomic_dir, write_json
from bmi.robot.kinematics import load_model
from bmi.stage import parser, run

POLICIES = ("fld", "scae", "bmi")
PAPER_TABLE1 = {  # Zhao et al., CoRL 2024, Table 1
    "fld": {"kick_time_pct": 64.4, "kick_height_m": 0.157, "jump_time_pct": 32.5},
    "scae": {"kick_time_pct": 61.2, "kick_height_m": 0.152, "jump_time_pct": 36.2},
    "bmi": {"kick_time_pct": 71.3, "kick_height_m": 0.164, "jump_time_pct": 35.2},
}


def _load(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise BmiError(f"{path}: evaluation metrics not found") from None
    except json.JSONDecodeError as exc:
        raise BmiError(f"{path}: not valid JSON ({exc})") from None


def _row(name: str, motions: dict[str, dict[str, float]]) -> dict[str, object]:
    return {"policy": name, "kick_time_pct": motions["kick"]["kick_time_pct"],
            "kick_height_m": motions["kick"]["kick_height"],
            "jump_time_pct": motions["jump"]["jump_time_pct"]}


def table1(reference: dict[str, dict[str, float]], results: dict[str, dict]) -> pd.DataFrame:
    """Rows reference, decoded_<policy> for each policy, then the policies."""
    rows = [_row("reference", reference)]
    rows += [_row(f"decoded_{name}", results[name]["decoded"]) for name in POLICIES]
    rows += [_row(name, results[name]["motions"]) for name in POLICIES]
    table = pd.DataFrame(rows)
    for key in ("kick_time_pct", "kick_height_m", "jump_time_pct"):
        table[f"paper_{key}"] = [PAPER_TABLE1.get(p, {}).get(key) for p in table["policy"]]
    return table


def motion_table(results: dict[str, dict]) -> pd.DataFrame:
    motions = list(results[POLICIES[0]]["motions"])
    rows = []
    for motion in motions:
        row: dict[str, object] = {"motion": motion}
        for name in POLICIES:
            m = results[name]["motions"][motion]
            row[f"{name}_survival"] = m["survival_rate"]
            row[f"{name}_robust_survival"] = m["robust_survival_rate"]
            row[f"{name}_tracking_failure"] = m["tracking_failure_rate"]
            row[f"{name}_ref_state_mse"] = m["ref_state_mse"]
            row[f"{name}_data_joint_rmse"] = m["data_joint_rmse"]
        rows.append(row)
    return pd.DataFrame(rows)


def fidelity_table(reference: dict[str, dict[str, float]],
                   replayed: dict[str, dict[str, float]], results: dict[str, dict]
                   ) -> pd.DataFrame:
    """Per motion and source: leg amplitude (and its ratio to the dataset's), kicking-foot
    peak, kick time and jump time. Sources: ``dataset`` (recorded positions),
    ``dataset_replayed`` (its 27-d states replayed like a decoded reference), each
    ``decoded_<policy>`` and each policy."""
    rows = []
    for motion in results[POLICIES[0]]["motions"]:
        sources = [("dataset", reference[motion]), ("dataset_replayed", replayed[motion])]
        sources += [(f"decoded_{n}", results[n]["decoded"][motion]) for n in POLICIES]
        sources += [(n, results[n]["motions"][motion]) for n in POLICIES]
        base = reference[motion]["leg_amplitude"]
        for source, m in sources:
            rows.append({"motion": motion, "source": source,
                         "leg_amplitude": m["leg_amplitude"],
                         "leg_amplitude_ratio": m["leg_amplitude"] / base if base else None,
                         "kick_foot_peak_m": m["kick_foot_peak"],
                         "kick_time_pct": m["kick_time_pct"],
                         "jump_time_pct": m["jump_time_pct"]})
    return pd.DataFrame(rows)


def _markdown(frame: pd.DataFrame, title: str, note: str) -> str:
    def cell(v: object) -> str:
        if v is None or (isinstance(v, float) and pd.isna(v)):
            return ""
        return f"{v:.3f}" if isinstance(v, float) else str(v)

    rows = [[cell(row[c]) for c in frame.columns] for _, row in frame.iterrows()]
    return f"# {title}\n\n{note}\n\n" + markdown.table(list(frame.columns), rows) + "\n"


def kick_figure(path: Path, curves: dict[str, pd.DataFrame], feet: dict[str, int],
                reference: np.ndarray, dt: float, seconds: float = 4.0) -> None:
    """``reference``: ``(T, 2)`` sole heights of the dataset's first kick trajectory."""
    foot = feet["kick"]
    names = ("left_foot", "right_foot")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharex=True)
    time = (np.arange(len(reference)) + 1) * dt
    keep = time <= seconds
    for ax, col in zip(axes, (foot, 1 - foot), strict=True):
        ax.plot(time[keep], reference[keep, col], color="black", lw=1.5, label="reference")
    for color, (name, df) in zip(("tab:gray", "tab:blue", "tab:green"), curves.items(),
                                 strict=False):
        kick = df[(df["motion"] == "kick") & (df["time_s"] <= seconds)]
        for k, (_, ep) in enumerate(kick.groupby("episode")):
            for ax, col in zip(axes, (names[foot], names[1 - foot]), strict=True):
                ax.plot(ep["time_s"], ep[col], color=color, alpha=0.5, lw=1,
                        label=name if k == 0 else None)
    axes[0].set_title("kicking foot height when kicking")
    axes[1].set_title("standing foot height when kicking")
    for ax in axes:
        ax.set_xlabel("time (s)")
        ax.set_ylabel("sole height (m)")
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def training_figure(path: Path, pretrain: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for name in ("fld", "scae"):
        for ax, metric in zip(axes, ("mean_reward", "mean_episode_length"), strict=True):
            tsv = pretrain / name / "live/plots/metrics" / f"{metric}.tsv"
            if tsv.is_file():
                df = pd.read_csv(tsv, sep="\t")
                ax.plot(df["step"], df[metric], label=name)
            ax.set_title(metric.replace("_", " "))
            ax.set_xlabel("iteration")
            ax.grid(alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def replayed_dataset(model: object, data: PreparedDataset, feet: dict[str, int],
                     kick_height: float, jump_height: float) -> dict[str, dict[str, float]]:
    """Per motion: fidelity figures of its trajectories' 27-d states, replayed kinematically."""
    frames, out = data.frames, {}
    for motion in data.motion_names:
        rows = (frames["motion"] == motion).to_numpy()
        figures = [sequence_fidelity(model, data.latent[rows & (frames["trajectory"] == t)
                                                        .to_numpy()][None], feet[motion],
                                     data.dt, kick_height, jump_height)
                   for t in sorted(frames.loc[rows, "trajectory"].unique())]
        out[motion] = {k: float(np.nanmean([f[k] for f in figures])) for k in figures[0]}
    return out


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--evaluations", required=True, type=Path, help="artifacts/evaluate")
    p.add_argument("--pretrain", required=True, type=Path, help="artifacts/pretrain")
    p.add_argument("--prepared", required=True, type=Path)
    p.add_argument("--out", required=True, type=Path)
    args = p.parse_args(argv)
    cfg = load_section(EvaluateConfig, args.params, "evaluate")
    results = {name: _load(args.evaluations / name / "metrics.json") for name in POLICIES}
    data = PreparedDataset.load(args.prepared)
    model = load_model()
    reference, feet = reference_metrics(model, data, cfg.kick_height, cfg.jump_height)
    curves = {name: pd.read_csv(args.evaluations / name / "csv/foot_heights.csv")
              for name in POLICIES}

    replayed = replayed_dataset(model, data, feet, cfg.kick_height, cfg.jump_height)
    t1 = table1(reference, results)
    motions = motion_table(results)
    fidelity = fidelity_table(reference, replayed, results)
    note1 = ("Kick time %: share of the kick episodes' steps with the kicking foot's sole "
             f"above {cfg.kick_height} m; kick height: mean peak height per kick; jump time "
             f"%: share of the jump episodes' steps with both soles above {cfg.jump_height} "
             "m. `reference`: the dataset motions replayed kinematically. `decoded_<policy>`: "
             "the decoded references that policy's evaluation episodes tracked, replayed "
             "kinematically (contact or ballistic flight, bmi/eval/replay.py). `paper_*`: "
             "Zhao et al. (CoRL 2024), Table 1 (Isaac Gym, 4096 envs, 3000 iterations).")
    note3 = ("Per motion and source. `dataset`: recorded base positions; `dataset_replayed`: "
             "its 27-d states alone, replayed as the decoded references are (the yardstick's "
             "own error); `decoded_<policy>`: the references that policy tracked; then the "
             "policies. leg_amplitude: mean over the leg joints of each joint's standard "
             "deviation over time (rad), ratio to the dataset's; kick_foot_peak_m: the "
             "kicking foot's highest sole point (mean over episodes); kick and jump time % "
             "as in Table 1.")
    note2 = ("Survival: share of episodes without a fall (nominal, and with "
             f"{cfg.added_base_mass} kg on the base); tracking_failure: share of episodes in "
             "which a tracking termination fired at the trained threshold (evaluation "
             "episodes end on falls only); ref_state_mse: 27-d state MSE against "
             "the decoded reference; data_joint_rmse: joint RMSE (rad) against the dataset "
             "frames that follow the reference's window.")
    with atomic_dir(args.out) as out:
        t1.to_csv(out / "table1.csv", index=False, float_format="%.4g")
        (out / "table1.md").write_text(_markdown(t1, "Table 1: kick and jump", note1))
        motions.to_csv(out / "motions.csv", index=False, float_format="%.4g")
        fidelity.to_csv(out / "fidelity.csv", index=False, float_format="%.4g")
        (out / "fidelity.md").write_text(_markdown(fidelity, "Reference fidelity per motion",
                                                   note3))
        (out / "motions.md").write_text(_markdown(motions, "Survival and tracking per motion",
                                                  note2))
        write_json(out / "reference_metrics.json", reference)
        first = ((data.frames["motion"] == "kick") & (data.frames["trajectory"] == 0)).to_numpy()
        heights = foot_heights(model, dataset_qpos(data)[first])
        kick_figure(out / "kick_foot_heights.png", curves, feet, heights, data.dt)
        training_figure(out / "training_curves.png", args.pretrain)
    print(_markdown(t1, "Table 1: kick and jump", note1))


if __name__ == "__main__":
    run(main)
