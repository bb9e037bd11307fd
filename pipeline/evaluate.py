"""Stage evaluate@<policy>: every motion, K episodes, deterministic policy; metrics and MCAP.

For each of the motions, ``evaluate.episodes_per_motion`` episodes track references
decoded from that motion's windows of the policy's buffer (``bmi.eval.rollout``), once
as trained (no observation noise, no pushes, nominal mass) and once with
``evaluate.added_base_mass`` kg on the base (robustness). Episodes end on falls; tracking
failures (the training's tracking terminations, at the trained threshold) are counted.
The same metrics are computed for the decoded references those episodes tracked, by
kinematic replay (``bmi.eval.fidelity``): what the policy was asked to do. Outputs:
``metrics.json`` (per motion and averaged, policy and decoded reference; the paper's
Table 1 entries), ``per_motion.csv``, one MCAP file per motion (its first nominal
episode) and, with ``evaluate.video``, a GIF per motion.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig, load_section
from bmi.data.prepared import PreparedDataset
from bmi.env.tracking_env import TrackingEnv
from bmi.eval import metrics as M
from bmi.eval.fidelity import decoded_metrics
from bmi.eval.mcap_log import write_episode
from bmi.eval.reference import reference_metrics
from bmi.eval.rollout import Episode, dataset_targets, run_episodes
from bmi.io import atomic_dir, sha256, write_json
from bmi.latent.buffer import LatentBuffer, pick_rows
from bmi.latent.checkpoint import LatentCheckpoint, load_latent_model
from bmi.perf import tune_allocator
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.ppo import make_ppo
from bmi.robot.constants import BASE_BODY, EFFORT_LIMIT, JOINT_NAMES
from bmi.robot.kinematics import load_model
from bmi.stage import parser, run


def eval_env_config(env: EnvConfig, cfg: EvaluateConfig, num_envs: int) -> EnvConfig:
    """The training env without randomisation (noise per ``evaluate.observation_noise``)."""
    dr = dataclasses.replace(env.domain_rand, observation_noise=cfg.observation_noise,
                             added_base_mass=(0.0, 0.0), push_interval_s=0.0)
    return dataclasses.replace(env, num_envs=num_envs, domain_rand=dr,
                               episode_length_s=cfg.episode_length_s)


def evaluation_env(env_cfg: EnvConfig, cfg: EvaluateConfig, pre: PretrainConfig,
                   latent: LatentCheckpoint, buffer: LatentBuffer, policy_data: dict[str, Any],
                   policy_path: Path, num_envs: int) -> tuple[TrackingEnv, torch.nn.Module]:
    """The evaluation environment (``eval_env_config``; tracking failures recorded, not
    ending episodes) with the trained policy and the environment's trained learning state,
    held fixed: the tolerances and the curriculum's threshold do not move while evaluating.
    Returns the environment and the deterministic policy (the actor's mean)."""
    torch.manual_seed(cfg.seed)
    env = TrackingEnv(eval_env_config(env_cfg, cfg, num_envs), latent, buffer,
                      seed=cfg.seed, device=pre.device, end_on_tracking=False)
    alg = make_ppo(env, pre, pre.device)
    ckpt_io.restore(alg, policy_data, policy_path, optimizer=False, env=env)
    env.tolerances.freeze()
    env.curriculum.freeze()
    return env, alg.get_policy().eval()


def episode_metrics(ep: Episode, heights: np.ndarray, cfg: EvaluateConfig, foot: int,
                    data_target: np.ndarray) -> dict[str, float]:
    """Every metric of one episode; ``heights`` ``(T, 2)`` its feet's sole heights."""
    a = ep.arrays
    out = {"alive_s": len(a.qpos) * a.dt, "survived": float(not ep.fell)}
    out |= {f"ref_{k}": v for k, v in M.tracking_errors(a.state, a.target).items()}
    n = min(len(data_target), len(a.state))
    data_err = M.tracking_errors(a.state[:n], data_target[:n]) if n else {
        "state_mse": math.nan, "joint_rmse": math.nan, "base_vel_error": math.nan}
    out |= {f"data_{k}": v for k, v in data_err.items()}
    limits = np.array([EFFORT_LIMIT[j] for j in JOINT_NAMES])
    out["torque_saturation_pct"] = M.saturation_pct(a.torque, limits, cfg.saturation)
    out |= M.motion_metrics(heights, foot, cfg.kick_height, cfg.jump_height)
    out["leg_amplitude"] = M.leg_amplitude(a.state)
    out["tracking_failure"] = float(ep.tracking_failed.any())
    out["tracking_failure_pct"] = 100.0 * float(ep.tracking_failed.mean())
    return out


def _mean(rows: list[dict[str, float]], key: str) -> float:
    values = [r[key] for r in rows if math.isfinite(r[key])]
    return float(np.mean(values)) if values else math.nan


def main(argv: list[str] | None = None) -> None:
    p = parser(__doc__)
    p.add_argument("--name", required=True, help="policy name: fld, scae or bmi")
    p.add_argument("--policy", required=True, type=Path)
    p.add_argument("--model", required=True, type=Path, help="its latent model")
    p.add_argument("--buffer", required=True, type=Path, help="its latent buffer")
    p.add_argument("--prepared", required=True, type=Path)
    p.add_argument("--out", required=True, type=Path)
    args = p.parse_args(argv)
    env_cfg = load_section(EnvConfig, args.params, "env")
    pre = load_section(PretrainConfig, args.params, "pretrain")
    cfg = load_section(EvaluateConfig, args.params, "evaluate")
    latent, buffer = load_latent_model(args.model), LatentBuffer.load(args.buffer)
    latent = latent.to(pre.device)  # where the environment decodes
    policy_data = ckpt_io.load_policy(args.policy)
    data = PreparedDataset.load(args.prepared)
    tune_allocator()
    start = time.perf_counter()

    motions = [m for m in data.motion_names if m in buffer.motion_names]
    rows, labels = [], []
    for motion in motions:
        picked = pick_rows(buffer, motion, cfg.episodes_per_motion)
        rows += picked
        labels += [motion] * len(picked)
    env, policy = evaluation_env(env_cfg, cfg, pre, latent, buffer, policy_data, args.policy,
                                 len(rows))
    nominal = run_episodes(env, policy, rows, labels, 0.0)
    base_mass = {"nominal": float(env.sim.body_mass(BASE_BODY).mean())}  # as simulated
    robust = run_episodes(env, policy, rows, labels, cfg.added_base_mass)
    base_mass["robust"] = float(env.sim.body_mass(BASE_BODY).mean())
    env.close()

    model = load_model()
    _, feet = reference_metrics(model, data, cfg.kick_height, cfg.jump_height)
    decoded = decoded_metrics(model, latent, buffer, {m: feet[m] for m in motions},
                              cfg.episodes_per_motion, int(env.max_episode_length), env.dt,
                              cfg.kick_height, cfg.jump_height)
    per_motion: dict[str, dict[str, float]] = {}
    curves = []
    for motion in motions:
        eps = [e for e in nominal if e.motion == motion]
        rows_m = []
        for k, e in enumerate(eps):
            heights = M.foot_heights(model, e.arrays.qpos)
            target = dataset_targets(data, buffer, e.row, latent.model.target_frame,
                                     len(e.arrays.qpos))
            rows_m.append(episode_metrics(e, heights, cfg, feet[motion], target))
            curves.append(pd.DataFrame({"motion": motion, "episode": k,
                                        "time_s": (np.arange(len(heights)) + 1) * e.arrays.dt,
                                        "left_foot": heights[:, 0],
                                        "right_foot": heights[:, 1]}))
        summary = {k: _mean(rows_m, k) for k in rows_m[0]}
        summary["survival_rate"] = summary.pop("survived")
        summary["mean_time_alive_s"] = summary.pop("alive_s")
        summary["tracking_failure_rate"] = summary.pop("tracking_failure")
        hard = [e for e in robust if e.motion == motion]
        summary["robust_survival_rate"] = float(np.mean([not e.fell for e in hard]))
        summary["robust_mean_time_alive_s"] = float(np.mean([len(e.arrays.qpos) * e.arrays.dt
                                                             for e in hard]))
        summary["kicking_foot"] = float(feet[motion])
        per_motion[motion] = summary

    table = pd.DataFrame.from_dict(per_motion, orient="index")
    table.index.name = "motion"
    overall = {k: float(table[k].mean()) for k in table.columns if k != "kicking_foot"}
    result = {"policy": args.name, "episodes_per_motion": cfg.episodes_per_motion,
              "table1": _table1(per_motion), "table1_decoded": _table1(decoded),
              "tracking_height_threshold": env.curriculum.threshold,
              "base_mass_kg": base_mass,
              "mean": overall, "motions": per_motion, "decoded": decoded}
    with atomic_dir(args.out / "mcap") as folder:
        for motion in motions:
            first = next(e for e in nominal if e.motion == motion)
            write_episode(folder / f"{motion}.mcap", model, first.arrays, {
                "policy": args.name, "motion": motion, "buffer_row": str(first.row),
                "steps": str(len(first.arrays.qpos)), "fell": str(first.fell),
                "policy_sha256": sha256(args.policy)})
    with atomic_dir(args.out / "video") as folder:
        _videos(folder, cfg, motions, nominal)
    with atomic_dir(args.out / "csv") as folder:
        table.to_csv(folder / "per_motion.csv", float_format="%.6g")
        pd.concat(curves).to_csv(folder / "foot_heights.csv", index=False,
                                 float_format="%.5g")
    write_json(args.out / "metrics.json", _finite(result))
    t1, t1d = result["table1"], result["table1_decoded"]
    print(f"[{args.name}] {len(rows)} episodes x 2 in {time.perf_counter() - start:.0f}s: "
          f"survival {overall['survival_rate']:.2f}, kick time {t1['kick_time_pct']} "
          f"(decoded reference {t1d['kick_time_pct']}), jump time {t1['jump_time_pct']} "
          f"(decoded reference {t1d['jump_time_pct']})")


def _table1(per_motion: dict[str, dict[str, float]]) -> dict[str, float | None]:
    return {"kick_time_pct": per_motion.get("kick", {}).get("kick_time_pct"),
            "kick_height": per_motion.get("kick", {}).get("kick_height"),
            "jump_time_pct": per_motion.get("jump", {}).get("jump_time_pct")}


def _videos(folder: Path, cfg: EvaluateConfig, motions: list[str],
            episodes: list[Episode]) -> None:
    if not cfg.video:
        (folder / "SKIPPED.txt").write_text("videos are off (params key evaluate.video)\n")
        return
    from bmi.view.show import headless

    for motion in motions:
        first = next(e for e in episodes if e.motion == motion)
        written, message = headless(first.arrays.qpos, 1.0 / first.arrays.dt,
                                    folder / f"{motion}.gif", every=2)
        print(message)
        if not written:
            (folder / "SKIPPED.txt").write_text(message + "\n")
            return


def _finite(value: Any) -> Any:
    """NaN -> None, so metrics.json is strict JSON."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


if __name__ == "__main__":
    run(main)
