"""The results of one run as Markdown, written by the report stage (``results.md``) and
spliced into docs/results.md by ``tools/results_tables.py``: the latent models, the
policy-learning stages and their learning curves, BMI's decoder update, the evaluation
means, Table 1 (the report's own rendering, ``bmi.eval.tables.table_markdown``),
per-motion survival and tracking, the fidelity of the kick and jump references, the unseen
motions and the retargeted clips. Nothing in it is typed by hand.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

from bmi.errors import BmiError
from bmi.eval.tables import POLICIES, table_markdown
from bmi.markdown import table

VARIANTS = ("fld", "scae")
FINETUNE_RUNS = ("bmi", "control")
CURVE_ITERATIONS = (1, 10, 30, 60, 90)
FIDELITY_MOTIONS = ("kick", "spinkick", "jump")
FIDELITY_SOURCES = ("dataset", *(f"decoded_{v}" for v in (*VARIANTS, "bmi")), *POLICIES)


def fmt(value: Any, digits: int = 3) -> str:
    """A table cell: numbers rounded to ``digits`` decimals, None and '' as a dash."""
    if value is None or value == "":
        return "-"
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            return value
    return f"{value:,.{digits}f}"


def read_json(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise BmiError(f"{path}: cannot read: {exc}") from None


def read_csv(path: Path) -> list[dict[str, str]]:
    try:
        with open(path, newline="") as f:
            return list(csv.DictReader(f))
    except OSError as exc:
        raise BmiError(f"{path}: cannot read: {exc}") from None


def tsv_column(path: Path) -> list[float]:
    """The value column of a dvclive ``step<TAB>value`` file, one entry per step."""
    try:
        with open(path, newline="") as f:
            return [float(r[path.stem]) for r in csv.DictReader(f, delimiter="\t")]
    except (OSError, KeyError, ValueError) as exc:
        raise BmiError(f"{path}: cannot read: {exc}") from None


def latent_tables(artifacts: Path) -> str:
    """Final errors and decoded fidelity ratios per variant; error curves."""
    rows, curves = [], []
    for v in VARIANTS:
        m = read_json(artifacts / f"train_latent/{v}/metrics.json")
        rows.append([f"`{v}`", fmt(m["beta"], 0), str(m["iterations"]),
                     fmt(m["motion_error"]), fmt(m["latent_error"]),
                     fmt(m["decoded_kick_time_ratio"], 2), fmt(m["decoded_kick_height_ratio"], 2),
                     fmt(m["decoded_jump_time_ratio"], 2)])
        plots = artifacts / f"train_latent/{v}/live/plots/metrics/eval"
        for name in ("motion_error", "latent_error"):
            values = tsv_column(plots / f"{name}.tsv")
            curves.append([f"{v} {name.split('_')[0]}"]
                          + [fmt(values[i - 1], 2) if i <= len(values) else "-"
                             for i in CURVE_ITERATIONS])
    final = table(["variant", "beta", "iterations", "motion error", "latent error",
                   "decoded kick time / dataset", "kick height / dataset",
                   "jump time / dataset"], rows)
    curve = table(["error after iteration"] + [str(i) for i in CURVE_ITERATIONS], curves)
    return final + "\n\n" + curve


def training_table(artifacts: Path) -> str:
    """First -> last mean reward, episode length and reward per step of each stage."""
    rows = []
    for name, path in [(f"`pretrain@{v}`", artifacts / f"pretrain/{v}/summary.json")
                       for v in VARIANTS] + [(f"`finetune@{r}`", artifacts
                                               / f"finetune/{r}/summary.json")
                                              for r in FINETUNE_RUNS]:
        s = read_json(path)
        rows.append([name, str(s["iterations"]),
                     f"{fmt(s['mean_reward_first'], 2)} -> {fmt(s['mean_reward_last'], 2)}",
                     f"{fmt(s['mean_episode_length_first'], 1)} -> "
                     f"{fmt(s['mean_episode_length_last'], 1)}",
                     f"{fmt(s['mean_step_reward_first'], 4)} -> "
                     f"{fmt(s['mean_step_reward_last'], 4)}",
                     fmt(s["env_steps_per_s"], 0)])
    return table(["stage", "iterations", "mean reward first -> last",
                  "episode length first -> last", "reward per step first -> last",
                  "env steps/s (median)"], rows)


def learning_curves(artifacts: Path, points: int = 6, window: int = 20) -> str:
    """Mean reward and episode length along each policy-learning stage: at ``points``
    evenly spaced iterations, each the mean over the ``window`` iterations ending there."""
    rows = []
    for name, folder in [(f"pretrain@{v}", f"pretrain/{v}") for v in VARIANTS] + [
            (f"finetune@{r}", f"finetune/{r}") for r in FINETUNE_RUNS]:
        plots = artifacts / folder / "live/plots/metrics"
        for metric in ("mean_reward", "mean_episode_length"):
            values = tsv_column(plots / f"{metric}.tsv")
            ends = [round(len(values) * (i + 1) / points) for i in range(points)]
            cells = []
            for end in ends:
                chunk = [v for v in values[max(0, end - window):end] if v == v]  # no NaN
                cells.append(fmt(sum(chunk) / len(chunk), 1) if chunk else "-")
            rows.append([f"{name} {metric.removeprefix('mean_').replace('_', ' ')}",
                         *cells])
    return table(["iterations (of each stage's total)"] + [f"{i / points:.0%}"
                                                         for i in range(1, points + 1)],
                 rows)


def finetune_line(artifacts: Path) -> str:
    """BMI's decoder update in a few sentences: its loss, the official frame's, the
    breakdown by state group, and how the decoded kick and jump drifted."""
    s = read_json(artifacts / "finetune/bmi/summary.json")
    stopped = (f"the decoder was frozen after outer iteration {s['decoder_stopped_at']}"
               if s["decoder_stopped_at"] is not None
               else "the stop rule did not fire (the loss stayed above "
                    "`finetune.decoder_stop_loss`)")
    groups = ", ".join(f"{g} {fmt(s['decoder_motion_by_group_first'][g], 2)} -> "
                       f"{fmt(s['decoder_motion_by_group_last'][g], 2)}"
                       for g in s["decoder_motion_by_group_first"])
    drift = s.get("drift") or []
    drifted = ""
    if drift:
        a, b = drift[0], drift[-1]
        drifted = (f" Along the run (`drift/...` in `artifacts/finetune/bmi/live`) the decoded "
                   f"kick time went {fmt(a.get('drift/kick/kick_time_pct'), 1)} -> "
                   f"{fmt(b.get('drift/kick/kick_time_pct'), 1)} %, the kicking-foot peak "
                   f"{fmt(a.get('drift/kick/kick_foot_peak'))} -> "
                   f"{fmt(b.get('drift/kick/kick_foot_peak'))} m and the decoded jump time "
                   f"{fmt(a.get('drift/jump/jump_time_pct'), 1)} -> "
                   f"{fmt(b.get('drift/jump/jump_time_pct'), 1)} % (outer iterations "
                   f"{fmt(a['outer_iteration'], 0)} -> {fmt(b['outer_iteration'], 0)}).")
    return (f"BMI's decoder update (`artifacts/finetune/bmi/summary.json`): the robot-state term "
            f"of eq. 5 went from {fmt(s['decoder_motion_loss_first'], 2)} to "
            f"{fmt(s['decoder_motion_loss_last'], 2)} and the latent term from "
            f"{fmt(s['decoder_latent_loss_first'], 3)} to "
            f"{fmt(s['decoder_latent_loss_last'], 3)}; {stopped}; decoder changed "
            f"{str(s['decoder_changed']).lower()}, encoder changed "
            f"{str(s['encoder_changed']).lower()}; the fine-tuned decodings of 2048 buffer "
            f"windows lie {fmt(s['motion_distance'], 2)} (motion) and "
            f"{fmt(s['latent_distance'], 3)} (latent) from the original ones. The robot-state "
            f"term by state group (first -> last outer iteration): {groups}; at the window's "
            f"last frame (the official code's frame) the same pairs give "
            f"{fmt(s['decoder_motion_loss_last_frame_first'], 2)} -> "
            f"{fmt(s['decoder_motion_loss_last_frame_last'], 2)}.{drifted}")


def evaluation_table(artifacts: Path) -> str:
    """Means over the motions per policy."""
    rows = []
    for p in POLICIES:
        m = read_json(artifacts / f"evaluate/{p}/metrics.json")
        mean = m["mean"]
        rows.append([f"`{p}`", fmt(mean["survival_rate"], 2),
                     fmt(mean["robust_survival_rate"], 2), fmt(mean["mean_time_alive_s"], 1),
                     fmt(mean["tracking_failure_rate"], 2),
                     " / ".join(fmt(v, 3) for v in m["tracking_height_threshold"].values()),
                     fmt(mean["ref_state_mse"]),
                     fmt(mean["data_state_mse"]), fmt(mean["data_joint_rmse"])])
    return table(["policy", "survival", "survival, +5 kg", "time alive (s)",
                  "tracking failures", "at height thresholds: base / feet / hands (m)",
                  "state MSE vs its reference",
                  "state MSE vs dataset", "joint RMSE vs dataset (rad)"], rows)


def table1(report: Path) -> str:
    """The report's Table 1, ours beside the paper's: the report stage's own rendering
    (``artifacts/report/table1.json``, ``bmi.eval.tables.table_markdown``)."""
    return table_markdown(read_json(report / "table1.json"), heading=False).rstrip()


def motions_table(report: Path) -> str:
    """Per motion: survival and tracking failures of each policy."""
    rows = [[r["motion"]] + [fmt(r[f"{p}_survival"], 2) for p in POLICIES]
            + [fmt(r[f"{p}_tracking_failure"], 2) for p in POLICIES]
            for r in read_csv(report / "motions.csv")]
    return table(["motion"] + [f"{p} survival" for p in POLICIES]
                 + [f"{p} tracking failures" for p in POLICIES], rows)


def fidelity_table(report: Path) -> str:
    """The kick and jump motions: dataset, decoded references, policies."""
    by_key = {(r["motion"], r["source"]): r for r in read_csv(report / "fidelity.csv")}
    rows = []
    for motion in FIDELITY_MOTIONS:
        for source in FIDELITY_SOURCES:
            r = by_key.get((motion, source))
            if r is not None:
                rows.append([motion, source, fmt(r["leg_amplitude_ratio"], 2),
                             fmt(r["kick_foot_peak_m"]), fmt(r["kick_time_pct"], 1),
                             fmt(r["jump_time_pct"], 1)])
    return table(["motion", "source", "leg amplitude / dataset", "kicking-foot peak (m)",
                  "kick time %", "jump time %"], rows)


def unseen_table(report: Path) -> str:
    """Per unseen motion and policy: survival, errors against the clip, kick and jump."""
    rows = [[r["motion"], r["policy"], fmt(r["survival_rate"], 2),
             fmt(r["mean_time_alive_s"], 1), fmt(r["state_mse"]),
             fmt(r["reference_state_mse"]), fmt(r["tracking_state_mse"]),
             " / ".join(fmt(r[k], 1) for k in ("kick_time_pct", "decoded_kick_time_pct",
                                               "clip_kick_time_pct")),
             " / ".join(fmt(r[k], 1) for k in ("jump_time_pct", "decoded_jump_time_pct",
                                               "clip_jump_time_pct"))]
            for r in sorted(read_csv(report / "unseen.csv"),
                            key=lambda r: (r["motion"], POLICIES.index(r["policy"])))]
    if not rows:
        return "(no unseen motion: `prepare.retargeted` is not `unseen`)"
    return table(["motion", "policy", "survival", "time alive (s)", "robot vs clip (MSE)",
                  "decoded vs clip (MSE)", "robot vs decoded (MSE)",
                  "kick time %: robot / decoded / clip",
                  "jump time %: robot / decoded / clip"], rows)


def retarget_tables(artifacts: Path) -> str:
    """Plausibility of every retargeted clip, and its distances to FLD's version."""
    path = artifacts / "retarget/validation.json"
    if not path.is_file():
        return "(no retarget stage output)"
    v = read_json(path)

    def cm(x: float) -> str:
        return fmt(round(100 * x, 2) + 0.0, 2)  # + 0.0: no "-0.00"

    rows = [[clip, cm(p["lowest_sole_p10_m"]), cm(p["lowest_sole_min_m"]),
             cm(p["stance_slide_max_m"]), fmt(p["stance_share"], 2),
             fmt(p["joint_speed_max_share_of_limit"], 2), "yes" if p["ok"] else "**no**"]
            for clip, p in v["plausibility"].items()]
    plaus = table(["clip", "lowest sole p10 (cm)", "lowest sole min (cm)",
                   "standing foot slide max (cm/frame)", "stance share",
                   "joint speed max / limit", "plausible"], rows)
    rows = []
    for clip, c in v["versus_fld"].items():
        d, ours, fld = c["distance"], c["ours"], c["fld"]
        rows.append([clip, f"{fmt(d['joint_mean_max_abs_diff'], 2)} ({d['joint_mean_worst']})",
                     fmt(sum(x <= 0.15 for x in d["joint_mean_abs_diff"].values()), 0)
                     + "/18",
                     f"{fmt(ours['base_height_m'])} / {fmt(fld['base_height_m'])}",
                     f"{fmt(ours['forward_speed_mps'], 2)} / {fmt(fld['forward_speed_mps'], 2)}",
                     f"{fmt(ours['kick_time_pct'], 1)} / {fmt(fld['kick_time_pct'], 1)}",
                     f"{fmt(ours['kick_height'])} / {fmt(fld['kick_height'])}",
                     f"{fmt(ours['jump_time_pct'], 1)} / {fmt(fld['jump_time_pct'], 1)}"])
    versus = table(["clip", "largest joint-mean gap (rad)", "joints within 0.15 rad",
                    "base height (m) ours / FLD", "forward speed (m/s)", "kick time %",
                    "kick height (m)", "jump time %"], rows)
    return plaus + "\n\n" + versus


