"""A policy's evaluation on a set of motions: rollouts, per-episode and per-motion metrics.

For each motion of a latent buffer, ``episodes_per_motion`` episodes track references
decoded from that motion's windows (``bmi.eval.rollout``), once as trained (no observation
noise, no pushes, nominal mass) and once with ``added_base_mass`` kg on the base
(robustness). Episodes end on falls; tracking failures (the training's tracking
terminations, at the trained threshold) are counted. The decoded references those episodes
tracked are measured with the same metrics by kinematic replay (``bmi.latent.fidelity``),
and both the robot and the decoded references are compared with the motion's own frames.

The same code evaluates the training motions and the unseen ones (motions no latent model
or policy was trained on, encoded by the trained encoder): for those, the environment
normalises the observed latent parameters with the statistics of the buffer the policy was
trained on (``evaluation_env``'s ``trained_buffer``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig
from bmi.data.prepared_dataset import PreparedDataset
from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.eval.dataset_metrics import reference_metrics
from bmi.eval.rollout import Episode, dataset_targets, run_episodes
from bmi.latent.buffer import LatentBuffer, pick_rows
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.fidelity import decoded_metrics
from bmi.motion.metrics import (
    TABLE1_ENTRIES,
    foot_heights,
    leg_amplitude,
    motion_metrics,
    saturation_pct,
    tracking_errors,
    whole_episode_pct,
)
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.ppo import make_ppo
from bmi.robot.constants import BASE_BODY, EFFORT_LIMIT, JOINT_NAMES
from bmi.robot.kinematics import load_model


def eval_env_config(env: EnvConfig, cfg: EvaluateConfig, num_envs: int) -> EnvConfig:
    """The training env without randomisation (noise per ``evaluate.observation_noise``)."""
    dr = dataclasses.replace(env.domain_rand, observation_noise=cfg.observation_noise,
                             added_base_mass=(0.0, 0.0), push_interval_s=0.0)
    return dataclasses.replace(env, num_envs=num_envs, domain_rand=dr,
                               episode_length_s=cfg.episode_length_s)


def evaluation_env(env_cfg: EnvConfig, cfg: EvaluateConfig, pre: PretrainConfig,
                   latent: LatentCheckpoint, buffer: LatentBuffer, policy_data: dict[str, Any],
                   policy_path: Path, num_envs: int,
                   trained_buffer: LatentBuffer | None = None
                   ) -> tuple[TrackingEnv, torch.nn.Module]:
    """The evaluation environment (``eval_env_config``; tracking failures recorded, not
    ending episodes) with the trained policy and the environment's trained learning state,
    held fixed: the tolerances and the curriculum's threshold do not move while evaluating.

    ``buffer`` holds the references' latent parameters. ``trained_buffer``: the buffer the
    policy was trained on, when ``buffer`` is another (unseen motions): the observed
    (f, a, b) are then standardised with its statistics, as in training, and the sampler's
    learned failure rates (of the trained motions) are not loaded.
    Returns the environment and the deterministic policy (the actor's mean)."""
    torch.manual_seed(cfg.seed)
    env = TrackingEnv(eval_env_config(env_cfg, cfg, num_envs), latent, buffer,
                      seed=cfg.seed, device=pre.device, end_on_tracking=False,
                      normalization=trained_buffer)
    alg = make_ppo(env, pre, pre.device)
    ckpt_io.restore(alg, policy_data, policy_path, optimizer=False, env=env,
                    sampler=trained_buffer is None)
    env.tolerances.freeze()
    env.curriculum.freeze()
    return env, alg.get_policy().eval()


def episode_metrics(ep: Episode, heights: np.ndarray, cfg: EvaluateConfig, foot: int,
                    data_target: np.ndarray) -> dict[str, float]:
    """Every metric of one episode; ``heights`` ``(T, 2)`` its feet's sole heights;
    ``data_target`` ``(<= T, 27)`` the motion's own frames from the reference's start."""
    a = ep.arrays
    out = {"alive_s": len(a.qpos) * a.dt, "survived": float(not ep.fell)}
    out |= {f"ref_{k}": v for k, v in tracking_errors(a.state, a.target).items()}
    n = min(len(data_target), len(a.state))
    data_err = tracking_errors(a.state[:n], data_target[:n]) if n else {
        "state_mse": math.nan, "joint_rmse": math.nan, "base_vel_error": math.nan}
    out |= {f"data_{k}": v for k, v in data_err.items()}
    limits = np.array([EFFORT_LIMIT[j] for j in JOINT_NAMES])
    out["torque_saturation_pct"] = saturation_pct(a.torque, limits, cfg.saturation)
    out |= motion_metrics(heights, foot, cfg.kick_height, cfg.jump_height)
    episode_steps = round(cfg.episode_length_s / a.dt)
    for key in ("kick_time", "jump_time"):  # over the whole episode: a fall ends them
        out[f"{key}_episode_pct"] = whole_episode_pct(out[f"{key}_pct"], len(heights),
                                                        episode_steps)
    out["leg_amplitude"] = leg_amplitude(a.state)
    out["tracking_failure"] = float(ep.tracking_failed.any())
    out["tracking_failure_pct"] = 100.0 * float(ep.tracking_failed.mean())
    return out


def finite_mean(rows: list[dict[str, float]], key: str) -> float:
    """Mean of ``key`` over the rows where it is finite (NaN where it never is)."""
    values = [r[key] for r in rows if math.isfinite(r[key])]
    return float(np.mean(values)) if values else math.nan


def motion_summary(episodes: list[dict[str, float]], robust: list[Episode]
                   ) -> dict[str, float]:
    """One motion's figures: the means of its nominal episodes' metrics
    (``episode_metrics``; ``survived`` -> ``survival_rate``, ``alive_s`` ->
    ``mean_time_alive_s``, ``tracking_failure`` -> ``tracking_failure_rate``) and its
    robust episodes' survival and time alive."""
    summary = {k: finite_mean(episodes, k) for k in episodes[0]}
    summary["survival_rate"] = summary.pop("survived")
    summary["mean_time_alive_s"] = summary.pop("alive_s")
    summary["tracking_failure_rate"] = summary.pop("tracking_failure")
    summary["robust_survival_rate"] = float(np.mean([not e.fell for e in robust]))
    summary["robust_mean_time_alive_s"] = float(np.mean([len(e.arrays.qpos) * e.arrays.dt
                                                         for e in robust]))
    return summary


def table1_entries(per_motion: dict[str, dict[str, float]]) -> dict[str, float | None]:
    """``bmi.motion.metrics.TABLE1_ENTRIES`` of one policy's (or reference's) per-motion
    figures; None where the motion or the figure is absent (a decoded reference has no
    survival)."""
    return {name: per_motion.get(motion, {}).get(key)
            for name, (motion, key) in TABLE1_ENTRIES.items()}


def finite_json(value: Any) -> Any:
    """NaN -> None, recursively, so that the result is strict JSON."""
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@dataclass(frozen=True)
class MotionsEvaluation:
    """The evaluation of one policy on one buffer's motions.

    ``per_motion``: motion -> ``motion_summary`` (plus ``kicking_foot``); ``decoded``:
    motion -> the decoded references' figures (``bmi.latent.fidelity.FIDELITY_KEYS`` and
    ``data_state_mse``, their 27-d error against the motion's frames); ``nominal``: the
    nominal episodes; ``foot_heights``: their sole heights over time (one row per step);
    ``reference_heights``: the same of each motion's first episode's decoded reference,
    replayed kinematically, over the whole episode length (columns as ``foot_heights``'s);
    ``base_mass_kg``: the simulated base mass, nominal and robust; ``threshold``: the
    tracking terminations' height thresholds the policy was evaluated at (m; base, feet,
    hands).
    """

    per_motion: dict[str, dict[str, float]]
    decoded: dict[str, dict[str, float]]
    nominal: list[Episode]
    foot_heights: pd.DataFrame
    reference_heights: pd.DataFrame
    base_mass_kg: dict[str, float]
    threshold: dict[str, float]

    @property
    def motions(self) -> list[str]:
        return list(self.per_motion)


def evaluate_motions(env_cfg: EnvConfig, cfg: EvaluateConfig, pre: PretrainConfig,
                     latent: LatentCheckpoint, buffer: LatentBuffer, data: PreparedDataset,
                     policy_data: dict[str, Any], policy_path: Path,
                     trained_buffer: LatentBuffer | None = None) -> MotionsEvaluation:
    """Evaluate the policy on every motion of ``data`` that ``buffer`` encodes (see the
    module docstring). ``data`` holds the frames ``buffer``'s windows come from;
    ``trained_buffer`` as in ``evaluation_env``."""
    motions = [m for m in data.motion_names if m in buffer.motion_names]
    if not motions:
        raise BmiError(f"no motion of the buffer ({', '.join(buffer.motion_names) or 'none'}) "
                       "is in the prepared dataset given with it")
    rows, labels = [], []
    for motion in motions:
        picked = pick_rows(buffer, motion, cfg.episodes_per_motion)
        rows += picked
        labels += [motion] * len(picked)
    env, policy = evaluation_env(env_cfg, cfg, pre, latent, buffer, policy_data, policy_path,
                                 len(rows), trained_buffer)
    nominal = run_episodes(env, policy, rows, labels, 0.0)
    base_mass = {"nominal": float(env.sim.body_mass(BASE_BODY).mean())}  # as simulated
    robust = run_episodes(env, policy, rows, labels, cfg.added_base_mass)
    base_mass["robust"] = float(env.sim.body_mass(BASE_BODY).mean())
    steps, dt, threshold = int(env.max_episode_length), env.dt, env.curriculum.by_group()
    env.close()

    model = load_model()
    target_frame = latent.model.target_frame
    _, feet = reference_metrics(model, data, cfg.kick_height, cfg.jump_height)

    def targets(row: int) -> np.ndarray:
        return dataset_targets(data, buffer, row, target_frame, steps)

    replayed: dict[str, np.ndarray] = {}
    decoded = decoded_metrics(model, latent, buffer, {m: feet[m] for m in motions},
                              cfg.episodes_per_motion, steps, dt, cfg.kick_height,
                              cfg.jump_height, targets, replayed)
    per_motion: dict[str, dict[str, float]] = {}
    curves = []
    for motion in motions:
        rows_m = []
        for k, e in enumerate(e for e in nominal if e.motion == motion):
            heights = foot_heights(model, e.arrays.qpos)
            rows_m.append(episode_metrics(e, heights, cfg, feet[motion],
                                          targets(e.row)))
            curves.append(pd.DataFrame({"motion": motion, "episode": k,
                                        "time_s": (np.arange(len(heights)) + 1) * e.arrays.dt,
                                        "left_foot": heights[:, 0],
                                        "right_foot": heights[:, 1]}))
        per_motion[motion] = motion_summary(rows_m, [e for e in robust if e.motion == motion])
        per_motion[motion]["kicking_foot"] = float(feet[motion])
    return MotionsEvaluation(per_motion, decoded, nominal, pd.concat(curves),
                             _first_references(replayed, dt), base_mass, threshold)


def _first_references(replayed: dict[str, np.ndarray], dt: float) -> pd.DataFrame:
    """Each motion's first replayed reference ``(T, 2)`` of ``replayed`` as rows."""
    if not replayed:
        return pd.DataFrame(columns=["motion", "episode", "time_s", "left_foot", "right_foot"])
    return pd.DataFrame({
        "motion": np.repeat(list(replayed), [len(h[0]) for h in replayed.values()]),
        "episode": 0,
        "time_s": np.concatenate([(np.arange(len(h[0])) + 1) * dt for h in replayed.values()]),
        "left_foot": np.concatenate([h[0][:, 0] for h in replayed.values()]),
        "right_foot": np.concatenate([h[0][:, 1] for h in replayed.values()])})


def overall(per_motion: dict[str, dict[str, float]]) -> dict[str, float]:
    """Every per-motion figure averaged over the motions (``kicking_foot`` aside)."""
    table = pd.DataFrame.from_dict(per_motion, orient="index")
    return {k: float(table[k].mean()) for k in table.columns if k != "kicking_foot"}


def evaluation_result(name: str, cfg: EvaluateConfig, trained: MotionsEvaluation,
                      unseen: MotionsEvaluation | None) -> dict[str, Any]:
    """metrics.json of one policy: Table 1's entries of the policy and of its decoded
    references, the trained threshold and base mass, the means and per-motion figures, and
    the unseen motions' (``{}`` without any)."""
    return {"policy": name, "episodes_per_motion": cfg.episodes_per_motion,
            "table1": table1_entries(trained.per_motion),
            "table1_decoded": table1_entries(trained.decoded),
            "tracking_height_threshold": trained.threshold,
            "base_mass_kg": trained.base_mass_kg, "mean": overall(trained.per_motion),
            "motions": trained.per_motion, "decoded": trained.decoded,
            "unseen": {} if unseen is None else {
                "mean": overall(unseen.per_motion), "motions": unseen.per_motion,
                "decoded": unseen.decoded}}


def summary_line(result: dict[str, Any], trained: MotionsEvaluation,
                 unseen: MotionsEvaluation | None, seconds: float) -> str:
    """The stage's last line: episodes, time, survival, kick and jump against the decoded
    reference's."""
    t1, t1d = result["table1"], result["table1_decoded"]
    return (f"[{result['policy']}] {len(trained.nominal)} + "
            f"{len(unseen.nominal) if unseen else 0} unseen episodes x 2 in {seconds:.0f}s: "
            f"survival {result['mean']['survival_rate']:.2f}, kick time {t1['kick_time_pct']} "
            f"(decoded reference {t1d['kick_time_pct']}), jump time {t1['jump_time_pct']} "
            f"(decoded reference {t1d['jump_time_pct']})"
            + (f"; unseen survival {result['unseen']['mean']['survival_rate']:.2f}"
               if unseen else ""))
