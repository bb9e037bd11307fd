"""The report stage's work: Table 1 beside the paper's, the per-motion tables, the
unseen motions, the reference's own figures, and the kick and training figures, written
to one folder (``write_report``).

Table 1 rows: ``reference`` (the dataset motions replayed kinematically with their
recorded base positions, measured the same way), ``decoded_fld``, ``decoded_scae``,
``decoded_bmi`` (the decoded references that each policy's evaluation episodes tracked,
replayed kinematically: what the policy was asked to do), then the policies; the paper's
published values beside ours (``bmi.eval.tables``).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import yaml

from bmi.config import EvaluateConfig
from bmi.data.prepared_dataset import PreparedDataset
from bmi.eval.dataset_metrics import dataset_qpos, reference_metrics
from bmi.eval.figures import (
    kick_reference_figure,
    paper_kick_figure,
    survival_figure,
    training_figure,
)
from bmi.eval.results import results_block
from bmi.eval.tables import (
    POLICIES,
    fidelity_table,
    load_metrics,
    motion_table,
    replayed_dataset,
    table1,
    table_data,
    table_markdown,
    unseen_table,
)
from bmi.io import atomic_dir, write_json
from bmi.motion.metrics import foot_heights
from bmi.robot.kinematics import load_model

TITLES = {"table1": "Table 1: kick and jump", "motions": "Survival and tracking per motion",
          "fidelity": "Reference fidelity per motion", "unseen": "Unseen motions"}


def steps_per_iteration(run: Path) -> int:
    """Environment steps per PPO iteration of a policy run, from its resolved config."""
    config = yaml.safe_load((run / "config.yaml").read_text())
    return int(config["env"]["num_envs"]) * int(config["pretrain"]["num_steps_per_env"])


def notes(cfg: EvaluateConfig) -> dict[str, str]:
    """The note under each table (``table1``, ``motions``, ``fidelity``, ``unseen``),
    with the thresholds of ``cfg``."""
    note1 = ("Kick time %: share of the kick episodes' steps with the kicking foot's sole "
             f"above {cfg.kick_height} m; kick height: mean peak height per kick; jump time "
             f"%: share of the jump episodes' steps with both soles above {cfg.jump_height} "
             "m; these three count the steps alive, as the paper's. `*_episode_pct`: the same "
             "times over the whole episode (the steps after a fall count as not kicking); "
             "kick/jump survival: share of those episodes without a fall. `reference`: the "
             "dataset motions replayed kinematically. `decoded_<name>`: the decoded "
             "references of that latent model (fld, scae, BMI's fine-tuned one) over the "
             "evaluation episodes, replayed kinematically (contact or ballistic flight, "
             "bmi/motion/replay.py). `control`: SCAE's policy after the fine-tuning "
             "loop's PPO budget with the decoder fixed (the control); `bmi`: the fine-tuned "
             "policy on its own fine-tuned references; `bmi_scae_refs`: the same policy on "
             "SCAE's original references. `paper_*`: Zhao et al. (CoRL 2024), Table 1 "
             "(Isaac Gym, 4096 envs, 3000 iterations).")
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
    note4 = ("Motions no latent model or policy was trained on (the retargeted clips with "
             "prepare.retargeted: unseen), each window encoded by the policy's own encoder "
             "and tracked like the training motions. state_mse: the robot's 27-d states "
             "against the motion's own frames; reference_state_mse: the decoded references "
             "against them (what the latent space carries of the motion); "
             "tracking_state_mse: the robot against its decoded reference. Kick and jump "
             "figures as in Table 1, of the policy, of its decoded references (`decoded_*`) "
             "and of the motion itself (`clip_*`).")
    return {"table1": note1, "motions": note2, "fidelity": note3, "unseen": note4}


def write_report(out: Path, cfg: EvaluateConfig, artifacts: Path, prepared: Path,
                 unseen_motions: Path) -> str:
    """Every table as ``<name>.csv``, ``<name>.json`` (``table_data``: what the docs
    splice) and ``<name>.md``, ``reference_metrics.json``, the figures
    (``kick_foot_heights.png``, ``kick_beside_reference.png``, ``survival.png``,
    ``training_curves.png``) and
    ``results.md`` (``bmi.eval.results``: every table of the run, for docs/results.md) in
    ``out`` (written whole under a temporary name, then renamed), from the stages' outputs
    under ``artifacts`` (``evaluate/``, ``pretrain/``, ...). Returns Table 1 as Markdown."""
    evaluations, pretrain = artifacts / "evaluate", artifacts / "pretrain"
    results = {name: load_metrics(evaluations / name / "metrics.json") for name in POLICIES}
    data = PreparedDataset.load(prepared)
    model = load_model()
    reference, feet = reference_metrics(model, data, cfg.kick_height, cfg.jump_height)
    curves = {name: pd.read_csv(evaluations / name / "csv/foot_heights.csv")
              for name in POLICIES}
    decoded = {name: pd.read_csv(evaluations / name / "csv/reference_foot_heights.csv")
               for name in POLICIES}
    replayed = replayed_dataset(model, data, feet, cfg.kick_height, cfg.jump_height)
    clips, _ = reference_metrics(model, PreparedDataset.load(unseen_motions), cfg.kick_height,
                                 cfg.jump_height)
    tables = {"table1": table1(reference, results), "motions": motion_table(results),
              "fidelity": fidelity_table(reference, replayed, results),
              "unseen": unseen_table(clips, results)}
    text = notes(cfg)
    shown = {name: table_data(frame, TITLES[name], text[name]) for name, frame in tables.items()}
    with atomic_dir(out) as folder:
        for name, frame in tables.items():
            frame.to_csv(folder / f"{name}.csv", index=False, float_format="%.4g")
            write_json(folder / f"{name}.json", shown[name])
            (folder / f"{name}.md").write_text(table_markdown(shown[name]))
        write_json(folder / "reference_metrics.json", reference)
        first = ((data.frames["motion"] == "kick") & (data.frames["trajectory"] == 0)).to_numpy()
        heights = foot_heights(model, dataset_qpos(data)[first])
        paper_kick_figure(folder / "kick_foot_heights.png", curves, feet, heights, data.dt)
        kick_reference_figure(folder / "kick_beside_reference.png", curves, decoded, heights,
                              feet["kick"], data.dt)
        survival_figure(folder / "survival.png", results)
        training_figure(folder / "training_curves.png", pretrain, artifacts / "finetune",
                        steps_per_iteration(pretrain / "scae"),
                        {"bmi": "scae", "control": "scae"})
        (folder / "results.md").write_text(results_block(artifacts, folder))
    return table_markdown(shown["table1"])
