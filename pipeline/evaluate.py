"""Stage evaluate@<policy>: every motion, K episodes, deterministic policy; metrics and MCAP.

``bmi.eval.evaluation`` evaluates the policy on the motions it was trained on (its
buffer's) and on the unseen motions (``--unseen-buffer``: motions no latent model or
policy trained on, encoded by the same encoder), with the same episodes and metrics:
rollouts as trained and with ``evaluate.added_base_mass`` kg on the base, the decoded
references measured alike, the robot and the references compared with the motion's own
frames. Outputs: ``metrics.json`` (per motion and averaged, policy and decoded reference;
the paper's Table 1 entries; the unseen motions under ``unseen``), ``csv/per_motion.csv``
and ``csv/unseen.csv``, one MCAP file per motion (its first nominal episode; unseen
motions in ``mcap/unseen/``) and, with ``evaluate.video``, a GIF per motion.
"""

from __future__ import annotations

import time
from pathlib import Path

import pandas as pd

from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig, load_section
from bmi.data.prepared_dataset import PreparedDataset
from bmi.eval.episode_files import write_mcaps, write_videos
from bmi.eval.evaluation import evaluate_motions, finite_json, overall, table1_entries
from bmi.io import atomic_dir, sha256, write_json
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model
from bmi.perf import tune_allocator
from bmi.rl import checkpoint as ckpt_io
from bmi.robot.kinematics import load_model
from bmi.stage import parser, run


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--name", required=True, help="policy name: fld, scae or bmi")
    p.add_argument("--policy", required=True, type=Path)
    p.add_argument("--model", required=True, type=Path, help="its latent model")
    p.add_argument("--buffer", required=True, type=Path, help="its latent buffer")
    p.add_argument("--unseen-buffer", required=True, type=Path,
                   help="the unseen motions' latent buffer (same encoder)")
    p.add_argument("--prepared", required=True, type=Path, help="the training motions")
    p.add_argument("--unseen", required=True, type=Path, help="the unseen motions")
    p.add_argument("--out", required=True, type=Path)
    args = p.parse_args(argv)
    env_cfg = load_section(EnvConfig, args.params, "env")
    pre = load_section(PretrainConfig, args.params, "pretrain")
    cfg = load_section(EvaluateConfig, args.params, "evaluate")
    latent, buffer = load_latent_model(args.model), LatentBuffer.load(args.buffer)
    unseen_buffer = LatentBuffer.load(args.unseen_buffer)
    latent = latent.to(pre.device)  # where the environment decodes
    policy_data = ckpt_io.load_policy(args.policy)
    data = PreparedDataset.load(args.prepared)
    unseen_data = PreparedDataset.load(args.unseen)
    tune_allocator()
    start = time.perf_counter()

    trained = evaluate_motions(env_cfg, cfg, pre, latent, buffer, data, policy_data,
                               args.policy)
    unseen = (evaluate_motions(env_cfg, cfg, pre, latent, unseen_buffer, unseen_data,
                               policy_data, args.policy, trained_buffer=buffer)
              if len(unseen_buffer.motion_id) else None)
    result = {"policy": args.name, "episodes_per_motion": cfg.episodes_per_motion,
              "table1": table1_entries(trained.per_motion),
              "table1_decoded": table1_entries(trained.decoded),
              "tracking_height_threshold": trained.threshold,
              "base_mass_kg": trained.base_mass_kg, "mean": overall(trained.per_motion),
              "motions": trained.per_motion, "decoded": trained.decoded,
              "unseen": {} if unseen is None else {
                  "mean": overall(unseen.per_motion), "motions": unseen.per_motion,
                  "decoded": unseen.decoded}}
    model = load_model()
    with atomic_dir(args.out / "mcap") as folder:
        digest = sha256(args.policy)
        write_mcaps(folder, model, trained.motions, trained.nominal, args.name, digest)
        if unseen is not None:
            write_mcaps(folder / "unseen", model, unseen.motions, unseen.nominal, args.name,
                        digest)
    with atomic_dir(args.out / "video") as folder:
        write_videos(folder, cfg, trained.motions, trained.nominal)
    with atomic_dir(args.out / "csv") as folder:
        _table(trained.per_motion).to_csv(folder / "per_motion.csv", float_format="%.6g")
        trained.foot_heights.to_csv(folder / "foot_heights.csv", index=False,
                                    float_format="%.5g")
        _table(unseen.per_motion if unseen else {}).to_csv(folder / "unseen.csv",
                                                           float_format="%.6g")
    write_json(args.out / "metrics.json", finite_json(result))
    t1, t1d = result["table1"], result["table1_decoded"]
    print(f"[{args.name}] {len(trained.nominal)} + "
          f"{len(unseen.nominal) if unseen else 0} unseen episodes x 2 in "
          f"{time.perf_counter() - start:.0f}s: survival {result['mean']['survival_rate']:.2f}"
          f", kick time {t1['kick_time_pct']} (decoded reference {t1d['kick_time_pct']}), "
          f"jump time {t1['jump_time_pct']} (decoded reference {t1d['jump_time_pct']})"
          + (f"; unseen survival {result['unseen']['mean']['survival_rate']:.2f}"
             if unseen else ""))


def _table(per_motion: dict[str, dict[str, float]]) -> pd.DataFrame:
    table = pd.DataFrame.from_dict(per_motion, orient="index")
    table.index.name = "motion"
    return table


if __name__ == "__main__":
    run(main)
