"""The report's tables: the paper's Table 1 beside ours, reference fidelity, per-motion
survival and tracking, and the unseen motions; from the evaluations' ``metrics.json``.

``POLICIES`` are the evaluated policies, ``DECODERS`` the latent models whose references
they track (``control`` and ``bmi_scae_refs`` track SCAE's); ``PAPER_TABLE1`` the
paper's published values.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bmi import markdown
from bmi.data.prepared_dataset import PreparedDataset
from bmi.errors import BmiError
from bmi.latent.fidelity import sequence_fidelity
from bmi.motion.metrics import TABLE1_ENTRIES

POLICIES = ("fld", "scae", "control", "bmi", "bmi_scae_refs")
"""``fld`` and ``scae``: pretrained; ``control``: SCAE's policy after the fine-tuning
loop's PPO budget with the decoder fixed (the control); ``bmi``: the fine-tuned policy on
its fine-tuned references; ``bmi_scae_refs``: the same policy on SCAE's original references
(the official evaluation's protocol)."""
DECODERS = ("fld", "scae", "bmi")
"""The evaluations whose decoded references are Table 1's ``decoded_<name>`` rows."""
TABLE1_COLUMNS = {"kick_time_pct": "kick_time_pct", "kick_height": "kick_height_m",
                  "jump_time_pct": "jump_time_pct",
                  "kick_time_episode_pct": "kick_time_episode_pct",
                  "jump_time_episode_pct": "jump_time_episode_pct",
                  "kick_survival": "kick_survival", "jump_survival": "jump_survival"}
"""``TABLE1_ENTRIES`` -> Table 1's column."""
PAPER_TABLE1 = {  # Zhao et al., CoRL 2024, Table 1
    "fld": {"kick_time_pct": 64.4, "kick_height_m": 0.157, "jump_time_pct": 32.5},
    "scae": {"kick_time_pct": 61.2, "kick_height_m": 0.152, "jump_time_pct": 36.2},
    "bmi": {"kick_time_pct": 71.3, "kick_height_m": 0.164, "jump_time_pct": 35.2},
}


def load_metrics(path: Path) -> dict:
    """An evaluation's ``metrics.json``; a missing or broken file is one clear error."""
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise BmiError(f"{path}: evaluation metrics not found") from None
    except json.JSONDecodeError as exc:
        raise BmiError(f"{path}: not valid JSON ({exc})") from None


def _row(name: str, motions: dict[str, dict[str, float]], policy: bool) -> dict[str, object]:
    """One Table 1 row. A reference (the dataset's or a decoded one) does not fall: its
    whole-episode times are its times and it has no survival figure."""
    row: dict[str, object] = {"policy": name}
    for entry, column in TABLE1_COLUMNS.items():
        motion, key = TABLE1_ENTRIES[entry]
        if not policy and entry.endswith("_episode_pct"):
            key = key.replace("_episode_pct", "_pct")
        row[column] = (motions[motion].get(key) if policy or "survival" not in entry
                       else None)
    return row


def table1(reference: dict[str, dict[str, float]], results: dict[str, dict]) -> pd.DataFrame:
    """Rows reference, decoded_<name> for each of ``DECODERS``, then ``POLICIES``."""
    rows = [_row("reference", reference, policy=False)]
    rows += [_row(f"decoded_{name}", results[name]["decoded"], policy=False)
             for name in DECODERS]
    rows += [_row(name, results[name]["motions"], policy=True) for name in POLICIES]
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
    ``decoded_<name>`` of ``DECODERS`` and each policy."""
    rows = []
    for motion in results[POLICIES[0]]["motions"]:
        sources = [("dataset", reference[motion]), ("dataset_replayed", replayed[motion])]
        sources += [(f"decoded_{n}", results[n]["decoded"][motion]) for n in DECODERS]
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


def _plain(value: object) -> object:
    """A cell as JSON: numbers as Python floats or ints, NaN and None as None."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return None if np.isnan(value) else float(value)
    return value


def table_data(frame: pd.DataFrame, title: str, note: str) -> dict[str, Any]:
    """A report table as JSON-ready data: ``title``, ``note``, ``columns`` and ``rows``
    (one list of cells per row, numbers as floats or ints, a missing figure as None)."""
    rows = [[_plain(row[c]) for c in frame.columns] for _, row in frame.iterrows()]
    return {"title": title, "note": note, "columns": [str(c) for c in frame.columns],
            "rows": rows}


def table_markdown(data: dict[str, Any], heading: bool = True) -> str:
    """The one Markdown rendering of a report table (``table_data``): ``# title`` (with
    ``heading``), the note, then the table; floats with 3 decimals, a missing figure blank.
    The report stage writes it; the docs splice it (``tools/report_blocks.py``)."""
    def cell(v: object) -> str:
        if v is None:
            return ""
        return f"{v:.3f}" if isinstance(v, float) else str(v)

    body = f"{data['note']}\n\n" + markdown.table(
        data["columns"], [[cell(v) for v in row] for row in data["rows"]]) + "\n"
    return f"# {data['title']}\n\n{body}" if heading else body


def markdown_table(frame: pd.DataFrame, title: str, note: str) -> str:
    """``table_markdown`` of ``frame``."""
    return table_markdown(table_data(frame, title, note))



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



UNSEEN_TABLE_COLUMNS = (
    "policy", "motion", "survival_rate", "mean_time_alive_s", "robust_survival_rate",
    "tracking_failure_rate", "state_mse", "reference_state_mse", "tracking_state_mse",
    "kick_time_pct", "kick_height", "jump_time_pct", "decoded_kick_time_pct",
    "decoded_kick_height", "decoded_jump_time_pct", "clip_kick_time_pct", "clip_kick_height",
    "clip_jump_time_pct")


def unseen_table(clips: dict[str, dict[str, float]], results: dict[str, dict]
                 ) -> pd.DataFrame:
    """One row per (policy, unseen motion). ``clips``: each motion's own figures
    (``bmi.eval.dataset_metrics.reference_metrics`` of the unseen frames); ``results``: policy ->
    its ``metrics.json``, whose ``unseen`` part holds ``motions`` and ``decoded``.

    Columns: the policy's survival, time alive, robust survival and tracking failures;
    ``state_mse`` (the robot against the motion's own 27-d states), ``reference_state_mse``
    (the decoded references against them: what the latent space carries of the motion),
    ``tracking_state_mse`` (the robot against its decoded reference); kick and jump figures
    of the policy, of its decoded references (``decoded_*``) and of the motion (``clip_*``).
    """
    rows = []
    for name in POLICIES:
        part = results[name].get("unseen") or {}
        for motion, m in part.get("motions", {}).items():
            d = part["decoded"][motion]
            rows.append({"policy": name, "motion": motion,
                         "survival_rate": m["survival_rate"],
                         "mean_time_alive_s": m["mean_time_alive_s"],
                         "robust_survival_rate": m["robust_survival_rate"],
                         "tracking_failure_rate": m["tracking_failure_rate"],
                         "state_mse": m["data_state_mse"],
                         "reference_state_mse": d["data_state_mse"],
                         "tracking_state_mse": m["ref_state_mse"],
                         **{k: m[k] for k in ("kick_time_pct", "kick_height", "jump_time_pct")},
                         **{f"decoded_{k}": d[k] for k in ("kick_time_pct", "kick_height",
                                                           "jump_time_pct")},
                         **{f"clip_{k}": clips[motion][k] for k in ("kick_time_pct",
                                                                     "kick_height",
                                                                     "jump_time_pct")}})
    return pd.DataFrame(rows, columns=UNSEEN_TABLE_COLUMNS)

