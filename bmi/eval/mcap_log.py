"""One evaluation episode as an MCAP file that opens in Foxglove.

Written with Foxglove's SDK (``foxglove-sdk``: its MCAP writer, zstd chunks with CRCs).
Sim time is the log time (ns). The robot's own channels are JSON with the JSON schemas
below; the 3D scene uses the SDK's typed, protobuf-encoded messages, so their schemas are
Foxglove's published ones.
Per policy step (one message each): ``/robot/state`` (base pose, joint positions,
velocities, torques), ``/robot/latent_state`` and ``/reference/state`` (the 27-d states,
to plot joints against the reference), ``/action`` (action and PD targets), ``/contacts``,
``/latent`` (phase, f, a, b), ``/reward`` (total and every term) and ``/tf``
(``foxglove.FrameTransforms``: every body in ``world``). Once, at time 0: ``/scene``
(``foxglove.SceneUpdate``: the robot's geoms on their bodies' frames), so the 3D panel
shows the robot moving. Written under a temporary name and renamed when finished.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from foxglove import Channel, Context, open_mcap
from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel
from foxglove.mcap import MCAPCompression, MCAPWriteOptions

from bmi.eval import foxglove
from bmi.io import atomic_path
from bmi.robot.constants import JOINT_NAMES


@dataclass(frozen=True)
class EpisodeArrays:
    """One episode, T policy steps (the state after each step). Shapes ``(T, ...)``."""

    qpos: np.ndarray  # (T, 25)
    qvel: np.ndarray  # (T, 24)
    torque: np.ndarray  # (T, 18)
    state: np.ndarray  # (T, 27)
    target: np.ndarray  # (T, 27)
    action: np.ndarray  # (T, 18)
    pd_target: np.ndarray  # (T, 18)
    contacts: np.ndarray  # (T, 3): base, left foot, right foot
    latent: np.ndarray  # (T, 4, c): phase, frequency, amplitude, offset
    reward: np.ndarray  # (T,)
    terms: np.ndarray  # (T, K)
    term_names: tuple[str, ...]
    dt: float


def _joints(values: np.ndarray) -> dict[str, float]:
    return {n: float(v) for n, v in zip(JOINT_NAMES, values, strict=True)}


def _obj(props: dict[str, Any]) -> dict[str, Any]:
    return {"type": "object", "properties": props, "required": list(props)}


_NUM = {"type": "number"}
_ARRAY = {"type": "array", "items": _NUM}
_JOINT_MAP = _obj({n: _NUM for n in JOINT_NAMES})
_V3 = _obj({"x": _NUM, "y": _NUM, "z": _NUM})
SCHEMAS: dict[str, dict[str, Any]] = {
    "bmi.RobotState": _obj({"base_position": _V3, "base_orientation": _obj(
        {"w": _NUM, "x": _NUM, "y": _NUM, "z": _NUM}), "base_linear_velocity": _V3,
        "base_angular_velocity": _V3, "joint_positions": _JOINT_MAP,
        "joint_velocities": _JOINT_MAP, "joint_torques": _JOINT_MAP}),
    "bmi.LatentState": _obj({"lin_vel": _V3, "ang_vel": _V3, "gravity": _V3,
                             "joint_positions": _JOINT_MAP}),
    "bmi.Action": _obj({"action": _JOINT_MAP, "pd_target": _JOINT_MAP}),
    "bmi.Contacts": _obj({"base": {"type": "boolean"}, "left_foot": {"type": "boolean"},
                          "right_foot": {"type": "boolean"}}),
    "bmi.LatentParams": _obj({"phase": _ARRAY, "frequency": _ARRAY, "amplitude": _ARRAY,
                              "offset": _ARRAY}),
    "bmi.Reward": _obj({"total": _NUM, "terms": {"type": "object",
                                                  "additionalProperties": _NUM}}),
}
"""The JSON schemas of the robot's own channels."""
TOPICS: dict[str, str] = {
    "/robot/state": "bmi.RobotState", "/robot/latent_state": "bmi.LatentState",
    "/reference/state": "bmi.LatentState", "/action": "bmi.Action",
    "/contacts": "bmi.Contacts", "/latent": "bmi.LatentParams", "/reward": "bmi.Reward",
    "/tf": "foxglove.FrameTransforms", "/scene": "foxglove.SceneUpdate",
}
"""Topic -> schema name (``foxglove.*``: the SDK's). ``/scene`` has one message, every other
topic one per step."""


