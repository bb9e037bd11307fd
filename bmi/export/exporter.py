"""Write an export folder: a trained policy and its motion generator as ONNX.

    policy.onnx    the actor (observation normaliser included, deterministic mean),
                   through rsl-rl's own exporter: ``obs (1, 103) -> actions (1, 18)``
    motion.onnx    the decoder of the policy's latent model with the phase dynamics
                   (``bmi.export.motion_generator``): ``phase, frequency, amplitude,
                   offset (1, c) -> target (1, 27), next_phase (1, c)``
    motions.npz    the latent buffer's rows (phase, frequency, amplitude, offset,
                   motion id) and the motion names: the references a user can start
    metadata.json  what a controller needs besides (``METADATA_KEYS``): the observation
                   layout with its scales and order, the action scale and clip, the
                   default pose, PD gains, control and physics steps, the joint names in
                   MJCF order, the terminations, and the params and SHA-256 of the
                   artifacts it came from
    robot.xml      the MuJoCo model the policy was trained on

The folder is written under a temporary name and renamed when complete.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import logging
import shutil
import warnings
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import torch
from rsl_rl.runners import OnPolicyRunner

from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig, load_section, to_dict
from bmi.env.tracking_env import RESET_CLEARANCE
from bmi.errors import BmiError
from bmi.eval.evaluation import evaluation_env
from bmi.export.controller import FORMAT
from bmi.export.motion_generator import MotionGenerator
from bmi.io import atomic_dir, sha256
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model
from bmi.rl import checkpoint as ckpt_io
from bmi.robot.constants import JOINT_NAMES, MJCF_PATH

FILES = ("policy.onnx", "motion.onnx", "motions.npz", "metadata.json", "robot.xml")
METADATA_KEYS = ("format", "policy", "motion", "observation", "action", "robot",
                 "termination", "reset", "evaluate", "sources", "params")


class _Runner:
    """What ``OnPolicyRunner.export_policy_to_onnx`` reads of a runner: ``alg.get_policy()``."""

    def __init__(self, policy: torch.nn.Module) -> None:
        self.alg = self
        self._policy = policy

    def get_policy(self) -> torch.nn.Module:
        return self._policy


def export(policy: Path, model: Path, buffer: Path, params: Path, out: Path) -> dict[str, Any]:
    """Write the export folder ``out`` (see the module docstring); its metadata."""
    # the exporter logs each operator library it does not find (torchvision's)
    logging.getLogger("torch.onnx._internal.exporter._registration").setLevel(logging.ERROR)
    env_cfg = load_section(EnvConfig, params, "env")
    pre = load_section(PretrainConfig, params, "pretrain")
    eval_cfg = load_section(EvaluateConfig, params, "evaluate")
    latent = load_latent_model(model)
    refs = LatentBuffer.load(buffer)
    data = ckpt_io.load_policy(policy)
    cpu = dataclasses.replace(pre, device="cpu")
    with contextlib.redirect_stdout(io.StringIO()):  # rsl-rl prints its models
        env, actor = evaluation_env(env_cfg, eval_cfg, cpu, latent, refs, data, policy, 1)
    try:
        meta = metadata(env, env_cfg, eval_cfg, {"policy": policy, "model": model,
                                                 "buffer": buffer, "params": params})
        meta["params"] = {"env": to_dict(env_cfg), "pretrain": to_dict(pre),
                          "evaluate": to_dict(eval_cfg)}
        generator = MotionGenerator(latent, env.dt, env.reference_frames)
        with atomic_dir(out) as tmp:
            with contextlib.redirect_stdout(io.StringIO()), torch.no_grad(), \
                    warnings.catch_warnings():  # the tracers' notes on constant shapes
                warnings.simplefilter("ignore", torch.jit.TracerWarning)
                warnings.simplefilter("ignore", FutureWarning)
                OnPolicyRunner.export_policy_to_onnx(_Runner(actor), str(tmp))  # type: ignore[arg-type]
                torch.onnx.export(generator, generator.dummy_inputs(), str(tmp / "motion.onnx"),
                                  input_names=list(generator.input_names),
                                  output_names=list(generator.output_names),
                                  opset_version=18, dynamo=True,
                                  external_data=False)
            _inline(tmp / "policy.onnx")
            p = refs.params
            np.savez(tmp / "motions.npz", phase=p.phase.numpy().astype(np.float32),
                     frequency=p.frequency.numpy().astype(np.float32),
                     amplitude=p.amplitude.numpy().astype(np.float32),
                     offset=p.offset.numpy().astype(np.float32),
                     motion_id=refs.motion_id.numpy().astype(np.int64),
                     motion_names=np.array(refs.motion_names))
            shutil.copyfile(MJCF_PATH, tmp / "robot.xml")
            (tmp / "metadata.json").write_text(json.dumps(meta, indent=1) + "\n")
    finally:
        env.close()
    return meta


def _inline(path: Path) -> None:
    """One self-contained ONNX file: weights the exporter put beside it go inside."""
    import onnx

    extra = path.with_name(path.name + ".data")
    if extra.exists():
        onnx.save_model(onnx.load(str(path)), str(path), save_as_external_data=False)
        extra.unlink()


def metadata(env: Any, cfg: EnvConfig, eval_cfg: EvaluateConfig,
             sources: dict[str, Path]) -> dict[str, Any]:
    """The export's ``metadata.json`` but its params (see the module docstring)."""
    model = env._model
    refs = env.references
    o, t = cfg.observation, cfg.termination
    layout = [[name, s.start, s.stop] for name, s in env.obs_layout.items()]
    joints = [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)]
    if joints != list(JOINT_NAMES):
        raise BmiError("the robot model's actuators are not in JOINT_NAMES order")
    return {
        "format": FORMAT,
        "policy": {"file": "policy.onnx", "input": "obs", "output": "actions",
                   "obs_dim": env.num_obs, "actions": env.num_actions},
        "motion": {"file": "motion.onnx", "inputs": list(MotionGenerator.input_names),
                   "outputs": ["target", "next_phase", *(["reference"] if env.reference_frames
                                                        else [])],
                   "latent_channels": refs.channels, "state_dim": 27,
                   "references": "motions.npz"},
        "observation": {
            "layout": layout,
            "formula": "[v * lin_vel_scale, w * ang_vel_scale, g, q - default_joint_pos, "
                       "qdot * joint_vel_scale, last_action, sin(2 pi phase), "
                       "cos(2 pi phase), (theta - theta_mean) / theta_std, then for each "
                       "reference frame: v_ref * lin_vel_scale, w_ref * ang_vel_scale, "
                       "g_ref, q_ref - default_joint_pos], clipped to +-clip; v, w, g in "
                       "the base frame; theta = (f, a, b); reference frames: motion.onnx's "
                       "'reference' output",
            "reference_frames": list(env.reference_frames),
            "lin_vel_scale": o.lin_vel_scale, "ang_vel_scale": o.ang_vel_scale,
            "joint_vel_scale": o.joint_vel_scale, "clip": o.clip,
            "theta_mean": refs.theta_mean.tolist(), "theta_std": refs.theta_std.tolist()},
        "action": {"scale": cfg.action_scale, "clip": cfg.action_clip,
                   "offset": cfg.action_offset,
                   "pd_target": "offset + scale * clip(action); offset: default_joint_pos "
                                "(default) or the target's joints (reference)"},
        "robot": {"mjcf": "robot.xml", "joint_names": joints,
                  "default_joint_pos": env.default_joint_pos.tolist(),
                  "kp": model.actuator_gainprm[:, 0].tolist(),
                  "kd": (-model.actuator_biasprm[:, 2]).tolist(),
                  "control_dt": env.dt, "physics_dt": float(model.opt.timestep),
                  "decimation": cfg.decimation},
        "termination": {"min_base_height": t.min_base_height, "max_tilt": t.max_tilt,
                        "base_contact": t.base_contact},
        "reset": {"clearance": RESET_CLEARANCE,
                  "state": "joints = clip(target joints, ranges), zero joint velocity; "
                           "base: zero yaw with the target's gravity, the target's "
                           "velocities, lowest sole corner at clearance"},
        "evaluate": {"episode_length_s": eval_cfg.episode_length_s,
                     "episodes_per_motion": eval_cfg.episodes_per_motion,
                     "seed": eval_cfg.seed},
        "sources": {k: {"path": str(v), "sha256": sha256(v)} for k, v in sources.items()},
        "mujoco": mujoco.__version__,
    }
