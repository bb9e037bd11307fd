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

import argparse
import time
from pathlib import Path

from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig, load_section
from bmi.data.prepared_dataset import PreparedDataset
from bmi.eval.episode_files import write_evaluation
from bmi.eval.evaluation import evaluate_motions, evaluation_result, summary_line
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model
from bmi.perf import tune_allocator
from bmi.rl import checkpoint as ckpt_io
from bmi.robot.kinematics import load_model
from bmi.stage import parser, run


def _parser() -> argparse.ArgumentParser:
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
    return p


def main(argv: list[str] | None = None) -> None:
    args = _parser().parse_args(argv)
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
    result = evaluation_result(args.name, cfg, trained, unseen)
    write_evaluation(args.out, load_model(), cfg, args.name, args.policy, trained, unseen,
                     result)
    print(summary_line(result, trained, unseen, time.perf_counter() - start))


if __name__ == "__main__":
    run(main)
