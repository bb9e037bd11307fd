"""The report's figures, drawn from the run's own files (matplotlib, headless).

- ``paper_kick_figure``: the paper's Figure 6, both feet over every kick episode;
- ``kick_reference_figure``: the kicking foot's sole height over the first kick episode,
  the dataset's kick on top, then each policy beside the decoded reference it tracked;
- ``survival_figure``: each policy's survival per motion;
- ``training_figure``: the pretraining runs' curves, the fine-tuning runs continuing
  them, against environment steps.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

COLORS = {"fld": "tab:gray", "scae": "tab:blue", "control": "tab:orange", "bmi": "tab:green",
          "bmi_scae_refs": "tab:red"}
"""One colour per policy, in every figure."""
FOOT_COLUMNS = ("left_foot", "right_foot")


def _save(fig: plt.Figure, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def kick_reference_figure(path: Path, policies: dict[str, pd.DataFrame],
                references: dict[str, pd.DataFrame], dataset: np.ndarray, foot: int,
                dt: float, seconds: float = 6.0) -> dict[str, float | None]:
    """The kicking foot's sole height (m) over the first ``seconds`` of each policy's first
    kick episode (``policies``: its ``foot_heights.csv``) and of the decoded reference that
    episode tracked (``references``: its ``reference_foot_heights.csv``), one panel each,
    under the dataset's own first kick trajectory ``dataset`` ``(T, 2)``. A policy's line
    that ends early ends in a fall (marked). Returns each policy's fall time (s; None: it
    did not fall in that episode)."""
    column = FOOT_COLUMNS[foot]
    fig, axes = plt.subplots(len(policies) + 1, 1, figsize=(9, 1.6 * (len(policies) + 1)),
                             sharex=True, sharey=True)
    time = (np.arange(len(dataset)) + 1) * dt
    keep = time <= seconds
    fell: dict[str, float | None] = {}
    axes[0].plot(time[keep], dataset[keep, foot], color="black", lw=1.2)
    axes[0].set_title("dataset kick (recorded, kinematic)", fontsize=9, loc="left")
    for ax, (name, df) in zip(axes[1:], policies.items(), strict=True):
        ref = references[name]
        ref = ref[(ref["motion"] == "kick") & (ref["episode"] == 0)]  # the whole episode
        shown_ref = ref[ref["time_s"] <= seconds]
        ax.plot(shown_ref["time_s"], shown_ref[column], color="black", lw=1, ls="--")
        episode = df[(df["motion"] == "kick") & (df["episode"] == 0)]
        shown = episode[episode["time_s"] <= seconds]
        ax.plot(shown["time_s"], shown[column], color=COLORS.get(name, "tab:purple"), lw=1.4)
        fell[name] = (float(episode["time_s"].iloc[-1]) if 0 < len(episode) < len(ref)
                      else None)
        if fell[name] is not None and fell[name] <= seconds:
            end = episode.iloc[-1]
            ax.plot(end["time_s"], end[column], "x", color="black", ms=7)
            ax.annotate("fell", (end["time_s"], end[column]), xytext=(4, 4),
                        textcoords="offset points", fontsize=8)
        ax.set_title(f"{name} and its decoded reference (dashed)", fontsize=9, loc="left")
    for ax in axes:
        ax.set_ylabel("sole (m)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    _save(fig, path)
    return fell


def paper_kick_figure(path: Path, curves: dict[str, pd.DataFrame], feet: dict[str, int],
                      reference: np.ndarray, dt: float, seconds: float = 4.0) -> None:
    """The paper's Figure 6: the kicking and the standing foot's sole height over every
    kick episode of every policy (``curves``: its ``foot_heights.csv``), with the dataset's
    first kick trajectory ``reference`` ``(T, 2)``."""
    foot = feet["kick"]
    names = ("left_foot", "right_foot")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharex=True)
    time = (np.arange(len(reference)) + 1) * dt
    keep = time <= seconds
    for ax, col in zip(axes, (foot, 1 - foot), strict=True):
        ax.plot(time[keep], reference[keep, col], color="black", lw=1.5, label="reference")
    for name, df in curves.items():
        color = COLORS.get(name, "tab:purple")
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
    _save(fig, path)


def survival_figure(path: Path, results: dict[str, dict]) -> None:
    """Each policy's survival (share of nominal episodes without a fall) per motion, from
    its ``metrics.json`` (``results``: policy -> the loaded metrics)."""
    names = list(results)
    motions = list(results[names[0]]["motions"])
    width = 0.8 / len(names)
    fig, ax = plt.subplots(figsize=(10, 3.4))
    x = np.arange(len(motions))
    for k, name in enumerate(names):
        values = [results[name]["motions"][m]["survival_rate"] for m in motions]
        ax.bar(x + (k - (len(names) - 1) / 2) * width, values, width,
               color=COLORS.get(name, "tab:purple"), label=name)
    ax.set_xticks(x, motions, rotation=30, ha="right")
    ax.set_ylabel("survival")
    ax.set_ylim(0, 1.05)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(ncol=len(names), fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 1.18))
    _save(fig, path)


def _curve(run: Path, metric: str) -> pd.DataFrame | None:
    tsv = run / "live/plots/metrics" / f"{metric}.tsv"
    return pd.read_csv(tsv, sep="\t") if tsv.is_file() else None


def training_figure(path: Path, pretrain: Path, finetune: Path, steps_per_iteration: int,
                    start: dict[str, str]) -> dict[str, tuple[float, float]]:
    """Mean reward and episode length against environment steps: each pretraining run
    (``pretrain/<name>``) and each fine-tuning run (``finetune/<name>``) continuing from
    the end of the pretraining it starts from (``start``: fine-tuning run -> pretraining
    run). Runs without curves are left out. Returns each drawn run's first and last
    environment step."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    ends: dict[str, float] = {}
    spans: dict[str, tuple[float, float]] = {}
    for ax, metric in zip(axes, ("mean_reward", "mean_episode_length"), strict=True):
        for folder, names in ((pretrain, ("fld", "scae")), (finetune, tuple(start))):
            for name in names:
                df = _curve(folder / name, metric)
                if df is None:
                    continue
                offset = ends.get(start[name], 0.0) if folder == finetune else 0.0
                steps = offset + (df["step"] + 1) * steps_per_iteration
                if folder == pretrain:
                    ends[name] = float(steps.iloc[-1])
                spans[name] = (float(steps.iloc[0]), float(steps.iloc[-1]))
                ax.plot(steps / 1e6, df[metric], color=COLORS.get(name, "tab:purple"),
                        lw=1, label=f"{'fine-tuning' if folder == finetune else 'pretraining'}"
                                    f" {name}")
        ax.set_title(metric.replace("_", " "))
        ax.set_xlabel("environment steps (M)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    _save(fig, path)
    return spans
