"""Stage retarget: DeepMimic clips onto the MIT Humanoid, in the dataset's format, checked
for plausibility and validated against FLD's hand-made versions of the same clips."""

from __future__ import annotations

from pathlib import Path

from bmi.config import EvaluateConfig, RetargetConfig, load_section, to_dict
from bmi.data.fetch import motion_filename
from bmi.io import atomic_dir, save_tensors, sha256, write_json, write_yaml
from bmi.retarget.run import retarget_all, validation_report
from bmi.stage import parser, run


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--mocap", required=True, type=Path, help="folder of the clips")
    p.add_argument("--dataset", required=True, type=Path, help="FLD's motion files")
    p.add_argument("--out", required=True, type=Path)
    args = p.parse_args(argv)
    cfg = load_section(RetargetConfig, args.params, "retarget")
    ev = load_section(EvaluateConfig, args.params, "evaluate")
    results = retarget_all(cfg, args.mocap)
    with atomic_dir(args.out) as tmp:
        manifest = []  # a list: the clips' order is the motions' order in every stage
        for clip, r in results.items():
            file = Path("motions") / motion_filename(r.name)
            (tmp / "motions").mkdir(exist_ok=True)
            save_tensors(tmp / file, r.motion)
            manifest.append({"name": r.name, "clip": clip, "file": str(file),
                             "sha256": sha256(tmp / file), "shape": list(r.motion.shape)})
        report = validation_report(cfg, results, args.dataset, ev.kick_height,
                                   ev.jump_height, tmp / "figures")
        write_json(tmp / "manifest.json", {"motions": manifest})
        write_json(tmp / "validation.json", report)
        write_yaml(tmp / "params.yaml", {"retarget": to_dict(cfg)})
    bad = [c for c, v in report["plausibility"].items() if not v["ok"]]
    print(f"retargeted {len(results)} clips -> {args.out}"
          + (f"; implausible: {', '.join(bad)} (see validation.json)" if bad else
             ", every frame plausible"))


if __name__ == "__main__":
    run(main)
