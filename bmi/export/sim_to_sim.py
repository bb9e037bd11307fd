"""Sim-to-sim check: the exported controller against the torch policy in the evaluation env.

On one motion's evaluation episodes (``evaluate.episodes_per_motion`` references, evenly
spaced over its windows, each from its own phase; nominal mass, no noise), the torch
policy runs in ``TrackingEnv`` (``bmi.eval.rollout.run_episodes``) and the ONNX
controller in its torch-free loop (``bmi.export.controller``). Two comparisons:

- **from the same state**: at each of the first ``steps`` steps (1 .. steps) of every
  torch episode, the controller builds its observation from the torch run's robot state,
  last action and reference phase, decodes the target with ``motion.onnx`` and acts with
  ``policy.onnx``: its action and target against the torch run's (the export and the
  torch-free observation, without the chaos of a closed loop);
- **closed loop**: each loop runs its own episodes from the same start; which episodes
  fall (the survival), and how far the actions drift apart over the first ``steps``
  steps (float32 differences of about 1e-6 grow along a trajectory).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig, load_section
from bmi.eval.evaluation import evaluation_env
from bmi.eval.rollout import Episode, run_episodes
from bmi.export.controller import EpisodeResult, ExportedController, robot_state
from bmi.latent.buffer import LatentBuffer, pick_rows
from bmi.latent.checkpoint import load_latent_model
from bmi.rl import checkpoint as ckpt_io

ACTION_TOLERANCE = 1e-4
"""Largest |action difference| allowed over the compared steps."""


def sim_to_sim(export_dir: Path, policy: Path, model: Path, buffer: Path, params: Path,
               motion: str, steps: int = 50) -> dict[str, Any]:
    """Figures of the check on ``motion`` (see the module docstring); ``passed`` when the
    actions agree within ``ACTION_TOLERANCE`` and the same episodes fall."""
    env_cfg = load_section(EnvConfig, params, "env")
    pre = dataclasses.replace(load_section(PretrainConfig, params, "pretrain"), device="cpu")
    cfg = load_section(EvaluateConfig, params, "evaluate")
    refs = LatentBuffer.load(buffer)
    rows = pick_rows(refs, motion, cfg.episodes_per_motion)
    with contextlib.redirect_stdout(io.StringIO()):  # rsl-rl prints its models
        env, actor = evaluation_env(env_cfg, cfg, pre, load_latent_model(model), refs,
                                    ckpt_io.load_policy(policy), policy, len(rows))
    try:
        torch_eps = run_episodes(env, actor, rows, [motion] * len(rows), 0.0)
    finally:
        env.close()
    controller = ExportedController(export_dir)
    try:
        onnx_eps = [controller.run_episode(row) for row in rows]
        return _compare(controller, torch_eps, onnx_eps, motion, steps)
    finally:
        controller.close()


def _compare(controller: ExportedController, torch_eps: list[Episode],
             onnx_eps: list[EpisodeResult], motion: str, steps: int) -> dict[str, Any]:
    same_state, targets, drift, compared = [], [], [], []
    for t_ep, o_ep in zip(torch_eps, onnx_eps, strict=True):
        a = t_ep.arrays
        k = min(steps, len(a.action))
        compared.append(k)
        for t in range(1, k):
            theta = tuple(a.latent[t, i] for i in (1, 2, 3))
            target, _, reference = controller.decode(a.latent[t, 0], theta)
            obs = controller.observation(robot_state(a.qpos[t - 1], a.qvel[t - 1]),
                                         a.qvel[t - 1, 6:], a.action[t - 1], a.latent[t, 0],
                                         theta, reference)
            same_state.append(float(np.abs(controller.act(obs) - a.action[t]).max()))
            targets.append(float(np.abs(target - a.target[t]).max()))
        k = min(k, len(o_ep.action))
        drift.append(float(np.abs(a.action[:k] - o_ep.action[:k]).max()))
    fell_torch = [e.fell for e in torch_eps]
    fell_onnx = [e.fell for e in onnx_eps]
    out = {"motion": motion, "episodes": len(torch_eps), "steps_compared": min(compared),
           "max_action_diff_same_state": max(same_state, default=math.nan),  # NaN: every
           "max_target_diff_same_phase": max(targets, default=math.nan),   # episode fell at once
           "max_action_diff_closed_loop": max(drift),
           "survival_torch": float(np.mean([not f for f in fell_torch])),
           "survival_onnx": float(np.mean([not f for f in fell_onnx])),
           "same_falls": fell_torch == fell_onnx}
    out["passed"] = (out["max_action_diff_same_state"] <= ACTION_TOLERANCE
                     and out["same_falls"])
    return out
