"""Retarget DeepMimic humanoid3d clips and check each one's plausibility; one table.

For clips that are not in the DAG (your own, or other public DeepMimic clips): each clip
is retargeted with the ``retarget`` section of ``--params`` (the packaged default profile
outside a checkout) and checked on every kept frame by the stage's own plausibility
check (``bmi.retarget.validation.plausibility``). Also reported: the largest hip yaw and
abduction, which a leg twisted through itself would show. Prints a Markdown table, or
with ``--json`` one JSON object ``{clip: figures}``; exits 1 when a clip is not plausible.

    python tools/retarget_check.py path/to/humanoid3d_walk.txt path/to/humanoid3d_spin.txt
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from bmi.cli import params_file
from bmi.config import RetargetConfig, load_section
from bmi.errors import BmiError
from bmi.markdown import table
from bmi.retarget.character import load_character
from bmi.retarget.clip import load_clip
from bmi.retarget.fetch import CHARACTER_FILE
from bmi.retarget.retarget import retarget_clip
from bmi.retarget.validation import plausibility
from bmi.robot.constants import JOINT_NAMES
from bmi.robot.kinematics import load_model


def check_clip(cfg: RetargetConfig, clip: Path, character: Path | None = None
               ) -> dict[str, float | bool]:
    """The plausibility figures of one retargeted clip, and its largest hip angles."""
    model = load_model()
    char = load_character(character or clip.parent / CHARACTER_FILE)
    r = retarget_clip(cfg, load_clip(clip, char), char, model)
    out = plausibility(model, r, cfg.dt)
    for joint in ("hip_yaw", "hip_abad"):
        idx = [JOINT_NAMES.index(f"{s}_{joint}") for s in ("left", "right")]
        out[f"max_abs_{joint}_rad"] = float(np.abs(r.qpos[:, 7:][:, idx]).max())
    return out


def _cm(metres: float) -> str:
    return f"{round(100 * metres, 2) + 0.0:.2f}"  # + 0.0: no "-0.00"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("clips", nargs="+", type=Path, help="humanoid3d_*.txt clip files")
    p.add_argument("--character", type=Path,
                   help="the character file (default: character_humanoid3d.txt beside each)")
    p.add_argument("--params", help="its retarget section (default: ./params.yaml, else "
                   "the packaged default profile)")
    p.add_argument("--json", action="store_true", help="one JSON object instead of a table")
    args = p.parse_args(argv)
    try:
        cfg = load_section(RetargetConfig, params_file(args.params, "retarget section"),
                           "retarget")
        results = {c.stem.removeprefix("humanoid3d_"): check_clip(cfg, c, args.character)
                   for c in args.clips}
    except BmiError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(results, indent=1, sort_keys=True))
    else:
        print(table(["clip", "stance slide max (cm/frame)", "lowest sole p10 (cm)",
                     "stance share", "max |hip yaw| (rad)", "max |hip abad| (rad)",
                     "plausible"],
                    [[clip, _cm(r["stance_slide_max_m"]), _cm(r["lowest_sole_p10_m"]),
                      f"{r['stance_share']:.2f}", f"{r['max_abs_hip_yaw_rad']:.2f}",
                      f"{r['max_abs_hip_abad_rad']:.2f}", "yes" if r["ok"] else "**no**"]
                     for clip, r in results.items()]))
    return 0 if all(r["ok"] for r in results.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