def _motion_count(report: Path) -> int:
    return len(read_csv(report / "motions.csv"))


def results_block(artifacts: Path, report: Path) -> str:
    """The results of one run as Markdown: every table below from ``artifacts`` (the
    stages' outputs), those of the report from ``report`` (its folder)."""
    n = _motion_count(report)
    parts = [
        "**Latent models** (`artifacts/train_latent/*/metrics.json`; errors over the whole "
        "dataset; the decoded ratios replay the references the evaluation tracks):",
        latent_tables(artifacts),
        "**Policy learning** (`summary.json`; first / last: mean over the first / last 5 % "
        "of the iterations; reward: mean return of the last 100 finished episodes; episode "
        "length in policy steps of 0.02 s, out of 1000):",
        training_table(artifacts),
        "Learning curves (`live/plots/`; each cell the mean over the 20 iterations up to "
        "that share of the stage's iterations):",
        learning_curves(artifacts),
        finetune_line(artifacts),
        f"**Evaluation** (`artifacts/evaluate/*/metrics.json`, means over the {n} motions, "
        "deterministic policy, episodes end on falls; tracking failures: share of episodes "
        "in which a tracking termination would have fired at the trained threshold):",
        evaluation_table(artifacts),
        "**Table 1** (`artifacts/report/table1.md`):",
        table1(report),
        "**Per motion** (`artifacts/report/motions.md`):",
        motions_table(report),
        "**Fidelity of the kick and jump references** (`artifacts/report/fidelity.md`; "
        f"all {n} motions there):",
        fidelity_table(report),
        "**Unseen motions** (`artifacts/report/unseen.md`: the retargeted clips, which no "
        "latent model or policy trained on, encoded by each policy's encoder; state errors "
        "against the clip's own 27-d frames):",
        unseen_table(report),
        "**Retargeted clips** (`artifacts/retarget/validation.json`): plausibility of every "
        "kept frame, and the validation against FLD's hand-made version of the same clip "
        "(ours / FLD's, measured by the same functions):",
        retarget_tables(artifacts),
    ]
    return "\n\n".join(parts) + "\n"