def _v3(v: np.ndarray) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _latent_state(s: np.ndarray) -> dict[str, Any]:
    return {"lin_vel": _v3(s[0:3]), "ang_vel": _v3(s[3:6]), "gravity": _v3(s[6:9]),
            "joint_positions": _joints(s[9:27])}


def step_messages(ep: EpisodeArrays, t: int) -> dict[str, dict[str, Any]]:
    """The JSON messages of step ``t`` (all topics but ``/tf`` and ``/scene``)."""
    q, v = ep.qpos[t], ep.qvel[t]
    return {
        "/robot/state": {
            "base_position": _v3(q[0:3]),
            "base_orientation": {"w": float(q[3]), "x": float(q[4]), "y": float(q[5]),
                                 "z": float(q[6])},
            "base_linear_velocity": _v3(v[0:3]), "base_angular_velocity": _v3(v[3:6]),
            "joint_positions": _joints(q[7:]), "joint_velocities": _joints(v[6:]),
            "joint_torques": _joints(ep.torque[t])},
        "/robot/latent_state": _latent_state(ep.state[t]),
        "/reference/state": _latent_state(ep.target[t]),
        "/action": {"action": _joints(ep.action[t]), "pd_target": _joints(ep.pd_target[t])},
        "/contacts": {"base": bool(ep.contacts[t, 0]), "left_foot": bool(ep.contacts[t, 1]),
                      "right_foot": bool(ep.contacts[t, 2])},
        "/latent": {k: [float(x) for x in ep.latent[t, i]]
                    for i, k in enumerate(("phase", "frequency", "amplitude", "offset"))},
    } | ({"/reward": {"total": float(ep.reward[t]),
                      "terms": {n: float(x) for n, x in zip(ep.term_names, ep.terms[t],
                                                            strict=True)}}}
         if ep.term_names else {})  # no reward terms: a controller outside training


def write_episode(path: Path, model: mujoco.MjModel, ep: EpisodeArrays,
                  metadata: dict[str, str]) -> None:
    """Write ``path`` (atomically); ``metadata`` goes into an MCAP metadata record."""
    data = mujoco.MjData(model)
    context = Context()  # this file's own channels, not the SDK's global ones
    options = MCAPWriteOptions(compression=MCAPCompression.Zstd, compression_threads=0,
                               calculate_chunk_crcs=True)
    with atomic_path(path) as tmp:
        writer = open_mcap(tmp, allow_overwrite=True, context=context, writer_options=options)
        scene = SceneUpdateChannel("/scene", context=context)
        tf = FrameTransformsChannel("/tf", context=context)
        logged = step_messages(ep, 0) if len(ep.qpos) else {}
        channels = {topic: Channel(topic, schema={"title": name, **SCHEMAS[name]},
                                   message_encoding="json", context=context)
                    for topic, name in TOPICS.items() if topic in logged}
        scene.log(foxglove.scene(model, 0), log_time=0)
        for t in range(len(ep.qpos)):
            ns = round((t + 1) * ep.dt * 1e9)
            for topic, message in step_messages(ep, t).items():
                channels[topic].log(message, log_time=ns)
            data.qpos[:] = ep.qpos[t]
            mujoco.mj_kinematics(model, data)
            tf.log(foxglove.frame_transforms(model, data, ns), log_time=ns)
        writer.write_metadata("bmi", metadata)
        writer.close()
