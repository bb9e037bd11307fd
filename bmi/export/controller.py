"""An exported BMI controller in MuJoCo, with numpy and onnxruntime only (no torch).

``ExportedController`` reads an export folder (``bmi.export.exporter``); ``run_episode``
plays one episode of one reference the way the evaluation environment does
(``bmi.env.tracking_env.TrackingEnv.step``, evaluation settings: no noise, no pushes,
nominal mass), step by step:

1. action -> PD targets (``offset + scale * clip(action)``, the offset the default pose
   or the target's joints, as the metadata's ``action.offset`` says), held for
   ``decimation`` physics steps of MuJoCo's rollout (the solver's warm start zero at the
   first, as the training simulator does);
2. the robot's state, falls (base too low, tilted, torso contact);
3. the reference's phase advances (``motion.onnx``'s ``next_phase``) and the target is
   decoded at it;
4. the next observation.

The episode starts with reference-state initialisation on the first target.
"""

from __future__ import annotations

import json
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import onnxruntime as ort
from mujoco import rollout

from bmi.errors import BmiError
from bmi.robot.constants import FOOT_GEOMS

FORMAT = "bmi.export/2"
"""The export folder's format (``metadata.json``), written by ``bmi.export.exporter``; 2
added the action offset and the observed reference frames. ``bmi.export/1`` folders
(default offset, no reference frames) are read too."""
FORMATS = ("bmi.export/1", FORMAT)
ACTION_OFFSETS = ("default", "reference")
"""The PD-target offsets this controller knows (``env.action_offset``)."""
OBSERVATION_ENTRIES = ("lin_vel", "ang_vel", "gravity", "joint_pos", "joint_vel",
                       "last_action", "phase_sin", "phase_cos", "frequency", "amplitude",
                       "offset")
"""The observation entries this controller builds, in order; then ``reference_<k>``."""
_CORNERS = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])


def _session(path: Path) -> ort.InferenceSession:
    if not path.is_file():
        raise BmiError(f"{path}: missing (an export folder holds policy.onnx, motion.onnx, "
                       "motions.npz, metadata.json and robot.xml)")
    try:
        return ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own exception types
        raise BmiError(f"{path}: not a readable ONNX model ({str(exc).splitlines()[0]})"
                       ) from None


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R(q) v`` for one quaternion (w, x, y, z) and vector."""
    t = 2.0 * np.cross(q[1:], v)
    return v + q[0] * t + np.cross(q[1:], t)


def quat_rotate_inverse(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R(q)^T v``."""
    t = 2.0 * np.cross(q[1:], v)
    return v - q[0] * t + np.cross(q[1:], t)


def quat_from_gravity(g: np.ndarray) -> np.ndarray:
    """The zero-yaw orientation whose projected gravity is ``g`` (``bmi.motion.rotations``)."""
    g = g / max(float(np.linalg.norm(g)), 1e-9)
    pitch = math.asin(min(max(float(g[0]), -1.0), 1.0))
    roll = math.atan2(-float(g[1]), -float(g[2]))
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    return np.array([cp * cr, cp * sr, sp * cr, -sp * sr])


