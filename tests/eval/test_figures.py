"""The report's figures from crafted run files (bmi/eval/figures.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from bmi.eval.figures import (
    kick_reference_figure,
    paper_kick_figure,
    survival_figure,
    training_figure,
)

PNG = b"\x89PNG\r\n\x1a\n"


def _heights(motion: str, steps: int, dt: float = 0.02) -> pd.DataFrame:
    t = (np.arange(steps) + 1) * dt
    return pd.DataFrame({"motion": motion, "episode": 0, "time_s": t,
                         "left_foot": 0.3 * np.sin(t) ** 2, "right_foot": np.zeros(steps)})


def test_kick_figure_marks_the_policy_that_fell(tmp_path: Path) -> None:
    policies = {"scae": pd.concat([_heights("kick", 120), _heights("run", 300)]),
                "bmi": _heights("kick", 300)}
    references = {"scae": _heights("kick", 300), "bmi": _heights("kick", 300)}
    fell = kick_reference_figure(tmp_path / "kick.png", policies, references,
                                 np.zeros((400, 2)), 0, 0.02)
    assert fell == {"scae": 2.4, "bmi": None}  # 120 steps of 0.02 s, then the episode ended
    assert (tmp_path / "kick.png").read_bytes()[:8] == PNG
    paper_kick_figure(tmp_path / "paper.png", policies, {"kick": 0}, np.zeros((400, 2)), 0.02)
    assert (tmp_path / "paper.png").read_bytes()[:8] == PNG


def test_survival_figure_draws_every_policy(tmp_path: Path) -> None:
    results = {name: {"motions": {"kick": {"survival_rate": 0.5},
                                  "jump": {"survival_rate": 1.0}}} for name in ("scae", "bmi")}
    survival_figure(tmp_path / "survival.png", results)
    assert (tmp_path / "survival.png").read_bytes()[:8] == PNG


def _run(folder: Path, iterations: int) -> None:
    metrics = folder / "live/plots/metrics"
    metrics.mkdir(parents=True)
    for metric in ("mean_reward", "mean_episode_length"):
        pd.DataFrame({"step": range(iterations), metric: np.linspace(0, 1, iterations)}
                     ).to_csv(metrics / f"{metric}.tsv", sep="\t", index=False)


def test_fine_tuning_continues_where_its_pretraining_ended(tmp_path: Path) -> None:
    _run(tmp_path / "pretrain/scae", 100)
    _run(tmp_path / "pretrain/fld", 80)
    _run(tmp_path / "finetune/bmi", 10)
    spans = training_figure(tmp_path / "curves.png", tmp_path / "pretrain",
                            tmp_path / "finetune", 6144, {"bmi": "scae", "control": "scae"})
    assert spans == {"fld": (6144, 80 * 6144), "scae": (6144, 100 * 6144),
                     "bmi": (101 * 6144, 110 * 6144)}  # the control has no curves: left out
    assert (tmp_path / "curves.png").read_bytes()[:8] == PNG