def robot_state(qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """The 27-d latent state ``(v_base, w_base, g_base, q)`` (``bmi.motion.state``), float64."""
    quat = qpos[3:7]
    return np.concatenate([quat_rotate_inverse(quat, qvel[:3]), qvel[3:6],
                           quat_rotate_inverse(quat, np.array([0.0, 0.0, -1.0])), qpos[7:]])


@dataclass
class EpisodeResult:
    """One played episode. Arrays ``(T, ...)`` over the steps it was alive."""

    motion: str
    row: int
    fell: bool
    qpos: np.ndarray  # (T, nq) after each step
    qvel: np.ndarray  # (T, nv)
    state: np.ndarray  # (T, 27) the robot's latent state after each step
    target: np.ndarray  # (T, 27) the target it tracked in that step
    action: np.ndarray  # (T, 18) clipped
    pd_target: np.ndarray  # (T, 18)
    torque: np.ndarray  # (T, 18) applied in the step's last physics step
    contacts: np.ndarray  # (T, 3) base, left foot, right foot
    latent: np.ndarray  # (T, 4, c) phase, frequency, amplitude, offset of the target

    @property
    def state_mse(self) -> float:
        """Mean squared error of the robot's 27-d state against its targets."""
        return float(np.mean((self.state - self.target) ** 2))

    @property
    def joint_rmse(self) -> float:
        return float(np.sqrt(np.mean((self.state[:, 9:] - self.target[:, 9:]) ** 2)))


class ExportedController:
    """The policy, motion generator, references and robot of an export folder."""

    def __init__(self, folder: Path) -> None:
        folder = Path(folder)
        meta_path = folder / "metadata.json"
        try:
            self.meta: dict[str, Any] = json.loads(meta_path.read_text())
        except OSError:
            raise BmiError(f"{meta_path}: missing (not an export folder?)") from None
        except json.JSONDecodeError as exc:
            raise BmiError(f"{meta_path}: not JSON ({exc})") from None
        if self.meta.get("format") not in FORMATS:
            raise BmiError(f"{meta_path}: format {self.meta.get('format')!r}, expected "
                           f"{FORMAT!r}")
        self.action_offset = self.meta["action"].get("offset", "default")
        if self.action_offset not in ACTION_OFFSETS:
            raise BmiError(f"{meta_path}: action offset {self.action_offset!r} is unknown to "
                           f"this controller; it knows: {', '.join(ACTION_OFFSETS)}")
        self.reference_frames = tuple(self.meta["observation"].get("reference_frames", ()))
        known = [*OBSERVATION_ENTRIES, *(f"reference_{k}" for k in self.reference_frames)]
        names = [name for name, _, _ in self.meta["observation"]["layout"]]
        if names != known:
            odd = next((n for n in names if n not in known), None) or "the order"
            raise BmiError(f"{meta_path}: observation entry {odd!r} is unknown to this "
                           f"controller; it builds: {', '.join(known)}")
        self.policy = _session(folder / self.meta["policy"]["file"])
        self.motion = _session(folder / self.meta["motion"]["file"])
        refs = folder / self.meta["motion"]["references"]
        try:
            with np.load(refs) as npz:
                self.references = {k: npz[k] for k in npz.files}
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
            raise BmiError(f"{refs}: cannot read the references ({exc})") from None
        self.motion_names = [str(n) for n in self.references["motion_names"]]
        try:
            self.model = mujoco.MjModel.from_xml_path(str(folder / self.meta["robot"]["mjcf"]))
        except ValueError as exc:
            raise BmiError(f"{folder / self.meta['robot']['mjcf']}: {exc}") from None
        robot, obs = self.meta["robot"], self.meta["observation"]
        self.dt, self.decimation = robot["control_dt"], robot["decimation"]
        self.default_joint_pos = np.array(robot["default_joint_pos"])
        self.layout = {name: slice(a, b) for name, a, b in obs["layout"]}
        self.theta_mean = np.array(obs["theta_mean"], dtype=np.float32)
        self.theta_std = np.array(obs["theta_std"], dtype=np.float32)
        self._data = mujoco.MjData(self.model)
        sensor = self.model.sensor
        self._touch = [self.model.sensor_adr[sensor(f"{k}_touch").id]
                       for k in ("base", "left_foot", "right_foot")]
        names = self.meta["robot"]["joint_names"]
        first, last = sensor(f"{names[0]}_torque").id, sensor(f"{names[-1]}_torque").id
        self._torque = slice(self.model.sensor_adr[first],
                             self.model.sensor_adr[last] + self.model.sensor_dim[last])
        self._pool = rollout.Rollout(nthread=1)

    def close(self) -> None:
        self._pool.close()

    # ------------------------------------------------------------------ pieces
    def rows(self, motion: str, count: int) -> list[int]:
        """``count`` reference rows of ``motion``, evenly spaced (the evaluation's pick)."""
        if motion not in self.motion_names:
            raise BmiError(f"no motion {motion!r} in this export; its motions: "
                           f"{', '.join(self.motion_names)}")
        rows = np.flatnonzero(self.references["motion_id"] == self.motion_names.index(motion))
        picks = np.linspace(0, len(rows) - 1, count).round().astype(int)
        return [int(rows[i]) for i in picks]

    def decode(self, phase: np.ndarray, theta: tuple[np.ndarray, ...]
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(target (27,) float32, next_phase (c,), reference (F, 27))`` of one reference
        at ``phase``; ``reference``: the observed frames after the target (F may be 0)."""
        feeds = dict(zip(self.meta["motion"]["inputs"], (phase, *theta), strict=True))
        out = self.motion.run(None, {k: v[None].astype(np.float32) for k, v in feeds.items()})
        reference = out[2][0] if self.reference_frames else np.zeros((0, 27), np.float32)
        return out[0][0], out[1][0], reference

    def pd_target(self, action: np.ndarray, target: np.ndarray) -> np.ndarray:
        """PD targets ``(18,)`` float64 of a clipped action and the step's target."""
        offset = (self.default_joint_pos if self.action_offset == "default"
                  else target[9:].astype(np.float64))
        return offset + self.meta["action"]["scale"] * action.astype(np.float64)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The policy's action ``(18,)`` float32 for an observation ``(obs_dim,)``."""
        return self.policy.run(None, {self.meta["policy"]["input"]: obs[None]})[0][0]

    def reset_state(self, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(qpos, qvel)`` of a robot started on ``target`` (``bmi.env.reset``)."""
        m, t = self.model, target.astype(np.float64)
        quat = quat_from_gravity(t[6:9])
        qpos = np.concatenate([np.zeros(3), quat, np.clip(t[9:], m.jnt_range[1:, 0],
                                                          m.jnt_range[1:, 1])])
        d = self._data
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        lowest = min(float((d.geom_xpos[g] + (_CORNERS * m.geom_size[g])
                            @ d.geom_xmat[g].reshape(3, 3).T)[:, 2].min())
                     for g in (m.geom(name).id for name in FOOT_GEOMS))
        qpos[2] = self.meta["reset"]["clearance"] - lowest
        qvel = np.concatenate([quat_rotate(quat, t[0:3]), t[3:6], np.zeros(m.nu)])
        return qpos, qvel

    def observation(self, state: np.ndarray, joint_vel: np.ndarray, action: np.ndarray,
                    phase: np.ndarray, theta: tuple[np.ndarray, ...],
                    reference: np.ndarray) -> np.ndarray:
        """The policy observation (``bmi.env.observations``, no noise), float32, from
        the robot's 27-d state, its joint velocities, the last action, the reference's
        phase and (f, a, b), and its observed frames ``(F, 27)``."""
        o = self.meta["observation"]
        s = state.astype(np.float32)
        f32 = np.float32
        normalized = (np.concatenate(theta) - self.theta_mean) / self.theta_std
        default = self.default_joint_pos.astype(np.float32)
        frames = [np.concatenate([r[0:3] * f32(o["lin_vel_scale"]),
                                  r[3:6] * f32(o["ang_vel_scale"]), r[6:9], r[9:] - default])
                  for r in reference.astype(np.float32)]
        obs = np.concatenate([
            s[0:3] * f32(o["lin_vel_scale"]), s[3:6] * f32(o["ang_vel_scale"]), s[6:9],
            s[9:] - default, joint_vel.astype(np.float32) * f32(o["joint_vel_scale"]), action,
            np.sin(f32(2 * math.pi) * phase), np.cos(f32(2 * math.pi) * phase), normalized,
            *frames])
        return np.clip(obs, -o["clip"], o["clip"]).astype(np.float32)

    def _fell(self, qpos: np.ndarray, state: np.ndarray, touch: float) -> bool:
        """The environment's falls (``bmi.env.terminations``), in its float32."""
        t = self.meta["termination"]
        return bool(np.float32(qpos[2]) < t["min_base_height"]
                    or np.float32(state[8]) > -math.cos(t["max_tilt"])
                    or (t["base_contact"] and touch > 0))

    # ------------------------------------------------------------------ episode
    def run_episode(self, row: int, seconds: float | None = None) -> EpisodeResult:
        """Play reference ``row`` from its own phase for ``seconds`` (default: the
        evaluation's episode length) or until the robot falls."""
        r = self.references
        theta = (r["frequency"][row], r["amplitude"][row], r["offset"][row])
        y = r["phase"][row] + np.float32(0.5)
        phase = (y - np.floor(y) - np.float32(0.5)).astype(np.float32)  # wrapped
        target, next_phase, reference = self.decode(phase, theta)
        qpos, qvel = self.reset_state(target)
        state = np.zeros(1 + self.model.nq + self.model.nv)
        state[1:1 + self.model.nq], state[1 + self.model.nq:] = qpos, qvel
        nq, nu = self.model.nq, self.model.nu
        action = np.zeros(nu, dtype=np.float32)
        obs = self.observation(robot_state(qpos, qvel), qvel[6:], action, phase, theta,
                               reference)
        a = self.meta["action"]
        steps = math.ceil((seconds or self.meta["evaluate"]["episode_length_s"]) / self.dt)
        ctrl = np.zeros((1, self.decimation, nu))
        warm = np.zeros((1, self.model.nv))
        out_state = np.zeros((1, self.decimation, len(state)))
        out_sensor = np.zeros((1, self.decimation, self.model.nsensordata))
        log: dict[str, list[np.ndarray]] = {k: [] for k in (
            "qpos", "qvel", "state", "target", "action", "pd_target", "torque", "contacts",
            "latent")}
        fell = False
        for _ in range(steps):
            log["target"].append(target)
            log["latent"].append(np.stack([phase, *theta]))
            raw = self.act(obs)
            action = np.clip(np.nan_to_num(raw, nan=0.0, posinf=a["clip"], neginf=-a["clip"]),
                             -a["clip"], a["clip"]).astype(np.float32)
            ctrl[0, :] = self.pd_target(action, target)
            warm[:] = 0.0
            self._pool.rollout([self.model], [self._data], state[None], ctrl,
                               control_spec=mujoco.mjtState.mjSTATE_CTRL.value,
                               skip_checks=True, nstep=self.decimation,
                               initial_warmstart=warm, state=out_state, sensordata=out_sensor)
            state = out_state[0, -1].copy()
            qpos, qvel = state[1:1 + nq], state[1 + nq:]
            robot = robot_state(qpos, qvel)
            sensors = out_sensor[0, -1]
            log["qpos"].append(qpos.copy())
            log["qvel"].append(qvel.copy())
            log["state"].append(robot.astype(np.float32))
            log["action"].append(action)
            log["pd_target"].append(ctrl[0, 0].copy())
            log["torque"].append(sensors[self._torque].copy())
            log["contacts"].append(sensors[self._touch] > 0)
            if not np.isfinite(state).all() or self._fell(qpos, robot, sensors[self._touch[0]]):
                fell = True
                break
            phase = next_phase
            target, next_phase, reference = self.decode(phase, theta)
            obs = self.observation(robot, qvel[6:], action, phase, theta, reference)
        motion = self.motion_names[int(r["motion_id"][row])]
        return EpisodeResult(motion, row, fell, **{k: np.array(v) for k, v in log.items()})
